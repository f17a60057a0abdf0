#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "clutterpick/core/action.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/perception/graspability.h"
#include "clutterpick/pomdp/problem.h"
#include "clutterpick/world/camera.h"
#include "clutterpick/world/world.h"

namespace clutterpick::planner {

// The slide-support POMDP (paper section III, DESIGN.md section 4.6) and its parameters.
struct ClutterConfig {
  double discount = 0.95;
  int max_depth = 6;
  // UCT's exploration constant; unset: the reward range (POMCP's and DESIGN.md's choice). The
  // default is lower (docs/decisions.md): with c = 22 over 1000 simulations and about 60 root
  // actions, exploration kept every remove's value near the same 6, and which box went first
  // was noise; with 5 the search settles on the remove that makes the target graspable.
  std::optional<double> exploration = 5.0;
  double slide_distance_m = core::kDefaultSlideDistanceM;
  // R_t = -min(1, summed translation of the other boxes / this).
  double moving_scale_m = 0.05;
  double grasp_reward = 10.0;
  double failure_penalty = 10.0;  // a remove or grasp that fails
  // The paper's grasp succeeds exactly when the target's graspability exceeds the threshold.
  // Graded (docs/decisions.md), a grasp on an uncovered target below the threshold succeeds
  // with a probability that rises from 0 at graded_from_score to 1 at graded_sure_score, and
  // its reward is the expected one: a box that only just fits the open gripper scores about
  // 0.4 at best (its fingers have millimetres to spare), and under the hard rule the planner
  // never grasps it and slides until the step limit. The ramp is the world's: of 300 lone
  // targets with neighbours 0-3.5 cm away (bench/grasp_calibration), every one scoring
  // 0.3-0.5 on its true state that the image offered a grasp for was lifted (20 of 20), and 1
  // of 7 below 0.3.
  bool graded_grasp = true;
  double graded_from_score = 0.1;
  double graded_sure_score = 0.3;
  // A slide after which the model predicts a collapse (another box drops more than
  // collapse_drop_m) ends the simulation with this penalty. The paper has no such term (0 gives
  // its rewards): there a slide that topples a box costs at most R_t = -1, so a search happily
  // trades a collapse for an earlier grasp, and an episode with a collapse is a failure. A
  // remove that topples a box (ToppledByRemoving) is a collapse too.
  double collapse_penalty = 10.0;
  double collapse_drop_m = 0.01;
  // The paper's rule "after a remove, only remove or grasp" (section III-D), from the root on:
  // set once the episode has lifted a box away. For the rollouts alone it left the real
  // decision free to slide in a pile being taken down, and of the study's 9 episodes that did
  // (after the grasp changes of docs/decisions.md), all 9 collapsed.
  bool removing = false;
  bool allow_support = true;  // single-arm: false
  bool allow_remove = true;   // single-arm: false
  // A box may be removed when no more than this share of its top is covered.
  double removable_max_occlusion = 0.1;
  // Below the root, removes are offered only for boxes within this of the target's footprint
  // (those over it or where the gripper's fingers go).
  double nearby_m = 0.03;
  world::WorldConfig world;  // the hands' geometry, for the feasibility of slides
  // A slide is offered at the root only if the hands can carry it out on this many particles
  // spread over the belief (all of them when there are fewer).
  int feasibility_particles = 16;
  world::CameraIntrinsics camera = world::CameraIntrinsics::FromConfig(world::CameraConfig{});
  core::ObservationGrid grid;
  // Graspability on predicted states. Perception grows the finger footprints by 3 mm against
  // the image's pixel error; a particle's boxes are exact rectangles (their uncertainty is the
  // spread of the particles), and with the margin a target whose neighbour stands within 3 mm
  // of where an open finger goes, which the world's gripper grasps all the same, was never
  // graspable (pattern 2: the planner removed the neighbour first, one action too many).
  perception::GraspabilityConfig graspability = [] {
    perception::GraspabilityConfig config;
    config.finger_margin_m = 0.0;
    return config;
  }();
};

// Whether object k lies above the target: present, its top higher, and over part of the
// target's footprint.
bool LiesAboveTarget(const core::State& state, int k);
// The highest box lying above the target among those `allowed` accepts; -1 when none: the
// simple baseline's remove, and the rollout's after a remove.
int HighestBoxOverTarget(const core::State& state, const std::function<bool(int)>& allowed);
// Whether box `upper` rests on box `lower`: its bottom at the other's top, over part of its
// footprint.
bool RestsOn(const core::State& state, int upper, int lower);
// How far inside its support box k stands with its load: the signed distance (m) of the
// combined centre of mass of k and of everything resting on it, directly or higher up (uniform
// density), into the convex hull of its contact with the boxes it rests on. Quasi-static
// stability: negative, it tips. A box on the table: +infinity.
double LoadedSupportMargin(const core::State& state, int k);
// The boxes that removing `removed` topples: every box resting on it, even partly (the lift
// takes that edge up with it), and every box inside its support before and outside after (a
// column whose counterweight is taken: pile 39 of the study, of two boxes side by side on a
// board, lifting one tipped the board and the other off the pile).
std::vector<int> ToppledByRemoving(const core::State& state, int removed);
// Whether a change from `before` to `after` brings box k's load within `line_m` of its tipping
// line (LoadedSupportMargin below it), nearer than it stood, having stood before. A box that
// already stood outside its edge by the estimate stands by something the estimate misses.
bool BroughtPastTippingLine(const core::State& before, const core::State& after, int k,
                            double line_m);

// Action indices for a state of `objects` objects (target 0): slides first, index
// direction + 16 * block, block 0 for no support and block k for holding object k (the target
// is never held, so its block is free for "none"); then one remove per object (object 0's
// never legal); then grasp.
class ActionSpace {
 public:
  explicit ActionSpace(int objects, double slide_distance_m = core::kDefaultSlideDistanceM);
  int size() const { return 17 * objects_ + 1; }
  int objects() const { return objects_; }
  int Encode(const core::Action& action) const;
  core::Action Decode(int index) const;
  bool IsSlide(int index) const { return index < 16 * objects_; }
  bool IsRemove(int index) const { return index >= 16 * objects_ && index < 17 * objects_; }
  bool IsGrasp(int index) const { return index == 17 * objects_; }

 private:
  int objects_;
  double slide_distance_m_;
};

// Counts the calls to a transition model (the planner's cost, reported per decision).
class CountingModel final : public model::TransitionModel {
 public:
  explicit CountingModel(const model::TransitionModel& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  std::vector<core::State> PredictSlots(const std::vector<core::State>& slots,
                                        const std::vector<model::SlideAction>& actions,
                                        core::Rng* noise) const override;
  long calls() const { return calls_; }

 private:
  const model::TransitionModel& inner_;
  mutable long calls_ = 0;
};

// The clutter POMDP on the generic engine. States are particle states of the belief (target
// first, then the boxes perception saw). Not thread-safe: one search at a time (it owns
// graspability buffers and counts model calls).
class ClutterProblem final : public pomdp::Problem<core::State> {
 public:
  // `particles` are the root belief; `model` predicts slides.
  ClutterProblem(std::vector<core::State> particles, const model::TransitionModel& model,
                 const ClutterConfig& config);

  int NumActions() const override { return actions_.size(); }
  double Discount() const override { return config_.discount; }
  double RewardRange() const override;
  core::State SampleStartState(core::Rng& rng) const override;
  pomdp::StepResult Step(core::State& state, int action, core::Rng& rng) const override;
  // At the root (empty history) a slide must be one the hands can carry out on the belief: a
  // free press point and, when held, a free side face (world::PressContact, SupportContact).
  // Deeper, only the actions that can matter: slides that uncover the target (any direction
  // when nothing covers it), holding nothing or a box lying on it; removes of boxes within
  // nearby_m of it; grasp.
  void LegalActions(const core::State& state, const pomdp::History& history,
                    std::vector<int>* actions) const override;
  // POMCP's preferred actions (prior visits and an optimistic value): the grasp when the target
  // is graspable, else the remove of the highest removable box over it.
  void PreferredActions(const core::State& state, const pomdp::History& history,
                        std::vector<int>* actions) const override;
  // The paper's rollout rules (section III-D): grasp as soon as the target is graspable (graded:
  // as soon as some grasp fits the uncovered target); after a
  // remove, only removes (of boxes above the target) or grasp; otherwise a slide in a direction
  // that lowers the target's occlusion.
  int RolloutAction(const core::State& state, const pomdp::History& history,
                    core::Rng& rng) const override;

  const ActionSpace& actions() const { return actions_; }
  const std::vector<core::State>& particles() const { return particles_; }
  long model_calls() const { return model_.calls(); }

  // The discrete observation of a state (DESIGN.md sections 4.3, 4.6): per object whether its
  // top is seen and, if so, the grid cell of its visible centre and its yaw bin.
  uint64_t ObservationKey(const core::State& state) const;
  bool Graspable(const core::State& state, int object) const;
  // Whether boxes are being taken away: the episode lifted one (ClutterConfig::removing) or
  // the search's history below the root holds a remove.
  bool Removing(const pomdp::History& history) const;
  // The chance that grasping `object` (the target by default) in `state` lifts it: 1 when
  // graspable, 0 when covered or when no grasp fits; with graded_grasp, the ramp from
  // graded_from_score to graded_sure_score in between.
  double GraspSuccess(const core::State& state, int object = 0) const;
  // Whether the hands can carry out `slide` on `state` (world::PressContact, SupportContact).
  bool SlideFeasible(const core::State& state, const core::Slide& slide) const;
  // The same on particles spread over the root belief (ClutterConfig::feasibility_particles).
  bool FeasibleOnBelief(const core::Slide& slide) const;
  // Whether box k may be lifted away: present, with at most removable_max_occlusion of its top
  // covered.
  bool Removable(const core::State& state, int k) const;

 private:
  std::vector<core::State> particles_;
  CountingModel model_;
  ClutterConfig config_;
  ActionSpace actions_;
  mutable perception::GraspabilityEvaluator grasp_;
  // The last grasp evaluation (EvaluateGrasp) and what it was of.
  struct LastGrasp {
    int object = -1;
    core::State state;
    perception::GraspEvaluation evaluation;
  };
  mutable LastGrasp last_grasp_;
  // The grasp evaluation of `object` in `state` (decide only), the search's costliest call. A
  // new node's preferred actions, the rollout's first action and a grasp's reward ask for it on
  // the same state one after another, so the last one is kept.
  const perception::GraspEvaluation& EvaluateGrasp(const core::State& state, int object) const;
};

}  // namespace clutterpick::planner
