// The agent against the world it never reads: what it decides from camera frames alone, checked
// against the simulator's true state.
#include "clutterpick/agent/agent.h"

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/action.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/eval/study.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/world/world.h"
#include "common/piles.h"

namespace clutterpick::agent {
namespace {

TEST(AgentTest, APileOutOfTheCamerasViewIsTargetNotSeen) {
  // The camera 1 m above the table centre sees x within +-0.69 m: a pile at x = 1.0 m is out
  // of its view. The agent has nothing to act on, and the episode fails without an action
  // (the world's own idea of where the target is never reaches the gripper).
  const core::Scene scene = test_piles::BoxOnTarget(1.0);
  const model::StaticModel model;
  for (planner::Method method : {planner::Method::kProposed, planner::Method::kSingleArm,
                                 planner::Method::kSimple, planner::Method::kSimpleTarget}) {
    eval::EpisodeConfig config;
    config.agent.method = method;
    config.agent.planner.simulations = 100;
    const eval::EpisodeResult episode = eval::RunEpisode(scene, model, config);
    EXPECT_FALSE(episode.success) << planner::MethodName(method);
    EXPECT_EQ(episode.failure, "target_not_seen") << planner::MethodName(method);
    EXPECT_EQ(episode.action_steps, 0);
    // The pile is where it was: nothing was done to it.
    EXPECT_NEAR(episode.final_state.target().pos.x(), 1.0, 0.005);
  }
  // The same pile in view is taken.
  eval::EpisodeConfig config;
  config.agent.planner.simulations = 200;
  const eval::EpisodeResult near = eval::RunEpisode(test_piles::BoxOnTarget(0.0), model, config);
  EXPECT_TRUE(near.success) << near.failure;
}

TEST(AgentTest, ItGraspsALoneTargetWhereTheImageShowsIt) {
  // From one frame: perception finds the lone target graspable, the agent grasps at once, and
  // its jaw is centred on the target's true position and closes across its 8 cm side.
  const core::Scene scene = test_piles::LoneTarget({0.05, -0.04});
  world::World world(scene);
  ASSERT_TRUE(world.Settle().stable);
  core::Rng camera(1);
  const model::StaticModel model;
  Agent agent(scene.objects[0].size, scene.table, model, AgentConfig{});
  agent.Observe(world.Render(camera));
  EXPECT_TRUE(agent.target_graspable());
  const Command command = agent.Decide();
  EXPECT_TRUE(command.give_up.empty());
  ASSERT_TRUE(std::holds_alternative<core::Grasp>(command.action));
  ASSERT_TRUE(command.pose.has_value());
  const core::ObjectState truth = world.TrueState().target();
  EXPECT_LT((command.pose->center - truth.pos.head<2>()).norm(), 0.005);
  EXPECT_NEAR(command.pose->opening_m, 0.08 + 0.03, 0.02);
  const world::ActionResult result = world.Execute(command.action, command.pose);
  EXPECT_TRUE(result.ok) << result.reason;
  EXPECT_EQ(result.lifted_object, 0);
}

// The scene's boxes in another order and their ids dealt out afresh: each box is printed in
// another colour and goes by another id.
core::Scene Shuffled(const core::Scene& scene, core::Rng& rng) {
  const int n = static_cast<int>(scene.objects.size());
  std::vector<int> order;
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) {
    order.push_back(i);
    ids.push_back(scene.objects[i].id);
  }
  for (int i = n - 1; i > 0; --i) {
    std::swap(order[i], order[rng.UniformInt(i + 1)]);
    std::swap(ids[i], ids[rng.UniformInt(i + 1)]);
  }
  core::Scene shuffled = scene;
  shuffled.objects.clear();
  for (int k = 0; k < n; ++k) {
    shuffled.objects.push_back(scene.objects[order[k]]);
    shuffled.objects.back().id = ids[k];
    if (order[k] == scene.TargetIndex()) shuffled.target = ids[k];
  }
  return shuffled;
}

// The world's index of the box printed in `color` (its own painting rule), or -1.
int WorldBoxOfColor(const core::Rgb& color, int world_boxes) {
  for (int j = 0; j < world_boxes; ++j) {
    if (cell::ObjectColor(j) == color) return j;
  }
  return -1;
}

// Checks that each name the agent gives its belief's objects and the boxes of its last frame
// is one true box's, the same as at earlier frames (`true_box`: a name -> its box in the world),
// the scene's id of that box when the agent was given the ids, and the target's name only the
// target's. Returns the world's index of each belief object.
std::vector<int> CheckedNames(const Agent& agent, const world::World& world, bool ids_given,
                              const std::string& where, std::map<std::string, int>& true_box) {
  const int boxes = static_cast<int>(world.ids().size());
  const std::vector<std::string> names = agent.names().OfObjects(agent.colors());
  std::vector<int> to_world;
  for (size_t i = 0; i < names.size(); ++i) {
    const int j = i == 0 ? 0 : WorldBoxOfColor(agent.colors()[i], boxes);
    EXPECT_GE(j, 0) << where;
    EXPECT_EQ(true_box.emplace(names[i], j).first->second, j) << where << " " << names[i];
    if (ids_given && j >= 0) {
      EXPECT_EQ(names[i], world.ids()[j]) << where;
    }
    to_world.push_back(j);
  }
  // The observation names its boxes as the belief does.
  const core::Observation& seen = agent.perception().observation;
  const std::vector<std::string> seen_names = agent.names().OfBoxes(seen);
  for (size_t b = 0; b < seen.boxes.size(); ++b) {
    const int j = seen.boxes[b].is_target ? 0 : WorldBoxOfColor(seen.boxes[b].color, boxes);
    EXPECT_EQ(true_box.emplace(seen_names[b], j).first->second, j) << where;
  }
  for (const auto& [name, j] : true_box) {
    EXPECT_EQ(name == agent.names().target(), j == 0) << where << " " << name;
  }
  return to_world;
}

// Checks that no root action removes the target and that the gripper pose of a remove or a
// grasp lies on the true box it names. Returns the command's action in the world's indices.
core::Action CheckedAction(const Agent& agent, const Command& command,
                           const std::vector<int>& to_world, const world::World& world,
                           const std::string& where) {
  const std::vector<std::string> names = agent.names().OfObjects(agent.colors());
  for (const planner::RootAction& a : command.decision.root) {
    EXPECT_NE(core::FormatAction(a.action, names), "remove " + agent.names().target()) << where;
  }
  core::Action action = command.action;
  int gripped = 0;  // the world's box the gripper closes on
  if (auto* remove = std::get_if<core::Remove>(&action)) {
    remove->object = gripped = to_world[remove->object];
    EXPECT_NE(gripped, 0) << where;
  } else if (auto* slide = std::get_if<core::Slide>(&action)) {
    if (slide->support != core::kNoSupport) slide->support = to_world[slide->support];
    return action;
  }
  EXPECT_TRUE(command.pose.has_value()) << where;
  if (command.pose && gripped >= 0) {
    const core::YawBox truth = world.TrueState().objects[gripped].Geometry();
    EXPECT_TRUE(truth.Footprint().Contains(command.pose->center, 0.005))
        << where << ": " << core::FormatAction(command.action, names) << " at "
        << command.pose->center.transpose() << ", not on " << world.ids()[gripped];
  }
  return action;
}

TEST(AgentTest, ItNamesEachBoxAsTheBoxOfThatColourInEveryOutput) {
  // Piles whose boxes stand in shuffled order under shuffled ids, seen through the camera over a
  // few steps, with and without the scene's ids: every name the agent gives is one true box's
  // (the same from frame to frame), the target's name only the target's, and the gripper pose
  // of a remove or a grasp lies on the true box its name says.
  const model::StaticModel model;
  core::Rng shuffles(5);
  for (const char* file : {"sceneA_004.json", "sceneB_003.json", "pattern05.json"}) {
    const core::Scene original =
        core::LoadScene(std::filesystem::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / file);
    for (int shuffle = 0; shuffle < 2; ++shuffle) {
      const core::Scene scene = Shuffled(original, shuffles);
      for (const bool ids_given : {false, true}) {
        world::World world(scene);
        ASSERT_TRUE(world.Settle().stable) << file;
        AgentConfig config;
        config.planner.simulations = 100;
        config.seed = shuffle;
        if (ids_given) config.ids = world.ids();
        Agent agent(scene.objects[scene.TargetIndex()].size, scene.table, model, config);
        std::map<std::string, int> true_box;
        for (int step = 0; step < 3; ++step) {
          const std::string where = std::string(file) + " shuffle " + std::to_string(shuffle) +
                                    " step " + std::to_string(step) +
                                    (ids_given ? " with ids" : " without ids");
          core::Rng camera(static_cast<uint64_t>(10 * shuffle + step));
          agent.Observe(world.Render(camera));
          const std::vector<int> to_world = CheckedNames(agent, world, ids_given, where, true_box);
          const Command command = agent.Decide();
          if (!command.give_up.empty()) break;
          const core::Action action = CheckedAction(agent, command, to_world, world, where);
          if (std::holds_alternative<core::Grasp>(action)) break;
          const world::ActionResult result = world.Execute(action, command.pose);
          if (result.rejected || result.collapse || result.fault) break;
          agent.Record(command, result.ok);
        }
      }
    }
  }
}

TEST(AgentTest, EpisodesSideBySideGiveWhatEachGivesAlone) {
  // A study runs its episodes on several threads sharing one network (the CLI's --threads):
  // each episode has its own agent and seed, so two workers must give, action for action, what
  // one gives. Under make test-tsan this is the product's concurrency, checked for races.
  const auto network = model::MlpModel::Load(
      std::filesystem::path(CLUTTERPICK_SOURCE_DIR) / "models" / "default.pt", cell::CellConfig{});
  const std::vector<core::Scene> scenes = {test_piles::BoxOnTarget(), test_piles::BlockUnderLid()};
  std::vector<eval::StudyJob> jobs;
  for (const core::Scene& scene : scenes) {
    for (uint64_t seed : {1u, 2u}) {
      eval::StudyJob job;
      job.file = scene.name;
      job.scene = &scene;
      job.config.agent.planner.simulations = 200;
      job.config.agent.seed = seed;
      jobs.push_back(job);
    }
  }
  const std::vector<eval::EpisodeResult> alone = eval::RunStudy(jobs, network, 1);
  const std::vector<eval::EpisodeResult> side_by_side = eval::RunStudy(jobs, network, 2);
  ASSERT_EQ(side_by_side.size(), alone.size());
  for (size_t i = 0; i < jobs.size(); ++i) {
    EXPECT_EQ(side_by_side[i].success, alone[i].success) << i;
    ASSERT_EQ(side_by_side[i].steps.size(), alone[i].steps.size()) << i;
    for (size_t k = 0; k < alone[i].steps.size(); ++k) {
      EXPECT_EQ(side_by_side[i].steps[k].replay, alone[i].steps[k].replay) << i << " step " << k;
    }
    EXPECT_EQ(side_by_side[i].final_state, alone[i].final_state) << i;
  }
}

}  // namespace
}  // namespace clutterpick::agent
