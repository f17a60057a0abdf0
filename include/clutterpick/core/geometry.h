#pragma once

// The plane geometry of the pile: polygons, rectangles and the area they cover. New code
// includes the header it needs; this one gathers them and keeps the older vector forms that
// the model's input encoding and perception's observation model still call.

#include <cmath>
#include <vector>

#include "clutterpick/core/coverage.h"
#include "clutterpick/core/polygon.h"
#include "clutterpick/core/rectangle.h"

namespace clutterpick::core {

// --- Older forms, to go when their last callers move to the ones above ----------------------

// std::cos and std::sin of one angle.
struct CosSin {
  double c, s;
};
inline CosSin CosSinOf(double angle) { return {std::cos(angle), std::sin(angle)}; }

// A RectFrame that also keeps the OrientedRect it was made from.
struct RectCorners : RectFrame {
  OrientedRect rect;

  RectCorners() = default;
  explicit RectCorners(const OrientedRect& r) : RectFrame(r), rect(r) {}
  RectCorners Shifted(const Vec2& shift) const {
    RectCorners moved = *this;
    moved.center += shift;
    moved.rect.center += shift;
    return moved;
  }
};

// CoveredArea(footprint, supports) and SupportMargin(footprint, supports, its centre).
struct SupportCover {
  double covered_area;
  double margin;
};
SupportCover CoverAndMargin(const RectCorners& footprint, const std::vector<RectCorners>& supports);
double SupportMargin(const RectCorners& footprint, const std::vector<RectCorners>& supports);

// ClipConvex, ConvexHull and a rectangle's corners into vectors (their room reused).
void ClipConvexInto(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip,
                    std::vector<Vec2>* out, std::vector<Vec2>* scratch);
void ConvexHullInto(std::vector<Vec2>* points, std::vector<Vec2>* hull);
void RectPolygonInto(const RectFrame& rect, std::vector<Vec2>* out);

// CoveredArea of `base` under the first `count` of `covers` (the `clips` of the base by them
// are not needed).
double CoveredAreaOfClips(const std::vector<Vec2>& base,
                          const std::vector<std::vector<Vec2>>& covers,
                          const std::vector<std::vector<Vec2>>& clips, size_t count);

}  // namespace clutterpick::core
