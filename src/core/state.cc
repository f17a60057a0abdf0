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
  thread_local MovingBoxCoverage coverage;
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
  coverage.Reset(covers, kept);
  const double area = top.Area();
  for (int s = 0; s < count; ++s) {
    const Vec2 centre = local(shifts[s]);
    const double covered = coverage.Covered(centre - top.half_extent, centre + top.half_extent);
    ratios[s] = std::clamp(covered, 0.0, area) / area;
  }
}

}  // namespace clutterpick::core
