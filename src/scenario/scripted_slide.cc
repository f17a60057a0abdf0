#include "clutterpick/scenario/scripted_slide.h"

#include <algorithm>
#include <limits>

namespace clutterpick::scenario {

std::vector<core::Slide> ScriptedSupportedSlides(const core::State& state, double distance_m) {
  core::Slide slide;
  slide.distance_m = distance_m;
  const core::ObjectState& target = state.target();
  const core::OrientedRect top = target.Geometry().Footprint();

  double best_overlap = 0.0;
  double nearest = std::numeric_limits<double>::infinity();
  int nearest_index = core::kNoSupport;
  for (int i = 1; i < state.size(); ++i) {
    const core::ObjectState& other = state.objects[i];
    if (!other.present) continue;
    const double overlap = other.Top() > target.Top() + core::kAboveToleranceM
                               ? core::RectOverlapArea(top, other.Geometry().Footprint())
                               : 0.0;
    if (overlap > best_overlap) {
      best_overlap = overlap;
      slide.support = i;
    }
    const double distance = (other.pos - target.pos).head<2>().norm();
    if (distance < nearest) {
      nearest = distance;
      nearest_index = i;
    }
  }
  if (slide.support == core::kNoSupport) slide.support = nearest_index;

  core::Vec2 away = core::Vec2::Zero();
  if (slide.support != core::kNoSupport) {
    away = (target.pos - state.objects[slide.support].pos).head<2>();
    if (away.norm() > 1e-9) away.normalize();
  }
  std::vector<std::pair<double, core::Slide>> ranked;
  for (int k = 0; k < core::kSlideDirections; ++k) {
    const core::Vec2 u = core::SlideDirectionVector(k);
    core::State moved = state;
    moved.objects[0].pos.head<2>() += distance_m * u;
    // Occlusion first; alignment with "away" breaks near-ties.
    core::Slide candidate = slide;
    candidate.direction = k;
    ranked.push_back({core::OcclusionRatio(moved) - 1e-3 * u.dot(away), candidate});
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first - 1e-12; });
  std::vector<core::Slide> slides;
  for (const auto& [score, candidate] : ranked) slides.push_back(candidate);
  return slides;
}

}  // namespace clutterpick::scenario
