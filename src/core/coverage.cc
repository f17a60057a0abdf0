#include "clutterpick/core/coverage.h"

#include <algorithm>
#include <limits>

namespace clutterpick::core {

namespace {

// An axis-aligned bounding box, and whether two of them come within kBeyondRoundingM of each
// other: covers whose boxes do not share nothing, and need no clip.
struct Bounds {
  Vec2 lo, hi;
  bool Meets(const Bounds& other) const {
    return lo.x() <= other.hi.x() + kBeyondRoundingM && other.lo.x() <= hi.x() + kBeyondRoundingM &&
           lo.y() <= other.hi.y() + kBeyondRoundingM && other.lo.y() <= hi.y() + kBeyondRoundingM;
  }
};

Bounds BoundsOf(std::span<const Vec2> polygon) {
  Bounds b{Vec2::Constant(std::numeric_limits<double>::infinity()),
           Vec2::Constant(-std::numeric_limits<double>::infinity())};
  for (const Vec2& p : polygon) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

// Adds to `area` the terms of the subsets of covers[first, ...) intersected with `region`,
// which carry `sign` (the region is the intersection of the base with the covers before).
void AddTerms(const Polygon& region, std::span<const Polygon> covers, size_t first, double sign,
              double* area) {
  const Bounds region_bounds = BoundsOf(region);
  for (size_t i = first; i < covers.size(); ++i) {
    if (!region_bounds.Meets(BoundsOf(covers[i]))) continue;
    const Polygon next = ClipConvex(region, covers[i]);
    const double next_area = PolygonArea(next);
    if (!(next_area > 0.0)) continue;
    *area += sign * next_area;
    AddTerms(next, covers, i + 1, -sign, area);
  }
}

}  // namespace

double CoveredArea(std::span<const Vec2> base, std::span<const Polygon> covers) {
  // area(U_i A_i n B) = sum over non-empty subsets S of (-1)^(|S|+1) area(n_{i in S} A_i n B).
  // Every intersection of convex sets is convex, so each term is one more clip; a subset whose
  // intersection is empty prunes all of its supersets.
  double area = 0.0;
  AddTerms(Polygon(base), covers, 0, 1.0, &area);
  return std::clamp(area, 0.0, std::max(0.0, PolygonArea(base)));
}

double SupportMargin(const RectFrame& footprint, std::span<const RectFrame> supports,
                     const Vec2& point) {
  // The hull of the overlaps, grown one overlap at a time: the hull of a union is the hull of
  // the hull so far and the next part.
  const std::array<Vec2, 4> base = footprint.Corners();
  Polygon hull;
  for (const RectFrame& support : supports) {
    const std::array<Vec2, 4> corners = support.Corners();
    const Polygon overlap = ClipConvex(base, corners);
    if (overlap.empty()) continue;
    std::array<Vec2, 2 * Polygon::kCapacity> points;
    const auto last = std::copy(overlap.begin(), overlap.end(),
                                std::copy(hull.begin(), hull.end(), points.begin()));
    hull = ConvexHull(std::span<Vec2>(points.begin(), last));
  }
  return SignedDistanceToConvex(hull, point);
}

}  // namespace clutterpick::core
