#include "clutterpick/perception/belief.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace clutterpick::perception {

using core::OrientedRect;
using core::Vec2;
using core::Vec3;

bool BuildParticleState(const Belief& belief, const std::vector<int>& choice,
                        const Vec3& target_size, const BeliefConfig& config, core::State* state) {
  const size_t n = belief.hypotheses.size();
  std::vector<OrientedRect> rects(n);
  for (size_t i = 0; i < n; ++i) rects[i] = belief.hypotheses[i][choice[i]];
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return belief.top_z[a] < belief.top_z[b]; });

  bool valid = true;
  std::vector<double> bottom(n, 0.0);
  const double tol = config.support.rest_gap_m;
  for (size_t a = 0; a < n; ++a) {
    const size_t i = order[a];
    const double top = belief.top_z[i];
    double support = 0.0;
    for (size_t b = 0; b < a; ++b) {
      const size_t j = order[b];
      if (belief.top_z[j] >= top - tol) continue;  // not below
      if (!cell::SharesRestingArea(rects[i], rects[j], config.support)) continue;
      if (i == 0) {
        // The target's height is known: what lies under it must not reach into it.
        if (belief.top_z[j] > top - target_size.z() + tol) valid = false;
      }
      support = std::max(support, belief.top_z[j]);
    }
    bottom[i] = i == 0 ? top - target_size.z() : support;
    if (top - bottom[i] < core::kMinEdgeM - 1e-9) {
      valid = false;
      bottom[i] = std::max(0.0, top - core::kMinEdgeM);
    }
  }

  state->objects.assign(n, {});
  for (size_t i = 0; i < n; ++i) {
    core::ObjectState& o = state->objects[i];
    o.pos = Vec3(rects[i].center.x(), rects[i].center.y(), 0.5 * (belief.top_z[i] + bottom[i]));
    o.yaw = rects[i].yaw;
    o.size = Vec3(2.0 * rects[i].half_extent.x(), 2.0 * rects[i].half_extent.y(),
                  belief.top_z[i] - bottom[i]);
    o.present = true;
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (core::PenetrationDepth(state->objects[i].Geometry(), state->objects[j].Geometry()) >
          core::kMaxInterpenetrationM) {
        valid = false;
      }
    }
  }
  return valid;
}

Belief PriorBelief(const Perception& perception, core::Rng& rng, const BeliefConfig& config) {
  Belief belief;
  const core::Observation& observation = perception.observation;
  // The target first: known size, poses from the perception stage.
  belief.colors.push_back(perception.target_color);
  belief.observed_box.push_back(observation.target);
  belief.top_z.push_back(perception.target_top_z);
  belief.hypotheses.push_back(perception.target_poses);
  for (int b = 0; b < static_cast<int>(observation.boxes.size()); ++b) {
    if (b == observation.target) continue;
    belief.colors.push_back(observation.boxes[b].color);
    belief.observed_box.push_back(b);
    belief.top_z.push_back(perception.segmentation.regions[b].top_z);
    belief.hypotheses.push_back(perception.boxes[b].extents);
  }
  if (belief.hypotheses.front().empty()) return belief;  // no pose fits the target: no belief

  belief.combinations = 1.0;
  for (const auto& h : belief.hypotheses) belief.combinations *= static_cast<double>(h.size());

  const size_t n = belief.hypotheses.size();
  std::vector<core::State> states;
  core::State state;
  std::vector<int> choice(n, 0);
  if (belief.combinations <= config.particles) {
    // Small enough: every combination, in mixed-radix order.
    for (long index = 0; index < static_cast<long>(belief.combinations); ++index) {
      long rest = index;
      for (size_t i = 0; i < n; ++i) {
        const long count = static_cast<long>(belief.hypotheses[i].size());
        choice[i] = static_cast<int>(rest % count);
        rest /= count;
      }
      if (BuildParticleState(belief, choice, perception.target_size, config, &state)) {
        states.push_back(state);
      }
    }
  } else {
    // Stratified: each object walks through its own shuffled hypotheses, so every hypothesis
    // of every object appears at least once when it has no more than K of them.
    std::vector<std::vector<int>> shuffled(n);
    for (size_t i = 0; i < n; ++i) {
      shuffled[i].resize(belief.hypotheses[i].size());
      std::iota(shuffled[i].begin(), shuffled[i].end(), 0);
      for (size_t k = shuffled[i].size(); k > 1; --k) {
        std::swap(shuffled[i][k - 1], shuffled[i][rng.UniformInt(static_cast<int>(k))]);
      }
    }
    const long attempts = static_cast<long>(config.particles) * config.attempts_per_particle;
    for (long k = 0; k < attempts && static_cast<int>(states.size()) < config.particles; ++k) {
      for (size_t i = 0; i < n; ++i) {
        const auto& order = shuffled[i];
        // The first K draws walk the strata; later ones (after rejections) are random.
        choice[i] = k < config.particles ? order[k % order.size()]
                                         : order[rng.UniformInt(static_cast<int>(order.size()))];
      }
      if (BuildParticleState(belief, choice, perception.target_size, config, &state)) {
        states.push_back(state);
      }
    }
  }
  if (states.empty()) {
    // Every combination breaks a physical rule (a misfitted image): keep the smallest one,
    // heights as measured, rather than an empty belief the planner cannot start from.
    std::fill(choice.begin(), choice.end(), 0);
    BuildParticleState(belief, choice, perception.target_size, config, &state);
    states.push_back(state);
  }
  for (core::State& s : states) {
    belief.particles.push_back({1.0 / static_cast<double>(states.size()), std::move(s)});
  }
  return belief;
}

}  // namespace clutterpick::perception
