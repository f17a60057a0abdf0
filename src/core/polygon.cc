#include "clutterpick/core/polygon.h"

#include <algorithm>
#include <limits>

namespace clutterpick::core {

double PolygonArea(std::span<const Vec2> polygon) {
  double twice_area = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& p = polygon[i];
    const Vec2& q = polygon[i + 1 == polygon.size() ? 0 : i + 1];
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * twice_area;
}

Vec2 PolygonCentroid(std::span<const Vec2> polygon) {
  double twice_area = 0.0;
  Vec2 weighted = Vec2::Zero();
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& p = polygon[i];
    const Vec2& q = polygon[(i + 1) % polygon.size()];
    const double cross = p.x() * q.y() - q.x() * p.y();
    twice_area += cross;
    weighted += cross * (p + q);
  }
  return weighted / (3.0 * twice_area);
}

namespace {

// Appends `v` unless it repeats the last vertex: a vertex on the clipping line would otherwise
// come out twice, and the copies would pile up pass after pass.
void PushDistinct(const Vec2& v, Polygon* out) {
  if (out->empty() || (*out)[out->size() - 1] != v) out->push_back(v);
}

// One pass of Sutherland-Hodgman: the part of `in` on the inner (left) side of the line from a
// to b, into `out`. False, with `out` untouched, when every vertex is inside already.
bool ClipByEdge(const Polygon& in, const Vec2& a, const Vec2& b, Polygon* out) {
  const Vec2 edge = b - a;
  std::array<double, Polygon::kCapacity> sides;
  bool all_inside = true;
  for (int i = 0; i < in.size(); ++i) {
    sides[i] = edge.x() * (in[i].y() - a.y()) - edge.y() * (in[i].x() - a.x());
    all_inside = all_inside && sides[i] >= 0;
  }
  if (all_inside) return false;
  out->clear();
  for (int i = 0; i < in.size(); ++i) {
    const int next = i + 1 == in.size() ? 0 : i + 1;
    const Vec2& p = in[i];
    const Vec2& q = in[next];
    const double sp = sides[i], sq = sides[next];
    if (sp >= 0) PushDistinct(p, out);
    if ((sp >= 0) != (sq >= 0)) PushDistinct(p + (q - p) * (sp / (sp - sq)), out);
  }
  if (out->size() > 1 && (*out)[0] == (*out)[out->size() - 1]) out->pop_back();
  return true;
}

}  // namespace

Polygon ClipConvex(std::span<const Vec2> subject, std::span<const Vec2> clip) {
  Polygon buffers[2];
  buffers[0] = Polygon(subject);
  int current = 0;
  for (size_t e = 0; e < clip.size() && buffers[current].size() >= 3; ++e) {
    const Vec2& a = clip[e];
    const Vec2& b = clip[e + 1 == clip.size() ? 0 : e + 1];
    if (ClipByEdge(buffers[current], a, b, &buffers[1 - current])) current = 1 - current;
  }
  if (buffers[current].size() < 3) buffers[current].clear();
  return buffers[current];
}

Polygon ConvexHull(std::span<Vec2> points) {
  std::sort(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto distinct = std::unique(points.begin(), points.end());
  const std::span<const Vec2> p(points.begin(), distinct);
  Polygon hull;
  if (p.size() < 3) {
    for (const Vec2& v : p) hull.push_back(v);
    return hull;
  }
  // Whether b turns left of the line from o through a.
  auto turns_left = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x()) > 0;
  };
  auto add = [&](const Vec2& v, int floor) {
    while (hull.size() >= floor + 2 && !turns_left(hull[hull.size() - 2], hull[hull.size() - 1], v))
      hull.pop_back();
    hull.push_back(v);
  };
  for (const Vec2& v : p) add(v, 0);  // lower hull
  const int lower = hull.size() - 1;
  for (size_t i = p.size() - 1; i > 0; --i) add(p[i - 1], lower);  // upper hull
  hull.pop_back();                                                 // the first point, again
  return hull;
}

bool ConvexContains(std::span<const Vec2> polygon, const Vec2& point, double margin_m) {
  if (polygon.size() < 3) return false;
  for (size_t e = 0; e < polygon.size(); ++e) {
    const Vec2& a = polygon[e];
    const Vec2& b = polygon[(e + 1) % polygon.size()];
    const Vec2 edge = b - a;
    const double length = edge.norm();
    if (length == 0.0) continue;
    // Signed distance to the inner (left) side of the edge.
    const double inside =
        (edge.x() * (point.y() - a.y()) - edge.y() * (point.x() - a.x())) / length;
    if (inside < margin_m) return false;
  }
  return true;
}

double SignedDistanceToConvex(std::span<const Vec2> polygon, const Vec2& point) {
  if (polygon.empty()) return -std::numeric_limits<double>::infinity();
  if (polygon.size() == 1) return -(polygon[0] - point).norm();
  double nearest = std::numeric_limits<double>::infinity();
  for (size_t e = 0; e < polygon.size(); ++e) {
    nearest = std::min(nearest,
                       PointSegmentDistance(point, polygon[e], polygon[(e + 1) % polygon.size()]));
  }
  return ConvexContains(polygon, point) ? nearest : -nearest;
}

bool SegmentIntersection(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1,
                         Vec2* crossing) {
  const Vec2 r = p1 - p0;
  const Vec2 s = q1 - q0;
  const double denom = r.x() * s.y() - r.y() * s.x();
  if (denom == 0.0) return false;  // parallel
  const Vec2 d = q0 - p0;
  const double t = (d.x() * s.y() - d.y() * s.x()) / denom;
  const double u = (d.x() * r.y() - d.y() * r.x()) / denom;
  if (t < 0.0 || t > 1.0 || u < 0.0 || u > 1.0) return false;
  *crossing = p0 + t * r;
  return true;
}

double PointSegmentDistance(const Vec2& point, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length_sq = ab.squaredNorm();
  const double t = length_sq > 0.0 ? std::clamp((point - a).dot(ab) / length_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - point).norm();
}

}  // namespace clutterpick::core
