#pragma once

#include <span>

#include "clutterpick/core/polygon.h"
#include "clutterpick/core/rectangle.h"

namespace clutterpick::core {

// Area (m^2) of the part of the convex counter-clockwise polygon `base` covered by the union of
// the convex counter-clockwise `covers`, exact: inclusion-exclusion over the covers, pruned
// where an intersection is already empty.
double CoveredArea(std::span<const Vec2> base, std::span<const Polygon> covers);

// How far `point` (the centre of mass of the footprint's box and its load) lies inside the
// region the `supports` hold `footprint` up on: its signed distance to the convex hull of the
// footprint's overlaps with them. A rigid box resting on supports tips when this is negative;
// minus infinity when nothing holds it up.
double SupportMargin(const RectFrame& footprint, std::span<const RectFrame> supports,
                     const Vec2& point);

}  // namespace clutterpick::core
