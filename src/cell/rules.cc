#include "clutterpick/cell/rules.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <span>

#include "clutterpick/core/coverage.h"

namespace clutterpick::cell {

bool LiesAboveTarget(const core::State& state, int k) {
  const core::ObjectState& target = state.objects[0];
  const core::ObjectState& o = state.objects[k];
  return o.present && o.Top() > target.Top() + core::kAboveToleranceM &&
         core::RectOverlapArea(o.Geometry().Footprint(), target.Geometry().Footprint()) > 0.0;
}

bool CollapseRule::Collapsed(const core::ObjectState& before, const core::ObjectState& after,
                             double tilt_after_deg, const core::Table& table) const {
  const core::Vec2 half_table = 0.5 * table.size;
  const core::Vec3& p = after.pos;
  const bool off_table =
      std::abs(p.x()) > half_table.x() || std::abs(p.y()) > half_table.y() || p.z() < 0.0;
  return tilt_after_deg > tilt_deg || before.pos.z() - p.z() > drop_m || off_table;
}

bool SharesRestingArea(const core::OrientedRect& upper, const core::OrientedRect& lower,
                       const SupportTolerances& tolerances) {
  return core::RectOverlapArea(upper, lower) > tolerances.rest_overlap_m2;
}

bool RestsOn(const core::YawBox& upper, const core::YawBox& lower,
             const SupportTolerances& tolerances) {
  return std::abs(upper.Bottom() - lower.Top()) < tolerances.rest_gap_m &&
         SharesRestingArea(upper.Footprint(), lower.Footprint(), tolerances);
}

bool RestsOn(const core::State& state, int upper, int lower, const SupportTolerances& tolerances) {
  const core::ObjectState& u = state.objects[upper];
  const core::ObjectState& l = state.objects[lower];
  return u.present && l.present && upper != lower &&
         RestsOn(u.Geometry(), l.Geometry(), tolerances);
}

namespace {

// Which boxes make up box k's load: k and every box resting on it, directly or through others.
std::array<bool, core::kMaxStateObjects> Load(const core::State& state, int k,
                                              const SupportTolerances& tolerances) {
  const int n = state.size();
  if (n > core::kMaxStateObjects) std::abort();
  std::array<bool, core::kMaxStateObjects> loaded{};
  loaded[k] = true;
  for (bool grew = true; grew;) {
    grew = false;
    for (int u = 0; u < n; ++u) {
      if (loaded[u] || !state.objects[u].present) continue;
      for (int l = 0; l < n && !loaded[u]; ++l) {
        if (loaded[l] && RestsOn(state, u, l, tolerances)) loaded[u] = grew = true;
      }
    }
  }
  return loaded;
}

}  // namespace

double LoadedSupportMargin(const core::State& state, int k, const SupportTolerances& tolerances) {
  const core::ObjectState& box = state.objects[k];
  if (box.Geometry().Bottom() < tolerances.rest_gap_m)
    return std::numeric_limits<double>::infinity();
  // The load's centre of mass, by volume (uniform density).
  const std::array<bool, core::kMaxStateObjects> loaded = Load(state, k, tolerances);
  core::Vec2 moment = core::Vec2::Zero();
  double mass = 0.0;
  for (int u = 0; u < state.size(); ++u) {
    if (!loaded[u]) continue;
    const double volume = state.objects[u].size.prod();
    moment += volume * state.objects[u].pos.head<2>();
    mass += volume;
  }
  std::array<core::RectFrame, core::kMaxStateObjects> supports;
  int count = 0;
  for (int l = 0; l < state.size(); ++l) {
    if (RestsOn(state, k, l, tolerances))
      supports[count++] = state.objects[l].Geometry().Footprint();
  }
  return core::SupportMargin(box.Geometry().Footprint(),
                             std::span<const core::RectFrame>(supports.data(), count),
                             moment / mass);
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
