#include "clutterpick/planner/belief.h"

#include <algorithm>

#include "clutterpick/perception/observation_model.h"

namespace clutterpick::planner {

Belief::Belief(const BeliefConfig& config, const cell::CellConfig& cell)
    : config_(config), cell_(cell) {}

void Belief::See(const perception::Perception& seen) {
  observation_ = seen.observation;
  target_graspable_ =
      observation_.target >= 0 &&
      cell_.grasp.Graspable(observation_.target_graspability, observation_.target_occlusion);
}

void Belief::Reestimate(const perception::Perception& seen, core::Rng& rng) {
  See(seen);
  perception::BeliefConfig prior_config;
  prior_config.particles = config_.particles;
  prior_config.support = cell_.support;
  prior_config.attempts_per_particle = config_.attempts_per_particle;
  prior_ = perception::PriorBelief(seen, rng, prior_config);
  particles_.clear();
  for (const perception::Particle& p : prior_.particles) particles_.push_back(p.state);
  colors_ = prior_.colors;
  rebuilt_ = true;
}

void Belief::Assume(std::vector<core::State> particles, std::vector<core::Rgb> colors) {
  if (colors.empty() && !particles.empty()) {
    for (int i = 0; i < particles.front().size(); ++i) colors.push_back(cell::ObjectColor(i));
  }
  particles_ = std::move(particles);
  colors_ = std::move(colors);
  rebuilt_ = true;
}

void Belief::Update(const std::optional<core::Action>& effect, const perception::Perception& seen,
                    const cell::CameraIntrinsics& camera, const model::TransitionModel& model,
                    core::Rng& rng) {
  if (effect && std::holds_alternative<core::Remove>(*effect)) removing_ = true;
  std::vector<core::State> survivors;
  if (!particles_.empty()) {
    survivors = Filter(effect, seen.observation, camera, model, rng);
  }
  if (survivors.empty()) {
    Reestimate(seen, rng);
    return;
  }
  See(seen);
  const size_t kept = survivors.size();
  while (static_cast<int>(survivors.size()) < config_.particles) {
    survivors.push_back(survivors[rng.UniformInt(static_cast<int>(kept))]);
  }
  particles_ = std::move(survivors);
  rebuilt_ = false;
}

std::vector<core::State> Belief::Filter(const std::optional<core::Action>& effect,
                                        const core::Observation& observation,
                                        const cell::CameraIntrinsics& camera,
                                        const model::TransitionModel& model, core::Rng& rng) const {
  // A box the belief does not hold has come into view: no particle can explain it, and a belief
  // without it would plan as if the target were free of it.
  for (const core::ObservedBox& box : observation.boxes) {
    if (std::find(colors_.begin(), colors_.end(), box.color) == colors_.end()) return {};
  }
  std::vector<core::State> moved = particles_;
  if (!effect) {
    // Nothing moved: the particles are only checked against the frame.
  } else if (const auto* slide = std::get_if<core::Slide>(&*effect)) {
    const std::vector<core::Slide> slides(particles_.size(), *slide);
    moved = model.PredictBatch(particles_, slides, &rng);
  } else if (const auto* remove = std::get_if<core::Remove>(&*effect)) {
    for (core::State& state : moved) state.objects[remove->object].present = false;
  }
  std::vector<core::State> survivors;
  for (core::State& state : moved) {
    const double error = perception::ObservationError(perception::PredictObservation(state, camera),
                                                      colors_, observation);
    if (error <= config_.tolerance_m) survivors.push_back(std::move(state));
  }
  return survivors;
}

}  // namespace clutterpick::planner
