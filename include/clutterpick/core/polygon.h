#pragma once

#include <array>
#include <cstdlib>
#include <initializer_list>
#include <span>

#include <Eigen/Core>

namespace clutterpick::core {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// A distance (m) far beyond the rounding of metre-scale coordinates: shapes further apart than
// this are apart, and a point further inside a shape is inside, whatever the rounding.
inline constexpr double kBeyondRoundingM = 1e-7;

// A convex polygon's vertices in order, stored inline: no allocation. The pile's polygons are
// small (a rectangle clipped by another has at most 8 corners, and an intersection of convex
// polygons at most as many corners as they have edges together); exceeding the room is a
// broken invariant and aborts.
class Polygon {
 public:
  static constexpr int kCapacity = 64;

  Polygon() = default;
  Polygon(std::initializer_list<Vec2> vertices) {
    for (const Vec2& v : vertices) push_back(v);
  }
  explicit Polygon(std::span<const Vec2> vertices) {
    for (const Vec2& v : vertices) push_back(v);
  }
  // Copies only the vertices in use.
  Polygon(const Polygon& other) { *this = other; }
  Polygon& operator=(const Polygon& other) {
    size_ = other.size_;
    for (int i = 0; i < size_; ++i) vertices_[i] = other.vertices_[i];
    return *this;
  }

  void push_back(const Vec2& v) {
    if (size_ == kCapacity) std::abort();
    vertices_[size_++] = v;
  }
  void pop_back() { --size_; }
  void clear() { size_ = 0; }
  bool empty() const { return size_ == 0; }
  int size() const { return size_; }
  const Vec2& operator[](int i) const { return vertices_[i]; }
  Vec2& operator[](int i) { return vertices_[i]; }
  const Vec2* data() const { return vertices_.data(); }
  Vec2* data() { return vertices_.data(); }
  const Vec2* begin() const { return data(); }
  const Vec2* end() const { return data() + size_; }
  Vec2* begin() { return data(); }
  Vec2* end() { return data() + size_; }

 private:
  std::array<Vec2, kCapacity> vertices_;
  int size_ = 0;
};

// Signed area of a polygon given as vertices in order (positive when counter-clockwise).
double PolygonArea(std::span<const Vec2> polygon);

// Centre of area of a simple polygon with non-zero area (vertices in either order).
Vec2 PolygonCentroid(std::span<const Vec2> polygon);

// Intersection of two convex counter-clockwise polygons (Sutherland-Hodgman); empty when they
// do not overlap (fewer than three vertices left).
Polygon ClipConvex(std::span<const Vec2> subject, std::span<const Vec2> clip);

// Convex hull of a point set, counter-clockwise, without collinear points (Andrew's monotone
// chain); `points` is reordered. Fewer than three distinct points give what there is.
Polygon ConvexHull(std::span<Vec2> points);

// Is `point` inside the convex counter-clockwise polygon, at least `margin_m` from its boundary
// (a negative margin grows the polygon)?
bool ConvexContains(std::span<const Vec2> polygon, const Vec2& point, double margin_m = 0.0);

// Signed distance from `point` to the boundary of a convex counter-clockwise polygon: positive
// inside, negative outside. A polygon of one or two points is a point or a segment (distances
// to it are negative); an empty one is infinitely far.
double SignedDistanceToConvex(std::span<const Vec2> polygon, const Vec2& point);

// Where the segments p0-p1 and q0-q1 cross, if they do.
bool SegmentIntersection(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1,
                         Vec2* crossing);

// Distance from `point` to the segment from `a` to `b`.
double PointSegmentDistance(const Vec2& point, const Vec2& a, const Vec2& b);

}  // namespace clutterpick::core
