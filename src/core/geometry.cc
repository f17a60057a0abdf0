#include "clutterpick/core/geometry.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>

namespace clutterpick::core {

// Direct-mapped on a hash of the angle's bits; an entry holds what std::cos and std::sin gave.
CosSin CosSinOf(double angle) {
  struct Entry {
    uint64_t bits;
    bool known;
    CosSin value;
  };
  constexpr int kBits = 6;
  thread_local Entry table[1 << kBits] = {};
  const uint64_t bits = std::bit_cast<uint64_t>(angle);
  Entry& e = table[(bits * 0x9e3779b97f4a7c15ull) >> (64 - kBits)];
  if (!e.known || e.bits != bits) e = {bits, true, {std::cos(angle), std::sin(angle)}};
  return e.value;
}

Vec2 OrientedRect::AxisX() const {
  const CosSin t = CosSinOf(yaw);
  return {t.c, t.s};
}

Vec2 OrientedRect::AxisY() const {
  const CosSin t = CosSinOf(yaw);
  return {-t.s, t.c};
}

namespace {

// A rectangle's corners, counter-clockwise, from its centre and its half extents along its axes.
std::array<Vec2, 4> CornersAt(const Vec2& center, const Vec2& ex, const Vec2& ey) {
  return {center - ex - ey, center + ex - ey, center + ex + ey, center - ex + ey};
}

}  // namespace

std::array<Vec2, 4> OrientedRect::Corners() const { return RectCorners(*this).corners; }

RectCorners::RectCorners(const OrientedRect& r) : rect(r) {
  // AxisX() and AxisY() from one cosine and one sine.
  const auto [c, s] = CosSinOf(r.yaw);
  ex = Vec2(c, s) * r.half_extent.x();
  ey = Vec2(-s, c) * r.half_extent.y();
  corners = CornersAt(r.center, ex, ey);
}

RectCorners RectCorners::Shifted(const Vec2& shift) const {
  RectCorners moved = *this;
  moved.rect.center += shift;
  moved.corners = CornersAt(moved.rect.center, ex, ey);
  return moved;
}

Vec2 OrientedRect::ToLocal(const Vec2& point) const { return RectFrame(*this).ToLocal(point); }

bool OrientedRect::Contains(const Vec2& point, double margin_m) const {
  return RectFrame(*this).Contains(point, margin_m);
}

OrientedRect YawBox::Footprint() const { return {center.head<2>(), yaw, 0.5 * size.head<2>()}; }

namespace {

// Twice the signed area of the polygon p[0, n), summed from its first vertex.
double TwiceArea(const Vec2* p, size_t n) {
  double twice_area = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Vec2& q = p[i + 1 == n ? 0 : i + 1];
    twice_area += p[i].x() * q.y() - q.x() * p[i].y();
  }
  return twice_area;
}

// One pass of Sutherland-Hodgman: the part of polygon in[0, n) where `side` (a vertex's side of
// the clipping line, scaled) is not negative, into out (room for 2n vertices; `sides` for n
// values). Returns the count of vertices, or -1 with `out` untouched when every vertex is inside.
template <typename Side>
inline __attribute__((always_inline)) int ClipPassBy(const Vec2* in, int n, const Side& side,
                                                     double* sides, Vec2* out) {
  bool all_inside = true;
  for (int i = 0; i < n; ++i) {
    sides[i] = side(in[i]);
    all_inside = all_inside && sides[i] >= 0;
  }
  if (all_inside) return -1;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const int next = i + 1 == n ? 0 : i + 1;
    const Vec2& p = in[i];
    const Vec2& q = in[next];
    const double sp = sides[i];
    const double sq = sides[next];
    if (sp >= 0) out[count++] = p;
    if ((sp >= 0) != (sq >= 0)) out[count++] = p + (q - p) * (sp / (sp - sq));
  }
  return count;
}

// The pass for the counter-clockwise edge from a to b: its inner side is the left.
inline __attribute__((always_inline)) int ClipPass(const Vec2* in, int n, const Vec2& a,
                                                   const Vec2& b, double* sides, Vec2* out) {
  const Vec2 edge = b - a;
  return ClipPassBy(
      in, n, [&](const Vec2& p) { return edge.x() * (p.y() - a.y()) - edge.y() * (p.x() - a.x()); },
      sides, out);
}

}  // namespace

double PolygonArea(const std::vector<Vec2>& polygon) {
  return 0.5 * TwiceArea(polygon.data(), polygon.size());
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
  // The passes alternate between the two buffers, starting in `out`, and never swap them: a
  // buffer's capacity then depends on the call alone, and a repeated call allocates nothing.
  std::vector<Vec2>* buffers[2] = {out, scratch};
  int current = 0;
  out->assign(subject.begin(), subject.end());
  thread_local std::vector<double> sides;
  for (size_t e = 0; e < clip.size() && !buffers[current]->empty(); ++e) {
    std::vector<Vec2>& polygon = *buffers[current];
    std::vector<Vec2>& next = *buffers[1 - current];
    const int n = static_cast<int>(polygon.size());
    sides.resize(n);
    next.resize(2 * static_cast<size_t>(n));  // a pass at most doubles the vertices
    const int count = ClipPass(polygon.data(), n, clip[e], clip[(e + 1) % clip.size()],
                               sides.data(), next.data());
    if (count < 0) continue;  // unchanged
    next.resize(count);
    current = 1 - current;
  }
  if (current == 1) out->assign(scratch->begin(), scratch->end());
  if (out->size() < 3) out->clear();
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

void RectPolygonInto(const RectCorners& rect, std::vector<Vec2>* out) {
  out->assign(rect.corners.begin(), rect.corners.end());
}

std::vector<Vec2> RectPolygon(const OrientedRect& rect) {
  std::vector<Vec2> polygon;
  RectPolygonInto(rect, &polygon);
  return polygon;
}

namespace {

// Rectangles whose circumscribed circles lie apart share nothing.
bool CirclesApart(const OrientedRect& a, const OrientedRect& b) {
  return (a.center - b.center).norm() >
         a.half_extent.norm() + b.half_extent.norm() + kBeyondRoundingM;
}

// The area of the overlap of two convex quadrilaterals: ClipConvexInto's passes and
// PolygonArea's sum on fixed buffers, so the same value bit for bit.
double QuadOverlapArea(const std::array<Vec2, 4>& subject, const std::array<Vec2, 4>& clip) {
  constexpr int kMax = 64;  // a pass at most doubles the vertices: 4, 8, 16, 32, 64
  Vec2 buffers[2][kMax];
  double sides[kMax / 2];
  Vec2* polygon = buffers[0];
  std::copy(subject.begin(), subject.end(), polygon);
  int count = 4;
  for (int e = 0; e < 4 && count > 0; ++e) {
    Vec2* next = polygon == buffers[0] ? buffers[1] : buffers[0];
    const int clipped = ClipPass(polygon, count, clip[e], clip[(e + 1) % 4], sides, next);
    if (clipped < 0) continue;
    polygon = next;
    count = clipped;
  }
  return count < 3 ? 0.0 : std::max(0.0, 0.5 * TwiceArea(polygon, count));
}

// Rectangles apart by more than kBeyondRoundingM along one of their four axes: their clip is
// empty, as every point it keeps lies in both to rounding, so their overlap is the clip's 0.
bool SeparatedOnAnAxis(const RectCorners& a, const RectCorners& b) {
  const Vec2 d = b.rect.center - a.rect.center;
  // Along u, a half-extent vector (its length the half extent), every distance is scaled by it.
  auto apart = [&](const Vec2& u, double length) {
    return std::abs(u.dot(d)) > std::abs(u.dot(a.ex)) + std::abs(u.dot(a.ey)) +
                                    std::abs(u.dot(b.ex)) + std::abs(u.dot(b.ey)) +
                                    kBeyondRoundingM * length;
  };
  return apart(a.ex, a.rect.half_extent.x()) || apart(a.ey, a.rect.half_extent.y()) ||
         apart(b.ex, b.rect.half_extent.x()) || apart(b.ey, b.rect.half_extent.y());
}

// The overlap of rectangles whose circumscribed circles meet.
double OverlapOfMeeting(const RectCorners& a, const RectCorners& b) {
  return SeparatedOnAnAxis(a, b) ? 0.0 : QuadOverlapArea(a.corners, b.corners);
}

}  // namespace

double RectOverlapArea(const OrientedRect& a, const OrientedRect& b) {
  return CirclesApart(a, b) ? 0.0 : OverlapOfMeeting(RectCorners(a), RectCorners(b));
}

double RectOverlapArea(const RectCorners& a, const RectCorners& b) {
  return CirclesApart(a.rect, b.rect) ? 0.0 : OverlapOfMeeting(a, b);
}

namespace {

// An axis-aligned bounding box, and whether two of them come within kBeyondRoundingM of each other.
struct Bounds {
  Vec2 lo, hi;
  bool Meets(const Bounds& other) const {
    return lo.x() <= other.hi.x() + kBeyondRoundingM && other.lo.x() <= hi.x() + kBeyondRoundingM &&
           lo.y() <= other.hi.y() + kBeyondRoundingM && other.lo.y() <= hi.y() + kBeyondRoundingM;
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
  std::vector<const std::vector<Vec2>*> first;  // each overlapping cover's clip of the base
  std::vector<double> clipped_area;
  std::vector<std::vector<Vec2>> levels;
  std::vector<Vec2> scratch;
};

// One per thread, shared by CoveredArea's forms: its buffers grow to the largest pile seen.
CoverScratch& Scratch() {
  thread_local CoverScratch scratch;
  return scratch;
}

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

// The inclusion-exclusion's sum once its first level (`first`, `clipped_area`) is known.
double SumCovers(CoverScratch& c, const std::vector<Vec2>& base) {
  if (c.levels.size() < c.overlapping.size() + 1) c.levels.resize(c.overlapping.size() + 1);
  double area = 0.0;
  for (size_t i = 0; i < c.overlapping.size(); ++i) {
    area += c.clipped_area[i];
    VisitCovers(c, i + 1, *c.first[i], 1, &area);
  }
  return std::clamp(area, 0.0, std::max(0.0, PolygonArea(base)));
}

}  // namespace

double CoveredArea(const std::vector<Vec2>& base, const std::vector<std::vector<Vec2>>& covers,
                   size_t count) {
  // Inclusion-exclusion: area(U_i A_i n B) = sum over non-empty subsets S of
  // (-1)^(|S|+1) area(n_{i in S} A_i n B). Every intersection of convex sets is convex, so each
  // term is one more clip; a subset whose intersection is empty prunes all of its supersets.
  CoverScratch& c = Scratch();
  c.overlapping.clear();
  c.bounds.clear();
  c.first.clear();
  const Bounds base_bounds = BoundsOf(base);
  for (size_t i = 0; i < count; ++i) {
    // A cover whose bounding box lies clear of the base's shares no area with it: the clip
    // would return nothing.
    const Bounds bounds = BoundsOf(covers[i]);
    if (!base_bounds.Meets(bounds)) continue;
    const size_t m = c.overlapping.size();
    if (c.clipped.size() <= m) c.clipped.resize(m + 1);
    if (c.clipped_area.size() <= m) c.clipped_area.resize(m + 1);
    ClipConvexInto(base, covers[i], &c.clipped[m], &c.scratch);
    c.clipped_area[m] = PolygonArea(c.clipped[m]);
    if (!(c.clipped_area[m] > 0.0)) continue;
    c.overlapping.push_back(&covers[i]);
    c.bounds.push_back(bounds);
  }
  // The first level's terms are the clips just made.
  for (size_t m = 0; m < c.overlapping.size(); ++m) c.first.push_back(&c.clipped[m]);
  return SumCovers(c, base);
}

double CoveredAreaOfClips(const std::vector<Vec2>& base,
                          const std::vector<std::vector<Vec2>>& covers,
                          const std::vector<std::vector<Vec2>>& clips, size_t count) {
  // A clip of positive area means the bounds meet, so CoveredArea would keep every one.
  CoverScratch& c = Scratch();
  c.overlapping.clear();
  c.bounds.clear();
  c.first.clear();
  c.clipped_area.clear();
  for (size_t i = 0; i < count; ++i) {
    c.overlapping.push_back(&covers[i]);
    c.bounds.push_back(BoundsOf(covers[i]));
    c.first.push_back(&clips[i]);
    c.clipped_area.push_back(PolygonArea(clips[i]));
  }
  return SumCovers(c, base);
}

double CoveredArea(const std::vector<Vec2>& base, const std::vector<std::vector<Vec2>>& covers) {
  return CoveredArea(base, covers, covers.size());
}

void MovingBoxCoverage::Reset(const std::vector<std::vector<Vec2>>& covers, size_t count) {
  used_ = 0;
  Add(covers, 0, count, 0);
}

void MovingBoxCoverage::Add(const std::vector<std::vector<Vec2>>& covers, size_t first,
                            size_t count, size_t depth) {
  for (size_t i = first; i < count; ++i) {
    if (levels_.size() <= depth + 1) levels_.resize(depth + 2);
    std::vector<Vec2>& next = levels_[depth + 1];
    if (depth == 0) {
      next = covers[i];
    } else {
      ClipConvexInto(levels_[depth], covers[i], &next, &scratch_);
    }
    const double area = next.empty() ? 0.0 : PolygonArea(next);
    if (!(area > 0.0)) continue;
    const size_t index = used_++;
    if (terms_.size() < used_) terms_.emplace_back();
    Term& term = terms_[index];
    term.polygon.assign(next.begin(), next.end());
    term.signed_area = depth % 2 == 0 ? area : -area;
    const Bounds bounds = BoundsOf(next);
    term.lo = bounds.lo;
    term.hi = bounds.hi;
    Add(covers, i + 1, count, depth + 1);
    terms_[index].skip = used_;
    double subtree = 0.0;
    for (size_t t = index; t < used_; ++t) subtree += terms_[t].signed_area;
    terms_[index].subtree = subtree;
  }
}

double MovingBoxCoverage::ClippedArea(const Term& term, const Vec2& lo, const Vec2& hi) {
  const Vec2 corners[4] = {lo, Vec2(hi.x(), lo.y()), hi, Vec2(lo.x(), hi.y())};
  // Whether the term's bounds lie inside edge e's side (bottom, right, top, left): then every
  // vertex of the term's own polygon is on the inner side, and the pass would leave it as is.
  const bool inside[4] = {term.lo.y() >= lo.y(), term.hi.x() <= hi.x(), term.hi.y() <= hi.y(),
                          term.lo.x() >= lo.x()};
  const Vec2* in = term.polygon.data();
  int n = static_cast<int>(term.polygon.size());
  bool unclipped = true;
  for (int e = 0, current = 0; e < 4 && n > 0; ++e) {
    if (unclipped && inside[e]) continue;
    std::vector<Vec2>& out = buffers_[current];
    if (out.size() < 2 * static_cast<size_t>(n)) out.resize(2 * static_cast<size_t>(n));
    if (sides_.size() < static_cast<size_t>(n)) sides_.resize(n);
    // ClipPass's sides of the box's edges, whose one coordinate is zero: the same values but for
    // the sign of a zero, which no vertex's side or position depends on.
    const Vec2 &a = corners[e], &b = corners[(e + 1) % 4];
    int count;
    if (e % 2 == 0) {
      const double dx = b.x() - a.x();
      count = ClipPassBy(
          in, n, [&](const Vec2& p) { return dx * (p.y() - a.y()); }, sides_.data(), out.data());
    } else {
      const double dy = b.y() - a.y();
      count = ClipPassBy(
          in, n, [&](const Vec2& p) { return -(dy * (p.x() - a.x())); }, sides_.data(), out.data());
    }
    if (count < 0) continue;  // unchanged
    in = out.data();
    n = count;
    current = 1 - current;
    unclipped = false;
  }
  return n < 3 ? 0.0 : std::max(0.0, 0.5 * TwiceArea(in, n));
}

double MovingBoxCoverage::Covered(const Vec2& lo, const Vec2& hi) {
  double area = 0.0;
  for (size_t t = 0; t < used_;) {
    const Term& term = terms_[t];
    if (term.lo.x() >= hi.x() || term.hi.x() <= lo.x() || term.lo.y() >= hi.y() ||
        term.hi.y() <= lo.y()) {
      t = term.skip;  // apart from the box, and so are the terms below it
    } else if (term.lo.x() >= lo.x() && term.hi.x() <= hi.x() && term.lo.y() >= lo.y() &&
               term.hi.y() <= hi.y()) {
      area += term.subtree;  // inside the box, and so are the terms below it
      t = term.skip;
    } else {
      const double clipped = ClippedArea(term, lo, hi);
      if (clipped > 0.0) {
        area += term.signed_area > 0.0 ? clipped : -clipped;
        ++t;
      } else {
        t = term.skip;
      }
    }
  }
  return area;
}

namespace {

template <typename Rect>
double CoveredRectArea(const Rect& base, const std::vector<Rect>& covers) {
  thread_local std::vector<std::vector<Vec2>> cover_polygons;
  thread_local std::vector<Vec2> base_polygon;
  if (cover_polygons.size() < covers.size()) cover_polygons.resize(covers.size());
  for (size_t i = 0; i < covers.size(); ++i) RectPolygonInto(covers[i], &cover_polygons[i]);
  RectPolygonInto(base, &base_polygon);
  return CoveredArea(base_polygon, cover_polygons, covers.size());
}

template <typename Rect>
double RectSupportMargin(const Rect& footprint, const std::vector<Rect>& supports,
                         const Vec2& point) {
  thread_local std::vector<Vec2> base, support_polygon, overlap, scratch, contact, hull;
  RectPolygonInto(footprint, &base);
  contact.clear();
  for (const Rect& support : supports) {
    RectPolygonInto(support, &support_polygon);
    ClipConvexInto(base, support_polygon, &overlap, &scratch);
    contact.insert(contact.end(), overlap.begin(), overlap.end());
  }
  ConvexHullInto(&contact, &hull);
  return SignedDistanceToConvex(hull, point);
}

}  // namespace

double CoveredArea(const OrientedRect& base, const std::vector<OrientedRect>& covers) {
  return CoveredRectArea(base, covers);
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
  return RectSupportMargin(footprint, supports, point);
}

double SupportMargin(const RectCorners& footprint, const std::vector<RectCorners>& supports) {
  return RectSupportMargin(footprint, supports, footprint.rect.center);
}

SupportCover CoverAndMargin(const RectCorners& footprint,
                            const std::vector<RectCorners>& supports) {
  // CoveredArea's first level and SupportMargin's overlaps are the same clips. SupportMargin
  // takes every clip's vertices; CoveredArea keeps the clips of positive area of the covers
  // whose bounds meet the footprint's, and clips no other.
  thread_local std::vector<Vec2> base, hull, contact;
  thread_local std::vector<std::vector<Vec2>> polygons, clips;
  RectPolygonInto(footprint, &base);
  if (polygons.size() < supports.size()) polygons.resize(supports.size());
  if (clips.size() < supports.size()) clips.resize(supports.size());
  CoverScratch& c = Scratch();
  c.overlapping.clear();
  c.bounds.clear();
  c.first.clear();
  c.clipped_area.clear();
  contact.clear();
  const Bounds base_bounds = BoundsOf(base);
  for (size_t i = 0; i < supports.size(); ++i) {
    RectPolygonInto(supports[i], &polygons[i]);
    ClipConvexInto(base, polygons[i], &clips[i], &c.scratch);
    contact.insert(contact.end(), clips[i].begin(), clips[i].end());
    const Bounds bounds = BoundsOf(polygons[i]);
    const double area = PolygonArea(clips[i]);
    if (!base_bounds.Meets(bounds) || !(area > 0.0)) continue;
    c.overlapping.push_back(&polygons[i]);
    c.bounds.push_back(bounds);
    c.first.push_back(&clips[i]);
    c.clipped_area.push_back(area);
  }
  SupportCover out;
  out.covered_area = SumCovers(c, base);
  ConvexHullInto(&contact, &hull);
  out.margin = SignedDistanceToConvex(hull, footprint.rect.center);
  return out;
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
