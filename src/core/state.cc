#include "clutterpick/core/state.h"

#include <array>
#include <cstdlib>
#include <span>

#include "clutterpick/core/coverage.h"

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

// The outlines of the boxes above `object`, counter-clockwise, into `covers`; their count.
size_t CoversAbove(const State& state, int object, std::array<Polygon, kMaxStateObjects>* covers) {
  const ObjectState& base = state.objects[object];
  size_t above = 0;
  for (int i = 0; i < state.size(); ++i) {
    const ObjectState& other = state.objects[i];
    if (i != object && other.present && other.Top() > base.Top() + kAboveToleranceM) {
      if (above == covers->size()) std::abort();
      (*covers)[above++] = Polygon(RectFrame(other.Geometry().Footprint()).Corners());
    }
  }
  return above;
}

// The share of `top` that the covers hide.
double HiddenShare(const RectFrame& top, std::span<const Polygon> covers) {
  return CoveredArea(top.Corners(), covers) / top.Area();
}

}  // namespace

double OcclusionRatio(const State& state, int object) {
  std::array<Polygon, kMaxStateObjects> covers;
  const size_t above = CoversAbove(state, object, &covers);
  return HiddenShare(state.objects[object].Geometry().Footprint(),
                     std::span<const Polygon>(covers.data(), above));
}

void ShiftedOcclusionRatios(const State& state, int object, const Vec2* shifts, int count,
                            double* ratios) {
  // The boxes above are the same at every shift (it does not change the object's height).
  std::array<Polygon, kMaxStateObjects> covers;
  const std::span<const Polygon> above(covers.data(), CoversAbove(state, object, &covers));
  const RectFrame top = state.objects[object].Geometry().Footprint();
  for (int s = 0; s < count; ++s) ratios[s] = HiddenShare(top.Shifted(shifts[s]), above);
}

}  // namespace clutterpick::core
