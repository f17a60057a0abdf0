#include "clutterpick/cell/rules.h"

#include <cmath>
#include <limits>

#include "clutterpick/core/geometry.h"

namespace clutterpick::cell {

bool LiesAboveTarget(const core::State& state, int k) {
  const core::ObjectState& target = state.objects[0];
  const core::ObjectState& o = state.objects[k];
  return o.present && o.Top() > target.Top() + core::kAboveToleranceM &&
         core::RectOverlapArea(o.Geometry().Footprint(), target.Geometry().Footprint()) > 0.0;
}

bool RestsOn(const core::State& state, int upper, int lower, const SupportTolerances& tolerances) {
  const core::ObjectState& u = state.objects[upper];
  const core::ObjectState& l = state.objects[lower];
  if (!u.present || !l.present || upper == lower) return false;
  const double bottom = u.pos.z() - 0.5 * u.size.z();
  return std::abs(bottom - l.Top()) < tolerances.rest_gap_m &&
         core::RectOverlapArea(u.Geometry().Footprint(), l.Geometry().Footprint()) >
             tolerances.rest_overlap_m2;
}

double LoadedSupportMargin(const core::State& state, int k, const SupportTolerances& tolerances) {
  const core::ObjectState& box = state.objects[k];
  if (box.pos.z() - 0.5 * box.size.z() < tolerances.rest_gap_m)
    return std::numeric_limits<double>::infinity();
  const int n = state.size();
  // The load: k and every box resting on it, directly or through others.
  thread_local std::vector<char> loaded;
  loaded.assign(n, 0);
  loaded[k] = 1;
  for (bool grew = true; grew;) {
    grew = false;
    for (int u = 0; u < n; ++u) {
      if (loaded[u] || !state.objects[u].present) continue;
      for (int l = 0; l < n && !loaded[u]; ++l) {
        if (loaded[l] && RestsOn(state, u, l, tolerances)) loaded[u] = grew = true;
      }
    }
  }
  core::Vec2 moment = core::Vec2::Zero();
  double mass = 0.0;
  for (int u = 0; u < n; ++u) {
    if (!loaded[u]) continue;
    const double volume = state.objects[u].size.prod();
    moment += volume * state.objects[u].pos.head<2>();
    mass += volume;
  }
  const core::OrientedRect footprint = box.Geometry().Footprint();
  thread_local std::vector<core::OrientedRect> supports;
  supports.clear();
  for (int l = 0; l < n; ++l) {
    if (RestsOn(state, k, l, tolerances))
      supports.push_back(state.objects[l].Geometry().Footprint());
  }
  return core::SupportMargin(footprint, supports, moment / mass);
}

std::vector<int> ToppledByRemoving(const core::State& state, int removed,
                                   const SupportTolerances& tolerances) {
  core::State after = state;
  after.objects[removed].present = false;
  const int n = state.size();
  std::vector<int> toppled;
  for (int k = 0; k < n; ++k) {
    if (k == removed || !state.objects[k].present) continue;
    // A box resting on the removed one, even partly, goes up with it at that edge and falls
    // off; another falls when the remove takes its counterweight.
    if (RestsOn(state, k, removed, tolerances) ||
        BroughtPastTippingLine(state, after, k, tolerances.remove_topple_line_m, tolerances)) {
      toppled.push_back(k);
    }
  }
  return toppled;
}

bool BroughtPastTippingLine(const core::State& before, const core::State& after, int k,
                            double line_m, const SupportTolerances& tolerances) {
  const double margin = LoadedSupportMargin(after, k, tolerances);
  if (margin >= line_m) return false;  // the common case: one margin, not two
  const double stood = LoadedSupportMargin(before, k, tolerances);
  return stood >= 0.0 && margin < stood;
}

}  // namespace clutterpick::cell
