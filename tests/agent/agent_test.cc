// The agent against the world it never reads: what it decides from camera frames alone, checked
// against the simulator's true state.
#include "clutterpick/agent/agent.h"

#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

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
