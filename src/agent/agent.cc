#include "clutterpick/agent/agent.h"

#include <algorithm>
#include <chrono>

#include "clutterpick/perception/belief.h"

namespace clutterpick::agent {

namespace {

// Perception with the cell's gripper and grasp rule.
perception::PerceptionConfig PerceptionFor(const cell::CellConfig& cell) {
  perception::PerceptionConfig config;
  config.graspability.gripper = cell.hands.gripper;
  config.graspability.rule = cell.grasp;
  return config;
}

bool IsSimple(planner::Method method) {
  return method == planner::Method::kSimple || method == planner::Method::kSimpleTarget;
}

}  // namespace

Agent::Agent(const core::Vec3& target_size, const model::TransitionModel& model,
             const AgentConfig& config, const cell::CellConfig& cell)
    : target_size_(target_size),
      model_(model),
      config_(config),
      cell_(cell),
      clutter_(planner::ConfigFor(config.method, config.planner.clutter)),
      perception_config_(PerceptionFor(cell)),
      image_grasp_(perception_config_.graspability),
      rng_(config.seed) {
  clutter_.cell = cell;
}

bool Agent::target_graspable() const {
  const core::Observation& o = seen_.observation;
  return o.target >= 0 && cell_.grasp.Graspable(o.target_graspability, o.target_occlusion);
}

void Agent::Observe(const cell::RgbdImage& image) {
  view_.reset();
  image_ = image;
  view_.emplace(*image_, cell_.camera.noise_sigma_at_1m_m);
  seen_ = perception::Perceive(*view_, target_size_, perception_config_);

  rebuilt_ = false;
  core::Rng belief_rng = rng_.Fork(4 * static_cast<uint64_t>(step_) + 1);
  if (have_last_ && !particles_.empty()) {
    particles_ = planner::UpdateBelief(particles_, last_effect_, model_, seen_.observation, colors_,
                                       image.intrinsics, config_.planner.belief_tolerance_m,
                                       config_.planner.belief_particles, belief_rng);
  }
  if (particles_.empty()) {
    perception::BeliefConfig belief_config;
    belief_config.particles = config_.planner.belief_particles;
    belief_config.support = cell_.support;
    const perception::Belief prior = perception::PriorBelief(seen_, belief_rng, belief_config);
    for (const perception::Particle& p : prior.particles) particles_.push_back(p.state);
    colors_ = prior.colors;
    rebuilt_ = true;
  }

  excluded_.clear();
  refusals_ = 0;
  // The image decides whether grasping now can work at all: where perception finds no grasp on
  // the target, or only one far below the rule's threshold, the gripper has no pose to use that
  // lifts it, whatever the particles say.
  if ((!seen_.target_grasp ||
       seen_.observation.target_graspability < config_.min_image_grasp_score) &&
      !IsSimple(config_.method)) {
    excluded_.push_back(core::Grasp{});
  }
  for (size_t i = 0; i < colors_.size(); ++i) {
    if (std::find(failed_removes_.begin(), failed_removes_.end(), colors_[i]) !=
        failed_removes_.end()) {
      excluded_.push_back(core::Remove{static_cast<int>(i)});
    }
  }
}

Command Agent::Decide(bool last_chance) {
  Command command;
  if (particles_.empty()) {
    // Nothing to plan on: the target cannot be placed. Only a grasp at a pose the image itself
    // offers is left.
  } else if ((target_graspable() || last_chance) && refusals_ == 0) {
    // The paper's rule (section III-D), taken in the real loop too: grasp as soon as the target
    // is graspable. On the last action allowed, nothing else can succeed at all.
  } else if (IsSimple(config_.method)) {
    command.decision = planner::PlanSimple(config_.method, particles_.front(), target_graspable(),
                                           clutter_, excluded_);
  } else {
    command.decision = Search();
  }
  command.action = command.decision.action;
  command.pose = GripperPose(command.action);
  if (!command.pose && !std::holds_alternative<core::Slide>(command.action)) {
    command.give_up = seen_.observation.target < 0 ? "target_not_seen" : "no_grasp_pose";
  }
  return command;
}

std::optional<cell::GraspPose> Agent::GripperPose(const core::Action& action) {
  std::optional<cell::GraspPose> pose;
  int gripped = -1;  // the belief's object the gripper goes for
  if (std::holds_alternative<core::Grasp>(action)) {
    pose = seen_.target_grasp;
    gripped = 0;
  } else if (const auto* remove = std::get_if<core::Remove>(&action)) {
    gripped = remove->object;
    const std::vector<core::ObservedBox>& boxes = seen_.observation.boxes;
    for (size_t b = 0; b < boxes.size(); ++b) {
      if (boxes[b].color == colors_[gripped]) {
        pose = perception::EvaluateGraspabilityOnImage(image_grasp_, *view_, seen_,
                                                       static_cast<int>(b), perception_config_)
                   .pose;
      }
    }
  }
  if (gripped >= 0 && !pose && !particles_.empty()) {
    // Perception found no grasp: the gripper closes across the box as the belief estimates it,
    // fully open if nothing narrower fits.
    const core::ObjectState& estimate = particles_.front().objects[gripped];
    pose = cell::NominalGraspPoseOf(estimate, cell_.hands.gripper);
    if (!pose) {
      pose =
          cell::GraspPose{estimate.pos.head<2>(), estimate.yaw, cell_.hands.gripper.max_opening_m};
    }
  }
  return pose;
}

planner::Decision Agent::Search() {
  const auto start = std::chrono::steady_clock::now();
  if (!tree_ || tree_step_ != step_) {
    // This step's search: on the last step's subtree where the belief allows (the same
    // particles' history, the action carried out and the observation seen), else afresh.
    const bool reused =
        tree_ && config_.reuse_tree && !rebuilt_ && tree_action_ >= 0 &&
        tree_->Update(tree_action_, problem_->ObservationKeyOf(seen_.observation, colors_));
    if (reused) {
      problem_->SetRoot(particles_, removing_, tree_->history().size());
      tree_->ReplaceRootBelief(particles_);
    } else {
      tree_.reset();  // it refers to the problem
      problem_ = std::make_unique<planner::ClutterProblem>(particles_, model_, clutter_, removing_);
      tree_ = std::make_unique<pomdp::Pomcp<core::State>>(
          *problem_, planner::SearchConfigFor(
                         clutter_, rng_.Fork(4 * static_cast<uint64_t>(step_) + 2).NextU64()));
      tree_->SetRootParticles(particles_);
    }
    const long calls_before = problem_->model_calls();
    searched_.simulations = tree_->Search({config_.planner.simulations, 0.0}).simulations;
    searched_.model_calls = problem_->model_calls() - calls_before;
    tree_step_ = step_;
    tree_action_ = -1;
  }
  // A refused action is chosen again from the same search: the search does not depend on what
  // is excluded, only the choice does.
  planner::Decision decision =
      planner::ChooseAtRoot(tree_->RootStats(), problem_->actions(), excluded_);
  decision.simulations = searched_.simulations;
  decision.model_calls = searched_.model_calls;
  decision.plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return decision;
}

void Agent::Refused(const Command& command) {
  ++refusals_;
  excluded_.push_back(command.action);
}

void Agent::Record(const Command& command, bool ok) {
  // What the belief update replays: a slide as commanded; a remove only if the box went.
  last_effect_ = command.action;
  if (const auto* remove = std::get_if<core::Remove>(&command.action); remove && !ok) {
    last_effect_ = core::Grasp{};  // nothing was lifted
    failed_removes_.push_back(colors_[remove->object]);
  } else if (ok) {
    failed_removes_.clear();  // the pile changed: a remove that failed may work now
    if (remove) removing_ = true;
  }
  have_last_ = true;
  if (tree_ && tree_step_ == step_ && command.decision.simulations > 0) {
    tree_action_ = problem_->actions().Encode(command.action);
  }
  ++step_;
}

}  // namespace clutterpick::agent
