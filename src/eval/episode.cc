#include "clutterpick/eval/episode.h"

#include <algorithm>

#include "clutterpick/eval/top_down_picture.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/depth_view.h"
#include "clutterpick/perception/perception.h"
#include "clutterpick/world/world.h"

namespace clutterpick::eval {

namespace {

// The planner's object indices (belief order) to the world's (State order), by colour.
std::vector<int> WorldIndices(const std::vector<core::Rgb>& colors, int world_objects) {
  std::vector<int> map(colors.size(), -1);
  for (size_t i = 0; i < colors.size(); ++i) {
    for (int j = 0; j < world_objects; ++j) {
      if (world::ObjectColor(j) == colors[i]) map[i] = j;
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
  episode.method = planner::MethodName(config.method);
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
  const core::Rng rng(config.seed);
  const core::Vec3 target_size = world.TrueState().target().size;  // a known product
  planner::ClutterConfig clutter = planner::ConfigFor(config.method, config.planner.clutter);
  perception::GraspabilityEvaluator image_grasp(perception::PerceptionConfig{}.graspability);

  std::vector<core::State> particles;
  std::vector<core::Rgb> colors;
  core::Action last_effect = core::Grasp{};  // what the last action did to the pile
  bool have_last = false;
  // Boxes (by colour: a rebuilt belief renumbers them) the world's gripper failed to remove
  // since the pile last changed: the same pose on the same pile fails the same way (pile 93 of
  // the study tried one box ten times).
  std::vector<core::Rgb> failed_removes;
  for (int step = 0; step < config.max_actions; ++step) {
    core::Rng camera_rng = rng.Fork(4 * static_cast<uint64_t>(step));
    const world::RgbdImage image = world.Render(camera_rng);
    const perception::DepthView view(image, world.config().camera.noise_sigma_at_1m_m);
    const perception::Perception seen = perception::Perceive(view, target_size);

    EpisodeStep record;
    record.true_before = world.TrueState();
    for (const perception::RegionBox& box : seen.boxes) record.perceived.push_back(box.rect);
    record.occlusion = seen.observation.target_occlusion;
    record.graspability = seen.observation.target_graspability;
    if (config.keep_images) record.depth_png = DepthPreviewPngBytes(image, 2);

    core::Rng belief_rng = rng.Fork(4 * static_cast<uint64_t>(step) + 1);
    if (have_last && !particles.empty()) {
      particles = planner::UpdateBelief(particles, last_effect, model, seen.observation, colors,
                                        image.intrinsics, config.planner.belief_tolerance_m,
                                        config.planner.belief_particles, belief_rng);
    }
    std::vector<int> observed_box;  // per belief object: its box in this frame's observation
    if (particles.empty()) {
      perception::BeliefConfig belief_config;
      belief_config.particles = config.planner.belief_particles;
      const perception::Belief prior = perception::PriorBelief(seen, belief_rng, belief_config);
      particles.clear();
      for (const perception::Particle& p : prior.particles) particles.push_back(p.state);
      colors = prior.colors;
      record.belief_rebuilt = true;
    }
    record.belief_particles = static_cast<int>(particles.size());
    const std::vector<int> to_world = WorldIndices(colors, static_cast<int>(episode.ids.size()));

    // Plan; a refused action is planned again without it.
    std::vector<core::Action> excluded;
    world::ActionResult result;
    // The image decides whether grasping now can work at all: where perception finds no grasp
    // on the target, or only one far below the graspability threshold, the world's gripper has
    // no pose to use that lifts it, whatever the particles say.
    planner::Decision decision;
    const bool target_graspable =
        seen.observation.target >= 0 &&
        seen.observation.target_graspability > image_grasp.config().threshold &&
        seen.observation.target_occlusion < image_grasp.config().max_occlusion;
    if ((!seen.target_grasp ||
         seen.observation.target_graspability < config.min_image_grasp_score) &&
        config.method != planner::Method::kSimple) {
      excluded.push_back(core::Grasp{});
    }
    for (size_t i = 0; i < colors.size(); ++i) {
      if (std::find(failed_removes.begin(), failed_removes.end(), colors[i]) !=
          failed_removes.end()) {
        excluded.push_back(core::Remove{static_cast<int>(i)});
      }
    }
    // On the last action allowed, anything but a grasp ends the episode at the step limit: a
    // grasp (with the estimate's pose when the image has none) is the only chance left.
    const bool last_chance = config.grasp_on_last_action && step + 1 == config.max_actions;
    for (int attempt = 0; attempt <= config.max_refusals; ++attempt) {
      if (particles.empty()) {
        decision = planner::Decision{};  // nothing to plan on: the target cannot be placed
      } else if ((target_graspable || last_chance) && attempt == 0) {
        // The paper's rule (section III-D), taken in the real loop too: grasp as soon as the
        // target is graspable. Nothing else can earn more than the discounted grasp. On the
        // last action allowed, nothing else can succeed at all.
        decision = planner::Decision{};
      } else if (config.method == planner::Method::kSimple) {
        decision = planner::PlanSimple(particles.front(), target_graspable, excluded);
      } else {
        decision = planner::PlanWithPomcp(particles, model, clutter, config.planner.simulations,
                                          rng.Fork(4 * static_cast<uint64_t>(step) + 2).NextU64(),
                                          excluded);
      }
      const core::Action action = ToWorld(decision.action, to_world);
      std::optional<world::GraspPose> pose;
      int gripped = -1;  // the belief's object the gripper goes for
      if (std::holds_alternative<core::Grasp>(action)) {
        pose = seen.target_grasp;
        gripped = 0;
      } else if (const auto* remove = std::get_if<core::Remove>(&action)) {
        gripped = std::get<core::Remove>(decision.action).object;
        const int box = remove->object;
        for (size_t b = 0; b < seen.observation.boxes.size(); ++b) {
          if (seen.observation.boxes[b].color == world::ObjectColor(box)) {
            pose = perception::EvaluateGraspabilityOnImage(image_grasp, view, seen,
                                                           static_cast<int>(b))
                       .pose;
          }
        }
      }
      if (gripped >= 0 && !pose && !particles.empty()) {
        // Perception found no grasp: the robot closes across the box as it believes it to be
        // (never the simulator's own idea of the box), fully open if nothing narrower fits.
        const core::ObjectState& estimate = particles.front().objects[gripped];
        pose = world::NominalGraspPoseOf(estimate, world.config().gripper);
        if (!pose) {
          pose = world::GraspPose{estimate.pos.head<2>(), estimate.yaw,
                                  world.config().gripper.max_opening_m};
        }
      }
      record.action = core::FormatAction(action, episode.ids);
      record.world_action = action;
      result = world.Execute(action, pose);
      if (!result.rejected) break;
      ++record.refused;
      record.refusals.push_back(record.action + ": " + result.reason);
      excluded.push_back(decision.action);
    }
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
    // What the belief update replays: a slide as commanded; a remove only if the box went.
    last_effect = decision.action;
    if (std::holds_alternative<core::Remove>(decision.action) && !result.ok) {
      last_effect = core::Grasp{};  // nothing was lifted
      failed_removes.push_back(colors[std::get<core::Remove>(decision.action).object]);
    } else if (result.ok) {
      failed_removes.clear();  // the pile changed: a remove that failed may work now
      if (std::holds_alternative<core::Remove>(decision.action)) clutter.removing = true;
    }
    have_last = true;
  }
  if (!episode.success && episode.failure.empty()) episode.failure = "step_limit";
  episode.final_state = world.TrueState();
  return episode;
}

}  // namespace clutterpick::eval
