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
  const ObjectState& base = state.objects[object];
  const OrientedRect top = base.Geometry().Footprint();
  thread_local std::vector<OrientedRect> covers;
  covers.clear();
  for (int i = 0; i < state.size(); ++i) {
    const ObjectState& other = state.objects[i];
    if (i != object && other.present && other.Top() > base.Top() + kAboveToleranceM) {
      covers.push_back(other.Geometry().Footprint());
    }
  }
  return CoveredArea(top, covers) / top.Area();
}

}  // namespace clutterpick::core
