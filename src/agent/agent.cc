#include "clutterpick/agent/agent.h"

#include <algorithm>

#include "clutterpick/core/streams.h"

namespace clutterpick::agent {

Agent::Agent(const core::Vec3& target_size, const core::Table& table,
             const model::TransitionModel& model, const AgentConfig& config,
             const cell::CellConfig& cell)
    : target_size_(target_size),
      model_(model),
      config_(config),
      cell_(cell),
      image_grasp_(cell_, perception_config_.graspability),
      belief_(config.planner.belief, cell_),
      planner_(planner::MakePlanner(config.method, model, config.planner, cell_, table)),
      names_(config.ids) {}

void Agent::Observe(const cell::RgbdImage& image) {
  view_.reset();
  image_ = image;
  view_.emplace(*image_, cell_.camera.noise_sigma_at_1m_m);
  seen_ = perception::Perceive(*view_, target_size_, cell_, perception_config_);
  names_.Add(seen_.observation);
  core::Rng rng = core::StepStream(config_.seed, step_, core::EpisodeStream::kBelief);
  if (step_ == 0) {
    belief_.Reestimate(seen_, rng);
  } else {
    belief_.Update(last_effect_, seen_, image.intrinsics, model_, rng);
  }
  ExcludeForStep();
}

void Agent::ExcludeForStep() {
  excluded_.clear();
  refusals_ = 0;
  // The image decides whether grasping now can work at all: where perception finds no grasp on
  // the target, or only one far below the rule's threshold, the gripper has no pose to use that
  // lifts it, whatever the particles say.
  if (!seen_.target_grasp ||
      seen_.observation.target_graspability < config_.min_image_grasp_score) {
    excluded_.push_back(core::Grasp{});
  }
  const std::vector<core::Rgb>& colors = belief_.colors();
  for (size_t i = 0; i < colors.size(); ++i) {
    if (std::find(failed_removes_.begin(), failed_removes_.end(), colors[i]) !=
        failed_removes_.end()) {
      excluded_.push_back(core::Remove{static_cast<int>(i)});
    }
  }
}

Command Agent::Decide(bool last_chance) {
  Command command;
  if (belief_.empty()) {
    // Nothing to plan on: the target cannot be placed. Only a grasp at a pose the image itself
    // offers is left.
  } else if ((belief_.target_graspable() || last_chance) && refusals_ == 0) {
    // The paper's rule (section III-D), taken in the real loop too: grasp as soon as the target
    // is graspable. On the last action allowed, nothing else can succeed at all.
  } else {
    const uint64_t seed =
        core::StepStream(config_.seed, step_, core::EpisodeStream::kSearch).NextU64();
    command.decision = planner_->Decide(belief_, excluded_, seed);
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
      if (boxes[b].color == belief_.colors()[gripped]) {
        pose = perception::EvaluateGraspabilityOnImage(image_grasp_, *view_, seen_,
                                                       static_cast<int>(b), perception_config_)
                   .pose;
      }
    }
  }
  if (gripped >= 0 && !pose && !belief_.empty()) {
    // Perception found no grasp: the gripper closes across the box as the belief estimates it,
    // fully open if nothing narrower fits.
    const core::ObjectState& estimate = belief_.particles().front().objects[gripped];
    pose = cell::NominalGraspPoseOf(estimate, cell_.hands.gripper);
    if (!pose) {
      pose =
          cell::GraspPose{estimate.pos.head<2>(), estimate.yaw, cell_.hands.gripper.max_opening_m};
    }
  }
  return pose;
}

void Agent::Refused(const Command& command) {
  ++refusals_;
  excluded_.push_back(command.action);
}

void Agent::Record(const Command& command, bool ok) {
  // What the belief update replays: a slide as commanded; a remove only if the box went.
  last_effect_ = command.action;
  if (const auto* remove = std::get_if<core::Remove>(&command.action); remove && !ok) {
    last_effect_.reset();  // nothing was lifted
    failed_removes_.push_back(belief_.colors()[remove->object]);
  } else if (ok) {
    failed_removes_.clear();  // the pile changed: a remove that failed may work now
  }
  planner_->Carried(command.action);
  ++step_;
}

}  // namespace clutterpick::agent
