#include "clutterpick/core/state.h"

#include <algorithm>
#include <limits>

namespace clutterpick::core {

std::vector<int> TargetFirstOrder(const Scene& scene) {
  const int target = scene.TargetIndex();
  std::vector<int> order;
  if (target >= 0) order.push_back(target);
  for (int i = 0; i < static_cast<int>(scene.objects.size()); ++i) {
    if (i != target) order.push_back(i);
  }
  return order;
}

State StateFromScene(const Scene& scene) {
  State state;
  for (int index : TargetFirstOrder(scene)) {
    const Box& box = scene.objects[index];
    state.objects.push_back({box.pos, box.yaw, box.size, true});
  }
  return state;
}

double OcclusionRatio(const State& state) { return OcclusionRatio(state, 0); }

namespace {

// The outlines of the boxes above `object`, as counter-clockwise polygons in covers[0, count).
size_t CoversAbove(const State& state, int object, std::vector<std::vector<Vec2>>* covers) {
  const ObjectState& base = state.objects[object];
  size_t above = 0;
  for (int i = 0; i < state.size(); ++i) {
    const ObjectState& other = state.objects[i];
    if (i != object && other.present && other.Top() > base.Top() + kAboveToleranceM) {
      if (covers->size() <= above) covers->emplace_back();
      RectPolygonInto(other.Geometry().Footprint(), &(*covers)[above++]);
    }
  }
  return above;
}

// One pass of Sutherland-Hodgman against the side of an axis-aligned box where
// sign * (p[axis] - bound) >= 0, from in[0, n) into out (room for 2n vertices).
int BoxPass(const Vec2* in, int n, int axis, double bound, double sign, Vec2* out) {
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const Vec2& p = in[i];
    const Vec2& q = in[i + 1 == n ? 0 : i + 1];
    const double sp = sign * (p[axis] - bound), sq = sign * (q[axis] - bound);
    if (sp >= 0) out[count++] = p;
    if ((sp >= 0) != (sq >= 0)) out[count++] = p + (q - p) * (sp / (sp - sq));
  }
  return count;
}

// The area of the part of a convex polygon inside the axis-aligned box [lo, hi].
double BoxClipArea(const std::vector<Vec2>& polygon, const Vec2& lo, const Vec2& hi,
                   std::vector<Vec2> buffers[2]) {
  int n = static_cast<int>(polygon.size());
  const Vec2* in = polygon.data();
  const double bounds[4] = {lo.x(), lo.y(), hi.x(), hi.y()};
  for (int side = 0; side < 4 && n > 0; ++side) {
    std::vector<Vec2>& out = buffers[side % 2];
    if (out.size() < 2 * static_cast<size_t>(n)) out.resize(2 * static_cast<size_t>(n));
    n = BoxPass(in, n, side % 2, bounds[side], side < 2 ? 1.0 : -1.0, out.data());
    in = out.data();
  }
  if (n < 3) return 0.0;
  double twice_area = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec2& p = in[i];
    const Vec2& q = in[i + 1 == n ? 0 : i + 1];
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  return std::max(0.0, 0.5 * twice_area);
}

// Inclusion-exclusion's terms for covers that stay put while an axis-aligned box moves: each
// non-empty intersection of covers, with its sign, bounds and area, in depth-first order. The
// terms below a term intersect it with further covers, so they lie inside it: `skip` passes
// them, and `subtree` sums the signed areas of the term and of those below it.
struct CoverTerm {
  std::vector<Vec2> polygon;
  double signed_area = 0.0, subtree = 0.0;
  Vec2 lo, hi;
  size_t skip = 0;
};

struct CoverTerms {
  std::vector<CoverTerm> terms;  // terms[0, used)
  size_t used = 0;
  std::vector<std::vector<Vec2>> levels;  // the region each depth intersects further
  std::vector<Vec2> scratch;

  // Adds the terms that intersect levels[depth] (the intersection of `depth` covers) with
  // further covers of covers[first, count).
  void Add(const std::vector<std::vector<Vec2>>& covers, size_t first, size_t count, size_t depth) {
    for (size_t i = first; i < count; ++i) {
      if (levels.size() <= depth + 1) levels.resize(depth + 2);
      std::vector<Vec2>& next = levels[depth + 1];
      if (depth == 0) {
        next = covers[i];
      } else {
        ClipConvexInto(levels[depth], covers[i], &next, &scratch);
      }
      const double area = next.empty() ? 0.0 : PolygonArea(next);
      if (!(area > 0.0)) continue;
      const size_t index = used++;
      if (terms.size() < used) terms.emplace_back();
      CoverTerm& term = terms[index];
      term.polygon.assign(next.begin(), next.end());
      term.signed_area = depth % 2 == 0 ? area : -area;
      term.lo = term.hi = next.front();
      for (const Vec2& p : next) {
        term.lo = term.lo.cwiseMin(p);
        term.hi = term.hi.cwiseMax(p);
      }
      Add(covers, i + 1, count, depth + 1);
      terms[index].skip = used;
      double subtree = 0.0;
      for (size_t t = index; t < used; ++t) subtree += terms[t].signed_area;
      terms[index].subtree = subtree;
    }
  }

  // The area of the box [lo, hi] that the covers' union covers.
  double Covered(const Vec2& lo, const Vec2& hi, std::vector<Vec2> buffers[2]) const {
    double area = 0.0;
    for (size_t t = 0; t < used;) {
      const CoverTerm& term = terms[t];
      if (term.lo.x() >= hi.x() || term.hi.x() <= lo.x() || term.lo.y() >= hi.y() ||
          term.hi.y() <= lo.y()) {
        t = term.skip;  // apart from the box, and so are the terms below it
      } else if (term.lo.x() >= lo.x() && term.hi.x() <= hi.x() && term.lo.y() >= lo.y() &&
                 term.hi.y() <= hi.y()) {
        area += term.subtree;  // inside the box, and so are the terms below it
        t = term.skip;
      } else {
        const double clipped = BoxClipArea(term.polygon, lo, hi, buffers);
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
};

}  // namespace

double OcclusionRatio(const State& state, int object) {
  thread_local std::vector<std::vector<Vec2>> covers;
  thread_local std::vector<Vec2> top_polygon;
  const size_t above = CoversAbove(state, object, &covers);
  const OrientedRect top = state.objects[object].Geometry().Footprint();
  RectPolygonInto(top, &top_polygon);
  return CoveredArea(top_polygon, covers, above) / top.Area();
}

void ShiftedOcclusionRatios(const State& state, int object, const Vec2* shifts, int count,
                            double* ratios) {
  // In the object's frame its top at each shift is an axis-aligned box, and the covers stay
  // put: their intersections are worked out once, and a shift clips only the terms its box
  // cuts. The boxes above are the same at every shift (it does not change the object's height).
  thread_local std::vector<std::vector<Vec2>> covers;
  thread_local CoverTerms terms;
  thread_local std::vector<Vec2> buffers[2];
  const OrientedRect top = state.objects[object].Geometry().Footprint();
  const Vec2 axis_x = top.AxisX(), axis_y = top.AxisY();
  auto local = [&](const Vec2& v) { return Vec2(v.dot(axis_x), v.dot(axis_y)); };
  // Only covers that some shifted top can meet.
  Vec2 reach = top.half_extent;
  for (int s = 0; s < count; ++s)
    reach = reach.cwiseMax(top.half_extent + local(shifts[s]).cwiseAbs());
  size_t kept = 0;
  const size_t above = CoversAbove(state, object, &covers);
  for (size_t i = 0; i < above; ++i) {
    std::vector<Vec2>& cover = covers[i];
    Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (Vec2& p : cover) {
      p = local(p - top.center);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (lo.x() < reach.x() && hi.x() > -reach.x() && lo.y() < reach.y() && hi.y() > -reach.y()) {
      std::swap(covers[kept++], cover);
    }
  }
  terms.used = 0;
  terms.Add(covers, 0, kept, 0);
  const double area = top.Area();
  for (int s = 0; s < count; ++s) {
    const Vec2 centre = local(shifts[s]);
    const double covered =
        terms.Covered(centre - top.half_extent, centre + top.half_extent, buffers);
    ratios[s] = std::clamp(covered, 0.0, area) / area;
  }
}

}  // namespace clutterpick::core
