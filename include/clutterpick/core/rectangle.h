#pragma once

#include <array>
#include <cmath>

#include "clutterpick/core/polygon.h"

namespace clutterpick::core {

// A rectangle in the table plane: centre (m), rotation about z (rad), half edge lengths (m).
// The form perception fits and a box's footprint takes.
struct OrientedRect {
  Vec2 center = Vec2::Zero();
  double yaw = 0.0;
  Vec2 half_extent = Vec2::Zero();

  // Unit vectors of the rectangle's own x and y axes in the table frame.
  Vec2 AxisX() const { return {std::cos(yaw), std::sin(yaw)}; }
  Vec2 AxisY() const { return {-std::sin(yaw), std::cos(yaw)}; }
  // The four corners, counter-clockwise.
  std::array<Vec2, 4> Corners() const;
  double Area() const { return 4.0 * half_extent.x() * half_extent.y(); }
  // Point in the rectangle grown by `margin_m` on every side (a negative margin shrinks it).
  bool Contains(const Vec2& point, double margin_m = 0.0) const;
  // The point expressed in the rectangle's own frame.
  Vec2 ToLocal(const Vec2& point) const;
};

// The same rectangle with its axes worked out once (one cosine and one sine), for a rectangle
// that takes part in many tests. Every rectangle function takes this form; an OrientedRect
// converts to it implicitly.
struct RectFrame {
  Vec2 center = Vec2::Zero();
  Vec2 axis_x = Vec2::UnitX();
  Vec2 axis_y = Vec2::UnitY();
  Vec2 half_extent = Vec2::Zero();

  RectFrame() = default;
  RectFrame(const OrientedRect& rect);  // NOLINT(google-explicit-constructor): see above

  Vec2 ToLocal(const Vec2& point) const {
    const Vec2 d = point - center;
    return {d.dot(axis_x), d.dot(axis_y)};
  }
  bool Contains(const Vec2& point, double margin_m = 0.0) const {
    const Vec2 local = ToLocal(point);
    return std::abs(local.x()) <= half_extent.x() + margin_m &&
           std::abs(local.y()) <= half_extent.y() + margin_m;
  }
  // The four corners, counter-clockwise.
  std::array<Vec2, 4> Corners() const;
  double Area() const { return 4.0 * half_extent.x() * half_extent.y(); }
  // The rectangle with its centre moved by `shift`.
  RectFrame Shifted(const Vec2& shift) const;
  // Whether segment ab passes within `margin_m` of the rectangle.
  bool SegmentIntersects(const Vec2& a, const Vec2& b, double margin_m) const;
};

// A box resting face-down: centre (m), rotation about z (rad), full edge lengths (m).
struct YawBox {
  Vec3 center = Vec3::Zero();
  double yaw = 0.0;
  Vec3 size = Vec3::Zero();

  OrientedRect Footprint() const { return {center.head<2>(), yaw, 0.5 * size.head<2>()}; }
  double Bottom() const { return center.z() - 0.5 * size.z(); }
  double Top() const { return center.z() + 0.5 * size.z(); }
};

// Area (m^2) of the overlap of two rectangles.
double RectOverlapArea(const RectFrame& a, const RectFrame& b);

// Distance from `point` to the solid box (0 inside).
double PointBoxDistance(const Vec3& point, const YawBox& box);

// How deep two boxes interpenetrate (m) along their axis of least overlap; zero or negative
// when they are apart. Exact for boxes that rotate only about z (5 separating axes suffice).
double PenetrationDepth(const YawBox& a, const YawBox& b);

// std::cos and std::sin of one angle.
struct CosSin {
  double c, s;
};
inline CosSin CosSinOf(double angle) { return {std::cos(angle), std::sin(angle)}; }

// An angle wrapped into [-pi/2, pi/2): a rectangle maps onto itself under a half turn.
double WrapHalfTurn(double yaw);
// Smallest difference between two yaws modulo pi, in [0, pi/2].
double YawDistance(double a, double b);

}  // namespace clutterpick::core
