#include "clutterpick/eval/episode.h"

#include <algorithm>

#include "clutterpick/cell/scripted_action.h"
#include "clutterpick/core/streams.h"
#include "clutterpick/eval/top_down_picture.h"
#include "clutterpick/perception/perception.h"
#include "clutterpick/world/world.h"

namespace clutterpick::eval {

namespace {

// The planner's object indices (belief order) to the world's (State order), by colour.
std::vector<int> WorldIndices(const std::vector<core::Rgb>& colors, int world_objects) {
  std::vector<int> map(colors.size(), -1);
  for (size_t i = 0; i < colors.size(); ++i) {
    for (int j = 0; j < world_objects; ++j) {
      if (cell::ObjectColor(j) == colors[i]) map[i] = j;
    }
  }
  return map;
}

core::Action ToWorld(const core::Action& action, const std::vector<int>& map) {
  if (const auto* slide = std::get_if<core::Slide>(&action)) {
    core::Slide s = *slide;
    if (s.support != core::kNoSupport) s.support = map[s.support];
    return s;
  }
  if (const auto* remove = std::get_if<core::Remove>(&action))
    return core::Remove{map[remove->object]};
  return action;
}

}  // namespace

EpisodeResult RunEpisode(const core::Scene& scene, const model::TransitionModel& model,
                         const EpisodeConfig& config) {
  EpisodeResult episode;
  episode.scene = scene.name;
  episode.method = planner::MethodName(config.agent.method);
  episode.table = scene.table;
  world::World world(scene);
  episode.ids = world.ids();
  const world::SettleReport settle = world.Settle();
  episode.stable = settle.stable;
  episode.instability = world::DescribeInstability(settle, world.ids());
  if (!settle.stable && !settle.fault && !config.allow_unstable) {
    throw UnstableScene(episode.instability);
  }
  if (settle.fault) {
    episode.failure = "sim_fault";
    episode.final_state = world.TrueState();
    return episode;
  }
  // The target is a known product: the robot knows its size from the catalogue (the scene).
  const core::Vec3 target_size = scene.objects[scene.TargetIndex()].size;
  agent::Agent robot(target_size, model, config.agent, world.config().cell);

  for (int step = 0; step < config.max_actions; ++step) {
    core::Rng camera_rng = core::StepStream(config.agent.seed, step, core::EpisodeStream::kCamera);
    const cell::RgbdImage image = world.Render(camera_rng);
    robot.Observe(image);
    const perception::Perception& seen = robot.perception();

    EpisodeStep record;
    record.true_before = world.TrueState();
    for (const perception::RegionBox& box : seen.boxes) record.perceived.push_back(box.rect);
    record.occlusion = seen.observation.target_occlusion;
    record.graspability = seen.observation.target_graspability;
    if (config.keep_images) record.depth_png = DepthPreviewPngBytes(image, 2);
    record.belief_rebuilt = robot.belief_rebuilt();
    record.belief_particles = static_cast<int>(robot.particles().size());
    const std::vector<int> to_world =
        WorldIndices(robot.colors(), static_cast<int>(episode.ids.size()));

    // Plan; a refused action is planned again without it.
    const bool last_chance = config.grasp_on_last_action && step + 1 == config.max_actions;
    agent::Command command;
    world::ActionResult result;
    for (int attempt = 0; attempt <= config.max_refusals; ++attempt) {
      command = robot.Decide(last_chance);
      if (!command.give_up.empty()) break;
      const core::Action action = ToWorld(command.action, to_world);
      record.action = core::FormatAction(action, episode.ids);
      record.world_action = action;
      record.pose = command.pose;
      record.replay = cell::FormatScriptedAction({action, command.pose}, episode.ids);
      if (config.decide_only) break;
      result = world.Execute(action, command.pose);
      if (!result.rejected) break;
      ++record.refused;
      record.refusals.push_back(record.action + ": " + result.reason);
      robot.Refused(command);
    }
    if (!command.give_up.empty()) {
      episode.failure = command.give_up;
      break;
    }
    const planner::Decision& decision = command.decision;
    record.ok = result.ok;
    record.reason = result.reason;
    record.collapse = result.collapse;
    record.plan_ms = decision.plan_ms;
    record.model_calls = decision.model_calls;
    record.simulations = decision.simulations;
    record.value = decision.value;
    record.root = decision.root;
    for (planner::RootAction& a : record.root) a.action = ToWorld(a.action, to_world);
    const bool is_slide = std::holds_alternative<core::Slide>(record.world_action);
    const bool is_grasp = std::holds_alternative<core::Grasp>(record.world_action);
    if (is_slide) record.moving_amount_mm = result.moving_amount_m * 1e3;
    episode.moving_amount_mm += record.moving_amount_mm;
    episode.steps.push_back(std::move(record));
    if (config.decide_only) break;
    ++episode.action_steps;

    if (result.fault) {
      episode.failure = "sim_fault";
      break;
    }
    if (is_grasp) {
      episode.success = result.ok && result.lifted_object == 0;
      if (!episode.success) episode.failure = "grasp_failed";
      break;
    }
    if (result.collapse) {
      episode.failure = "collapse";
      break;
    }
    robot.Record(command, result.ok);
  }
  if (!episode.success && episode.failure.empty() && !config.decide_only) {
    episode.failure = "step_limit";
  }
  episode.final_state = world.TrueState();
  return episode;
}

}  // namespace clutterpick::eval
