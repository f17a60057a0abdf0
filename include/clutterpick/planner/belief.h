#pragma once

#include <optional>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/core/action.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/perception.h"

namespace clutterpick::planner {

struct BeliefConfig {
  int particles = 256;            // K
  double tolerance_m = 0.02;      // a particle survives within this of every observed box
  int attempts_per_particle = 8;  // the prior's draws of inconsistent combinations per particle
};

// The robot's belief over the pile (paper sections III-B and III-D, docs/planner.md): equally
// weighted particles in belief order (the target, then the boxes seen, each known by the colour
// the camera knows it by). It starts as the prior of a frame, follows each action through the
// transition model and the next frame, and is estimated again from the frame when no particle
// explains what the camera sees.
class Belief {
 public:
  Belief(const BeliefConfig& config, const cell::CellConfig& cell);

  // The prior of a perceived frame (paper section III-B): per-object hypotheses of what the
  // camera cannot see, sampled down to K consistent particles. `rng` is the step's belief stream.
  void Reestimate(const perception::Perception& seen, core::Rng& rng);
  // A belief known otherwise (a simulation's true state, a user's estimate): these particles,
  // their objects known by `colors` (empty: the cell's colours in state order,
  // cell::ObjectColor), as if re-estimated from a frame nobody saw.
  void Assume(std::vector<core::State> particles, std::vector<core::Rgb> colors = {});
  // `camera` is the frame's: the particles' observations are predicted through it.
  // After an action, the next frame: the particles moved by `effect` (what the action did to the
  // pile: a slide as commanded, a remove that lifted its box, nothing for a failed one) through
  // `model`, kept where their predicted observation is within tolerance_m of the frame's for
  // every box, and resampled to K; re-estimated from the frame when none survive, or when the
  // frame shows a box the belief does not hold (one that lay hidden under a box that moved or
  // went).
  void Update(const std::optional<core::Action>& effect, const perception::Perception& seen,
              const cell::CameraIntrinsics& camera, const model::TransitionModel& model,
              core::Rng& rng);

  const std::vector<core::State>& particles() const { return particles_; }
  const std::vector<core::Rgb>& colors() const { return colors_; }
  // The last frame's observation, and perception's verdict on it: the target graspable by the
  // cell's grasp rule.
  const core::Observation& observation() const { return observation_; }
  bool target_graspable() const { return target_graspable_; }
  bool empty() const { return particles_.empty(); }
  // Whether the last Observe estimated the belief from the frame (no particle explained it).
  bool rebuilt() const { return rebuilt_; }
  // Whether a box has been lifted away: from then on only removes and the grasp are planned
  // (the paper's rule, section III-D).
  bool removing() const { return removing_; }
  // The last re-estimation's prior, with its hypotheses (observe's belief.json).
  const perception::Belief& prior() const { return prior_; }

 private:
  void See(const perception::Perception& seen);
  // The particles moved by `effect` (none: nothing moved) and kept where they explain
  // `observation`; empty when none does.
  std::vector<core::State> Filter(const std::optional<core::Action>& effect,
                                  const core::Observation& observation,
                                  const cell::CameraIntrinsics& camera,
                                  const model::TransitionModel& model, core::Rng& rng) const;

  BeliefConfig config_;
  const cell::CellConfig& cell_;
  std::vector<core::State> particles_;
  std::vector<core::Rgb> colors_;
  core::Observation observation_;
  bool target_graspable_ = false;
  bool rebuilt_ = false;
  bool removing_ = false;
  perception::Belief prior_;
};

}  // namespace clutterpick::planner
