#include "clutterpick/core/geometry.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>

namespace clutterpick::core {

Vec2 OrientedRect::AxisX() const { return {std::cos(yaw), std::sin(yaw)}; }
Vec2 OrientedRect::AxisY() const { return {-std::sin(yaw), std::cos(yaw)}; }

std::array<Vec2, 4> OrientedRect::Corners() const {
  const Vec2 ex = AxisX() * half_extent.x();
  const Vec2 ey = AxisY() * half_extent.y();
  return {center - ex - ey, center + ex - ey, center + ex + ey, center - ex + ey};
}

Vec2 OrientedRect::ToLocal(const Vec2& point) const { return RectFrame(*this).ToLocal(point); }

bool OrientedRect::Contains(const Vec2& point, double margin_m) const {
  return RectFrame(*this).Contains(point, margin_m);
}

OrientedRect YawBox::Footprint() const { return {center.head<2>(), yaw, 0.5 * size.head<2>()}; }

double PolygonArea(const std::vector<Vec2>& polygon) {
  double twice_area = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& p = polygon[i];
    const Vec2& q = polygon[(i + 1) % polygon.size()];
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * twice_area;
}

Vec2 PolygonCentroid(const std::vector<Vec2>& polygon) {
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

void ClipConvexInto(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip,
                    std::vector<Vec2>* out, std::vector<Vec2>* scratch) {
  std::vector<Vec2>& output = *out;
  std::vector<Vec2>& input = *scratch;
  output.assign(subject.begin(), subject.end());
  for (size_t e = 0; e < clip.size() && !output.empty(); ++e) {
    const Vec2& a = clip[e];
    const Vec2& b = clip[(e + 1) % clip.size()];
    const Vec2 edge = b - a;
    // Positive on the inner (left) side of a counter-clockwise edge.
    auto side = [&](const Vec2& p) {
      return edge.x() * (p.y() - a.y()) - edge.y() * (p.x() - a.x());
    };
    input.swap(output);
    output.clear();
    for (size_t i = 0; i < input.size(); ++i) {
      const Vec2& p = input[i];
      const Vec2& q = input[(i + 1) % input.size()];
      const double sp = side(p);
      const double sq = side(q);
      if (sp >= 0) output.push_back(p);
      if ((sp >= 0) != (sq >= 0)) output.push_back(p + (q - p) * (sp / (sp - sq)));
    }
  }
  if (output.size() < 3) output.clear();
}

std::vector<Vec2> ClipConvex(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip) {
  std::vector<Vec2> output, scratch;
  ClipConvexInto(subject, clip, &output, &scratch);
  return output;
}

void RectPolygonInto(const OrientedRect& rect, std::vector<Vec2>* out) {
  const auto corners = rect.Corners();
  out->assign(corners.begin(), corners.end());
}

std::vector<Vec2> RectPolygon(const OrientedRect& rect) {
  std::vector<Vec2> polygon;
  RectPolygonInto(rect, &polygon);
  return polygon;
}

namespace {

// Shapes further apart than this (m) clip to nothing, whatever the rounding.
constexpr double kApartM = 1e-7;

}  // namespace

double RectOverlapArea(const OrientedRect& a, const OrientedRect& b) {
  // Rectangles whose circumscribed circles lie apart share nothing.
  if ((a.center - b.center).norm() > a.half_extent.norm() + b.half_extent.norm() + kApartM) {
    return 0.0;
  }
  thread_local std::vector<Vec2> pa, pb, overlap, scratch;
  RectPolygonInto(a, &pa);
  RectPolygonInto(b, &pb);
  ClipConvexInto(pa, pb, &overlap, &scratch);
  return std::max(0.0, PolygonArea(overlap));
}

namespace {

// An axis-aligned bounding box, and whether two of them come within kApartM of each other.
struct Bounds {
  Vec2 lo, hi;
  bool Meets(const Bounds& other) const {
    return lo.x() <= other.hi.x() + kApartM && other.lo.x() <= hi.x() + kApartM &&
           lo.y() <= other.hi.y() + kApartM && other.lo.y() <= hi.y() + kApartM;
  }
};

Bounds BoundsOf(const std::vector<Vec2>& polygon) {
  Bounds b{Vec2::Constant(std::numeric_limits<double>::infinity()),
           Vec2::Constant(-std::numeric_limits<double>::infinity())};
  for (const Vec2& p : polygon) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

// Buffers of CoveredArea: the covers that overlap the base, each one's bounds and its clip of
// the base, and one clipped region per deeper level of the inclusion-exclusion.
struct CoverScratch {
  std::vector<const std::vector<Vec2>*> overlapping;
  std::vector<Bounds> bounds;
  std::vector<std::vector<Vec2>> clipped;
  std::vector<double> clipped_area;
  std::vector<std::vector<Vec2>> levels;
  std::vector<Vec2> scratch;
};

// Adds the terms of the subsets that start at or after `first` under `region` (depth terms in).
void VisitCovers(CoverScratch& c, size_t first, const std::vector<Vec2>& region, size_t depth,
                 double* area) {
  std::vector<Vec2>& next = c.levels[depth];
  const Bounds region_bounds = BoundsOf(region);
  for (size_t i = first; i < c.overlapping.size(); ++i) {
    if (!region_bounds.Meets(c.bounds[i])) continue;  // the clip would be empty
    ClipConvexInto(region, *c.overlapping[i], &next, &c.scratch);
    const double next_area = PolygonArea(next);
    if (next.empty() || next_area <= 0.0) continue;
    *area += (depth % 2 == 0 ? 1.0 : -1.0) * next_area;
    VisitCovers(c, i + 1, next, depth + 1, area);
  }
}

}  // namespace

double CoveredArea(const std::vector<Vec2>& base, const std::vector<std::vector<Vec2>>& covers,
                   size_t count) {
  // Inclusion-exclusion: area(U_i A_i n B) = sum over non-empty subsets S of
  // (-1)^(|S|+1) area(n_{i in S} A_i n B). Every intersection of convex sets is convex, so each
  // term is one more clip; a subset whose intersection is empty prunes all of its supersets.
  thread_local CoverScratch c;
  c.overlapping.clear();
  c.bounds.clear();
  const Bounds base_bounds = BoundsOf(base);
  for (size_t i = 0; i < count; ++i) {
    // A cover whose bounding box lies clear of the base's shares no area with it: the clip
    // would return nothing.
    const Bounds bounds = BoundsOf(covers[i]);
    if (!base_bounds.Meets(bounds)) continue;
    const size_t m = c.overlapping.size();
    if (c.clipped.size() <= m) {
      c.clipped.resize(m + 1);
      c.clipped_area.resize(m + 1);
    }
    ClipConvexInto(base, covers[i], &c.clipped[m], &c.scratch);
    c.clipped_area[m] = PolygonArea(c.clipped[m]);
    if (!(c.clipped_area[m] > 0.0)) continue;
    c.overlapping.push_back(&covers[i]);
    c.bounds.push_back(bounds);
  }
  if (c.levels.size() < c.overlapping.size() + 1) c.levels.resize(c.overlapping.size() + 1);
  // The first level's terms are the clips just made.
  double area = 0.0;
  for (size_t i = 0; i < c.overlapping.size(); ++i) {
    area += c.clipped_area[i];
    VisitCovers(c, i + 1, c.clipped[i], 1, &area);
  }
  return std::clamp(area, 0.0, std::max(0.0, PolygonArea(base)));
}

double CoveredArea(const std::vector<Vec2>& base, const std::vector<std::vector<Vec2>>& covers) {
  return CoveredArea(base, covers, covers.size());
}

double CoveredArea(const OrientedRect& base, const std::vector<OrientedRect>& covers) {
  thread_local std::vector<std::vector<Vec2>> cover_polygons;
  thread_local std::vector<Vec2> base_polygon;
  if (cover_polygons.size() < covers.size()) cover_polygons.resize(covers.size());
  for (size_t i = 0; i < covers.size(); ++i) RectPolygonInto(covers[i], &cover_polygons[i]);
  RectPolygonInto(base, &base_polygon);
  return CoveredArea(base_polygon, cover_polygons, covers.size());
}

void ConvexHullInto(std::vector<Vec2>* points_in, std::vector<Vec2>* hull_out) {
  std::vector<Vec2>& points = *points_in;
  std::vector<Vec2>& hull = *hull_out;
  std::sort(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) {
    hull.assign(points.begin(), points.end());
    return;
  }
  auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  hull.resize(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i > 0; --i) {  // upper hull
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k - 1);
}

std::vector<Vec2> ConvexHull(std::vector<Vec2> points) {
  std::vector<Vec2> hull;
  ConvexHullInto(&points, &hull);
  return hull;
}

bool ConvexContains(const std::vector<Vec2>& polygon, const Vec2& point, double margin_m) {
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

double SignedDistanceToConvex(const std::vector<Vec2>& polygon, const Vec2& point) {
  if (polygon.empty()) return -std::numeric_limits<double>::infinity();
  if (polygon.size() == 1) return -(polygon[0] - point).norm();
  double nearest = std::numeric_limits<double>::infinity();
  for (size_t e = 0; e < polygon.size(); ++e) {
    nearest = std::min(nearest,
                       PointSegmentDistance(point, polygon[e], polygon[(e + 1) % polygon.size()]));
  }
  return ConvexContains(polygon, point) ? nearest : -nearest;
}

double SupportMargin(const OrientedRect& footprint, const std::vector<OrientedRect>& supports) {
  return SupportMargin(footprint, supports, footprint.center);
}

double SupportMargin(const OrientedRect& footprint, const std::vector<OrientedRect>& supports,
                     const Vec2& point) {
  thread_local std::vector<Vec2> base, support_polygon, overlap, scratch, contact, hull;
  RectPolygonInto(footprint, &base);
  contact.clear();
  for (const OrientedRect& support : supports) {
    RectPolygonInto(support, &support_polygon);
    ClipConvexInto(base, support_polygon, &overlap, &scratch);
    contact.insert(contact.end(), overlap.begin(), overlap.end());
  }
  ConvexHullInto(&contact, &hull);
  return SignedDistanceToConvex(hull, point);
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

bool SegmentIntersectsRect(const Vec2& a, const Vec2& b, const OrientedRect& rect,
                           double margin_m) {
  return RectFrame(rect).SegmentIntersects(a, b, margin_m);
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

double PointSegmentDistance(const Vec2& point, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length_sq = ab.squaredNorm();
  const double t = length_sq > 0.0 ? std::clamp((point - a).dot(ab) / length_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - point).norm();
}

double PointBoxDistance(const Vec3& point, const YawBox& box) {
  const OrientedRect footprint = box.Footprint();
  const Vec2 local = footprint.ToLocal(point.head<2>());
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
  const OrientedRect ra = a.Footprint();
  const OrientedRect rb = b.Footprint();
  for (const Vec2& axis : {ra.AxisX(), ra.AxisY(), rb.AxisX(), rb.AxisY()}) {
    auto project = [&](const OrientedRect& r) {
      const double c = r.center.dot(axis);
      const double h = r.half_extent.x() * std::abs(r.AxisX().dot(axis)) +
                       r.half_extent.y() * std::abs(r.AxisY().dot(axis));
      return std::pair{c - h, c + h};
    };
    const auto [a_lo, a_hi] = project(ra);
    const auto [b_lo, b_hi] = project(rb);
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
