#include "clutterpick/core/rectangle.h"

#include <algorithm>
#include <numbers>
#include <utility>

namespace clutterpick::core {

std::array<Vec2, 4> OrientedRect::Corners() const { return RectFrame(*this).Corners(); }

bool OrientedRect::Contains(const Vec2& point, double margin_m) const {
  return RectFrame(*this).Contains(point, margin_m);
}

Vec2 OrientedRect::ToLocal(const Vec2& point) const { return RectFrame(*this).ToLocal(point); }

RectFrame::RectFrame(const OrientedRect& rect)
    : center(rect.center), half_extent(rect.half_extent) {
  const double c = std::cos(rect.yaw), s = std::sin(rect.yaw);
  axis_x = Vec2(c, s);
  axis_y = Vec2(-s, c);
}

std::array<Vec2, 4> RectFrame::Corners() const {
  const Vec2 ex = half_extent.x() * axis_x, ey = half_extent.y() * axis_y;
  return {center - ex - ey, center + ex - ey, center + ex + ey, center - ex + ey};
}

RectFrame RectFrame::Shifted(const Vec2& shift) const {
  RectFrame moved = *this;
  moved.center += shift;
  return moved;
}

bool RectFrame::SegmentIntersects(const Vec2& a, const Vec2& b, double margin_m) const {
  // Liang-Barsky clipping of the segment against the grown rectangle in its own frame.
  const Vec2 p = ToLocal(a);
  const Vec2 d = ToLocal(b) - p;
  const Vec2 h = half_extent + Vec2::Constant(margin_m);
  double t0 = 0.0;
  double t1 = 1.0;
  for (int axis = 0; axis < 2; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      // Constraint: sign * (p + t d) <= h.
      const double denom = sign * d[axis];
      const double num = h[axis] - sign * p[axis];
      if (denom == 0.0) {
        if (num < 0.0) return false;
      } else if (denom > 0.0) {
        t1 = std::min(t1, num / denom);
      } else {
        t0 = std::max(t0, num / denom);
      }
    }
  }
  return t0 <= t1;
}

namespace {

// Rectangles whose circumscribed circles lie apart share nothing.
bool CirclesApart(const RectFrame& a, const RectFrame& b) {
  return (a.center - b.center).norm() >
         a.half_extent.norm() + b.half_extent.norm() + kBeyondRoundingM;
}

// Rectangles apart by more than kBeyondRoundingM along one of their four axes share nothing.
bool SeparatedOnAnAxis(const RectFrame& a, const RectFrame& b) {
  const Vec2 d = b.center - a.center;
  const Vec2 half[4] = {a.half_extent.x() * a.axis_x, a.half_extent.y() * a.axis_y,
                        b.half_extent.x() * b.axis_x, b.half_extent.y() * b.axis_y};
  for (const Vec2& axis : {a.axis_x, a.axis_y, b.axis_x, b.axis_y}) {
    double reach = kBeyondRoundingM;
    for (const Vec2& h : half) reach += std::abs(axis.dot(h));
    if (std::abs(axis.dot(d)) > reach) return true;
  }
  return false;
}

}  // namespace

double RectOverlapArea(const RectFrame& a, const RectFrame& b) {
  if (CirclesApart(a, b) || SeparatedOnAnAxis(a, b)) return 0.0;
  const std::array<Vec2, 4> ca = a.Corners(), cb = b.Corners();
  return std::max(0.0, PolygonArea(ClipConvex(ca, cb)));
}

double PointBoxDistance(const Vec3& point, const YawBox& box) {
  const Vec2 local = box.Footprint().ToLocal(point.head<2>());
  const Vec3 excess(std::max(0.0, std::abs(local.x()) - 0.5 * box.size.x()),
                    std::max(0.0, std::abs(local.y()) - 0.5 * box.size.y()),
                    std::max(0.0, std::abs(point.z() - box.center.z()) - 0.5 * box.size.z()));
  return excess.norm();
}

double PenetrationDepth(const YawBox& a, const YawBox& b) {
  // Vertical axis.
  double depth = std::min(a.Top(), b.Top()) - std::max(a.Bottom(), b.Bottom());
  // In-plane axes of both rectangles (the edge cross products add nothing new when both boxes
  // rotate only about z).
  const RectFrame ra = a.Footprint();
  const RectFrame rb = b.Footprint();
  auto project = [](const RectFrame& r, const Vec2& axis) {
    const double c = r.center.dot(axis);
    const double h = r.half_extent.x() * std::abs(r.axis_x.dot(axis)) +
                     r.half_extent.y() * std::abs(r.axis_y.dot(axis));
    return std::pair{c - h, c + h};
  };
  for (const Vec2& axis : {ra.axis_x, ra.axis_y, rb.axis_x, rb.axis_y}) {
    const auto [a_lo, a_hi] = project(ra, axis);
    const auto [b_lo, b_hi] = project(rb, axis);
    depth = std::min(depth, std::min(a_hi, b_hi) - std::max(a_lo, b_lo));
  }
  return depth;
}

double WrapHalfTurn(double yaw) {
  const double pi = std::numbers::pi;
  double wrapped = std::fmod(yaw + 0.5 * pi, pi);
  if (wrapped < 0.0) wrapped += pi;
  return wrapped - 0.5 * pi;
}

double YawDistance(double a, double b) { return std::abs(WrapHalfTurn(a - b)); }

}  // namespace clutterpick::core
