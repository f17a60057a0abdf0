#pragma once

#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace clutterpick::core {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// A distance (m) far beyond the rounding of metre-scale coordinates: shapes further apart than
// this are apart, and a point further inside a shape is inside, whatever the rounding.
inline constexpr double kBeyondRoundingM = 1e-7;

// A rectangle in the table plane: centre (m), rotation about z (rad), half edge lengths (m).
struct OrientedRect {
  Vec2 center = Vec2::Zero();
  double yaw = 0.0;
  Vec2 half_extent = Vec2::Zero();

  // Unit vectors of the rectangle's own x and y axes in the table frame.
  Vec2 AxisX() const;
  Vec2 AxisY() const;
  // The four corners, counter-clockwise.
  std::array<Vec2, 4> Corners() const;
  double Area() const { return 4.0 * half_extent.x() * half_extent.y(); }
  // Point in the rectangle grown by `margin_m` on every side (a negative margin shrinks it).
  bool Contains(const Vec2& point, double margin_m = 0.0) const;
  // The point expressed in the rectangle's own frame.
  Vec2 ToLocal(const Vec2& point) const;
};

// An OrientedRect with its axes computed once, for the tests repeated on one rectangle in hot
// loops; the same arithmetic as OrientedRect's, so the same answers bit for bit.
struct RectFrame {
  Vec2 center = Vec2::Zero();
  Vec2 axis_x = Vec2::UnitX();
  Vec2 axis_y = Vec2::UnitY();
  Vec2 half_extent = Vec2::Zero();

  RectFrame() = default;
  explicit RectFrame(const OrientedRect& rect)
      : center(rect.center),
        axis_x(rect.AxisX()),
        axis_y(rect.AxisY()),
        half_extent(rect.half_extent) {}
  Vec2 ToLocal(const Vec2& point) const {
    const Vec2 d = point - center;
    return {d.dot(axis_x), d.dot(axis_y)};
  }
  bool Contains(const Vec2& point, double margin_m = 0.0) const {
    const Vec2 local = ToLocal(point);
    return std::abs(local.x()) <= half_extent.x() + margin_m &&
           std::abs(local.y()) <= half_extent.y() + margin_m;
  }
  // Whether segment ab passes within `margin_m` of the rectangle (core::SegmentIntersectsRect).
  bool SegmentIntersects(const Vec2& a, const Vec2& b, double margin_m) const;
};

// A box resting face-down: centre (m), rotation about z (rad), full edge lengths (m).
struct YawBox {
  Vec3 center = Vec3::Zero();
  double yaw = 0.0;
  Vec3 size = Vec3::Zero();

  OrientedRect Footprint() const;
  double Bottom() const { return center.z() - 0.5 * size.z(); }
  double Top() const { return center.z() + 0.5 * size.z(); }
};

// Signed area of a polygon given as vertices in order (positive when counter-clockwise).
double PolygonArea(const std::vector<Vec2>& polygon);

// Centre of area of a simple polygon with non-zero area (vertices in either order).
Vec2 PolygonCentroid(const std::vector<Vec2>& polygon);

// Intersection of two convex counter-clockwise polygons (Sutherland-Hodgman); empty when they
// do not overlap.
std::vector<Vec2> ClipConvex(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip);
// The same into `out`, with `scratch` for the passes (neither may be an input): no allocation
// once the buffers have grown. The hot loops of the planner use these forms.
void ClipConvexInto(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip,
                    std::vector<Vec2>* out, std::vector<Vec2>* scratch);

// Area (m^2) of the overlap of two oriented rectangles.
double RectOverlapArea(const OrientedRect& a, const OrientedRect& b);

// std::cos(angle) and std::sin(angle), bit for bit, remembered per thread for the 64 angles
// last asked: a pile has a few yaws, and every test of a state asks for them again.
struct CosSin {
  double c, s;
};
CosSin CosSinOf(double angle);

// A rectangle with its corners worked out once, those of Corners() bit for bit: for one that
// takes part in many overlaps, and for copies of it moved by a shift.
struct RectCorners {
  OrientedRect rect;
  Vec2 ex = Vec2::Zero();  // the half extents along the rectangle's own axes
  Vec2 ey = Vec2::Zero();
  std::array<Vec2, 4> corners{};

  RectCorners() = default;
  explicit RectCorners(const OrientedRect& r);
  // The rectangle with its centre moved by `shift`: the corners of the moved OrientedRect.
  RectCorners Shifted(const Vec2& shift) const;
};

// RectOverlapArea and SupportMargin of the same rectangles, the same values.
double RectOverlapArea(const RectCorners& a, const RectCorners& b);
double SupportMargin(const RectCorners& footprint, const std::vector<RectCorners>& supports);

// CoveredArea(footprint, supports) and SupportMargin(footprint, supports) together, the same
// values, from one clip of the footprint with each support (both clip the same pairs).
struct SupportCover {
  double covered_area;
  double margin;
};
SupportCover CoverAndMargin(const RectCorners& footprint, const std::vector<RectCorners>& supports);

// Area (m^2) of the part of `base` covered by the union of `covers`, exact (inclusion-exclusion
// over the overlapping covers, pruned where an intersection is already empty).
double CoveredArea(const OrientedRect& base, const std::vector<OrientedRect>& covers);

// The same for a convex counter-clockwise polygon covered by convex counter-clockwise polygons.
double CoveredArea(const std::vector<Vec2>& base, const std::vector<std::vector<Vec2>>& covers);
// The same for the first `count` of `covers`.
double CoveredArea(const std::vector<Vec2>& base, const std::vector<std::vector<Vec2>>& covers,
                   size_t count);
// The same for a caller that has clipped `base` with each cover already: `clips[i]` is
// ClipConvexInto(base, covers[i]), of positive area, for each of the first `count`.
double CoveredAreaOfClips(const std::vector<Vec2>& base,
                          const std::vector<std::vector<Vec2>>& covers,
                          const std::vector<std::vector<Vec2>>& clips, size_t count);

// CoveredArea of an axis-aligned box that moves under covers that stay put, to rounding
// (within 1e-12 of it): Reset works out the covers' intersections (inclusion-exclusion's terms)
// once, and Covered clips only the terms a box cuts. For many positions of one box.
class MovingBoxCoverage {
 public:
  // The first `count` of `covers`, convex counter-clockwise polygons.
  void Reset(const std::vector<std::vector<Vec2>>& covers, size_t count);
  // The area of the box [lo, hi] that the covers' union covers.
  double Covered(const Vec2& lo, const Vec2& hi);

 private:
  // A non-empty intersection of covers, in depth-first order: the terms below it intersect it
  // with further covers, so they lie inside it; `skip` passes them, and `subtree` sums the
  // signed areas of the term and of those below it.
  struct Term {
    std::vector<Vec2> polygon;
    double signed_area = 0.0, subtree = 0.0;
    Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();
    size_t skip = 0;
  };
  void Add(const std::vector<std::vector<Vec2>>& covers, size_t first, size_t count, size_t depth);
  // The area of the term's polygon inside the box [lo, hi].
  double ClippedArea(const Term& term, const Vec2& lo, const Vec2& hi);

  std::vector<Term> terms_;  // terms_[0, used_)
  size_t used_ = 0;
  std::vector<std::vector<Vec2>> levels_;  // the intersection each depth clips further
  std::vector<Vec2> scratch_, buffers_[2];
  std::vector<double> sides_;
};

// Convex hull of a point set, counter-clockwise, without collinear points (Andrew's monotone
// chain). Fewer than three distinct points give what there is.
std::vector<Vec2> ConvexHull(std::vector<Vec2> points);
// The same into `hull`; `points` is reordered.
void ConvexHullInto(std::vector<Vec2>* points, std::vector<Vec2>* hull);

// Is `point` inside the convex counter-clockwise polygon, at least `margin_m` from its boundary
// (a negative margin grows the polygon)?
bool ConvexContains(const std::vector<Vec2>& polygon, const Vec2& point, double margin_m = 0.0);

// Signed distance from `point` to the boundary of a convex counter-clockwise polygon: positive
// inside, negative outside. A polygon of one or two points is a point or a segment (distances
// to it are negative); an empty one is infinitely far.
double SignedDistanceToConvex(const std::vector<Vec2>& polygon, const Vec2& point);

// How far the centre of `footprint` lies inside the region the `supports` hold it up on: the
// signed distance of the centre to the convex hull of the footprint's overlaps with them. A
// rigid box resting on supports tips when this is negative (its centre of mass is outside its
// support polygon); minus infinity when nothing holds it up.
double SupportMargin(const OrientedRect& footprint, const std::vector<OrientedRect>& supports);
// The same for another point than the centre: a load's centre of mass over the footprint.
double SupportMargin(const OrientedRect& footprint, const std::vector<OrientedRect>& supports,
                     const Vec2& point);

// Where the segments p0-p1 and q0-q1 cross, if they do.
bool SegmentIntersection(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1,
                         Vec2* crossing);

// The corners of a rectangle as a counter-clockwise polygon.
std::vector<Vec2> RectPolygon(const OrientedRect& rect);
void RectPolygonInto(const OrientedRect& rect, std::vector<Vec2>* out);
// The same from corners already worked out.
void RectPolygonInto(const RectCorners& rect, std::vector<Vec2>* out);

// Does the segment from `a` to `b` come within `margin_m` of the rectangle?
bool SegmentIntersectsRect(const Vec2& a, const Vec2& b, const OrientedRect& rect, double margin_m);

// Distance from `point` to the segment from `a` to `b`.
double PointSegmentDistance(const Vec2& point, const Vec2& a, const Vec2& b);

// Distance from `point` to the solid box (0 inside).
double PointBoxDistance(const Vec3& point, const YawBox& box);

// How deep two boxes interpenetrate (m) along their axis of least overlap; zero or negative
// when they are apart. Exact for boxes that rotate only about z (5 separating axes suffice).
double PenetrationDepth(const YawBox& a, const YawBox& b);

// An angle wrapped into [-pi/2, pi/2): a rectangle maps onto itself under a half turn.
double WrapHalfTurn(double yaw);
// Smallest difference between two yaws modulo pi, in [0, pi/2].
double YawDistance(double a, double b);

}  // namespace clutterpick::core
