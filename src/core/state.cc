#include "clutterpick/core/state.h"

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

double OcclusionRatio(const State& state, int object) {
  const Vec2 still = Vec2::Zero();
  double ratio = 0.0;
  ShiftedOcclusionRatios(state, object, &still, 1, &ratio);
  return ratio;
}

void ShiftedOcclusionRatios(const State& state, int object, const Vec2* shifts, int count,
                            double* ratios) {
  // The boxes above are the same at every shift (it does not change the object's height).
  const ObjectState& base = state.objects[object];
  thread_local std::vector<std::vector<Vec2>> covers;
  thread_local std::vector<Vec2> top_polygon;
  size_t above = 0;
  for (int i = 0; i < state.size(); ++i) {
    const ObjectState& other = state.objects[i];
    if (i != object && other.present && other.Top() > base.Top() + kAboveToleranceM) {
      if (covers.size() <= above) covers.emplace_back();
      RectPolygonInto(other.Geometry().Footprint(), &covers[above++]);
    }
  }
  // The top's corners at each shift from one cosine and sine.
  const RectCorners top(base.Geometry().Footprint());
  for (int s = 0; s < count; ++s) {
    const RectCorners moved = top.Shifted(shifts[s]);
    RectPolygonInto(moved, &top_polygon);
    ratios[s] = CoveredArea(top_polygon, covers, above) / moved.rect.Area();
  }
}

}  // namespace clutterpick::core
