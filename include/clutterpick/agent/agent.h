#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/core/action.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/perception/depth_view.h"
#include "clutterpick/perception/graspability.h"
#include "clutterpick/perception/perception.h"
#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/planner/planner.h"
#include "clutterpick/pomdp/pomcp.h"

namespace clutterpick::agent {

// The robot's side of an episode (docs/planner.md): what it sees, believes and decides.
struct AgentConfig {
  planner::Method method = planner::Method::kProposed;
  planner::PlannerConfig planner;
  // The planners may grasp only where the image offers a pose scoring at least this: the
  // gripper goes to that pose (docs/decisions.md, "The image's minimum").
  double min_image_grasp_score = 0.05;
  // Keep the search tree from one decision to the next (the engine's Update): the subtree below
  // the action taken and the observation seen becomes the next root, searched on with the new
  // belief. Off: every decision searches a fresh tree.
  bool reuse_tree = false;
  uint64_t seed = 0;
};

// One command for the robot, in the agent's numbering of the boxes (belief order: the target,
// then the boxes seen, each known by its colour).
struct Command {
  core::Action action = core::Grasp{};
  // Where the gripper closes, for a Remove or a Grasp: from the image, else from the belief's
  // estimate of the box.
  std::optional<cell::GraspPose> pose;
  // Set when there is nothing to act on: the camera does not see the target and no hypothesis
  // of where it hides fits the image ("target_not_seen").
  std::string give_up;
  planner::Decision decision;
};

// A closed-loop agent: observe a frame, decide, record what the action did, and again. It sees
// the world only through camera frames and the outcome of its own commands.
class Agent {
 public:
  // `target_size` is the known product's [sx, sy, sz] (m); `model` predicts slides and must
  // outlive the agent.
  Agent(const core::Vec3& target_size, const model::TransitionModel& model,
        const AgentConfig& config, const cell::CellConfig& cell = {});

  // Perceives one frame and updates the belief with what the last action did (or rebuilds it
  // from the frame when no particle explains it). Call once before each decision.
  void Observe(const cell::RgbdImage& image);

  // The next command. `last_chance`: nothing but a grasp can still succeed (the step limit).
  Command Decide(bool last_chance = false);
  // The robot refused `command` before anything moved; the next Decide plans without it.
  void Refused(const Command& command);
  // The robot carried out `command`; `ok`: as commanded (a remove lifted its box).
  void Record(const Command& command, bool ok);

  const perception::Perception& perception() const { return seen_; }
  const std::vector<core::State>& particles() const { return particles_; }
  // Per belief object: the colour by which the camera knows it.
  const std::vector<core::Rgb>& colors() const { return colors_; }
  bool belief_rebuilt() const { return rebuilt_; }
  // Perception's verdict on the image: the target graspable by the grasp rule.
  bool target_graspable() const;
  int step() const { return step_; }

 private:
  std::optional<cell::GraspPose> GripperPose(const core::Action& action);
  // The POMCP decision: a search (on a fresh tree, or on the kept one moved to the new root),
  // or after a refusal the next choice of the same search.
  planner::Decision Search();

  core::Vec3 target_size_;
  const model::TransitionModel& model_;
  AgentConfig config_;
  cell::CellConfig cell_;
  planner::ClutterConfig clutter_;
  perception::PerceptionConfig perception_config_;
  perception::GraspabilityEvaluator image_grasp_;
  core::Rng rng_;
  int step_ = 0;

  std::optional<cell::RgbdImage> image_;
  std::optional<perception::DepthView> view_;
  perception::Perception seen_;
  std::vector<core::State> particles_;
  std::vector<core::Rgb> colors_;
  bool rebuilt_ = false;
  bool removing_ = false;                     // a box has been lifted away
  core::Action last_effect_ = core::Grasp{};  // what the last action did to the pile
  bool have_last_ = false;
  std::vector<core::Action> excluded_;  // not to be chosen at this step
  int refusals_ = 0;                    // at this step
  // Boxes (by colour: a rebuilt belief renumbers them) the gripper failed to remove since the
  // pile last changed: the same pose on the same pile fails the same way.
  std::vector<core::Rgb> failed_removes_;

  // The last search, kept for a refusal's second choice and for tree reuse.
  std::unique_ptr<planner::ClutterProblem> problem_;
  std::unique_ptr<pomdp::Pomcp<core::State>> tree_;
  planner::Decision searched_;  // what that search reported
  int tree_step_ = -1;          // the step it was made at
  int tree_action_ = -1;        // the action index carried out from its root, or -1
};

}  // namespace clutterpick::agent
