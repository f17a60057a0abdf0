#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "clutterpick/core/action.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/pomdp/pomcp.h"

namespace clutterpick::planner {

// The three methods of the paper's Table I (docs/planner.md), and a stronger variant of
// its simple baseline.
enum class Method {
  kProposed,   // POMCP with slide, slide-support, remove and grasp
  kSingleArm,  // the same planner with support disabled and no remove
  // The paper's: remove the highest box of the whole clutter until the target is graspable,
  // then grasp.
  kSimple,
  kSimpleTarget,  // the same, taking only boxes that lie over the target
};
std::string MethodName(Method method);
// Throws core::InputError(source, text, ...) for another name.
Method ParseMethod(const std::string& text, const std::string& source);

struct PlannerConfig {
  ClutterConfig clutter;
  long simulations = 1000;
  double belief_tolerance_m = 0.02;  // a particle survives within this of every observed box
  int belief_particles = 256;        // K
};

// The problem's configuration for a method (single-arm: no support, no remove).
ClutterConfig ConfigFor(Method method, const ClutterConfig& base);

struct RootAction {
  core::Action action;
  long visits = 0;
  double value = 0.0;
};

// One decision: the chosen action and what the search knew about it.
struct Decision {
  core::Action action = core::Grasp{};
  double value = 0.0;            // the chosen action's value at the root (0 for simple)
  std::vector<RootAction> root;  // the root's actions, most visited first
  long simulations = 0;
  long model_calls = 0;
  double plan_ms = 0.0;
  int legal_actions = 0;
};

// POMCP over the particles (proposed or single-arm, as `config` allows), `simulations` from a
// fresh root, deterministic for `seed`. Actions in `excluded` (refused by the world before) are
// never chosen. The choice is the highest value among the root's actions with at least a tenth
// of the most visits, so that a lucky action tried twice does not win over one the search
// settled on.
// The engine's parameters for a clutter search.
pomdp::PomcpConfig SearchConfigFor(const ClutterConfig& config, uint64_t seed);
// The decision from a search's root statistics: the highest value among the actions with at
// least a tenth of the most visits, never one in `excluded` (a grasp when nothing is left).
Decision ChooseAtRoot(const std::vector<pomdp::ActionStats>& stats, const ActionSpace& actions,
                      const std::vector<core::Action>& excluded);

// `removing`: the episode has lifted a box away (ClutterProblem's).
Decision PlanWithPomcp(const std::vector<core::State>& particles,
                       const model::TransitionModel& model, const ClutterConfig& config,
                       long simulations, uint64_t seed,
                       const std::vector<core::Action>& excluded = {}, bool removing = false);

// A simple baseline on a state estimate: grasp when `target_graspable` (perception's verdict
// on the image), else remove the highest box the gripper can take (Grippable with the config's
// removable_max_occlusion; a board too wide for the jaws is passed over for the next highest):
// of the whole clutter (kSimple) or of the boxes over the target (kSimpleTarget); grasp when
// there is none.
Decision PlanSimple(Method method, const core::State& estimate, bool target_graspable,
                    const ClutterConfig& config, const std::vector<core::Action>& excluded = {});

// The belief update (docs/planner.md): every particle moved by the real action (a slide
// through the model with its noise, a remove takes the box away), then kept only if its
// predicted observation is within `tolerance_m` of the real one for every box both show
// (perception::ObservationError, boxes matched by colour). Returns the survivors, resampled
// with replacement to `particles` when fewer; empty when none survive, or when the image shows a
// box the belief does not hold (one that lay hidden under a box that moved or went); the caller
// then rebuilds the prior from the image.
std::vector<core::State> UpdateBelief(const std::vector<core::State>& particles,
                                      const core::Action& action,
                                      const model::TransitionModel& model,
                                      const core::Observation& observation,
                                      const std::vector<core::Rgb>& colors,
                                      const cell::CameraIntrinsics& camera, double tolerance_m,
                                      int particles_wanted, core::Rng& rng);

}  // namespace clutterpick::planner
