// The agent against the world it never reads: what it decides from camera frames alone, checked
// against the simulator's true state.
#include "clutterpick/agent/agent.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/world/world.h"

namespace clutterpick::agent {
namespace {

core::Box SceneBox(const std::string& id, const core::Vec3& size, const core::Vec3& pos) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = pos;
  return box;
}

// A target and a box on it, centred at (x, 0) on a table 2.5 x 2 m.
core::Scene PileAt(double x) {
  core::Scene scene;
  scene.name = "far";
  scene.target = "t";
  scene.table.size = {2.5, 2.0};
  scene.objects = {SceneBox("t", {0.12, 0.08, 0.04}, {x, 0.0, 0.02}),
                   SceneBox("b", {0.06, 0.06, 0.04}, {x + 0.03, 0.0, 0.06})};
  core::ValidateSceneGeometry(scene, scene.name);
  return scene;
}

TEST(AgentTest, APileOutOfTheCamerasViewIsTargetNotSeen) {
  // The camera 1 m above the table centre sees x within +-0.69 m: a pile at x = 1.0 m is out
  // of its view. The agent has nothing to act on, and the episode fails without an action
  // (the world's own idea of where the target is never reaches the gripper).
  const core::Scene scene = PileAt(1.0);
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
  const eval::EpisodeResult near = eval::RunEpisode(PileAt(0.0), model, config);
  EXPECT_TRUE(near.success) << near.failure;
}

TEST(AgentTest, ItGraspsALoneTargetWhereTheImageShowsIt) {
  // From one frame: perception finds the lone target graspable, the agent grasps at once, and
  // its jaw is centred on the target's true position and closes across its 8 cm side.
  core::Scene scene;
  scene.name = "alone";
  scene.target = "t";
  scene.objects = {SceneBox("t", {0.12, 0.08, 0.04}, {0.05, -0.04, 0.02})};
  world::World world(scene);
  ASSERT_TRUE(world.Settle().stable);
  core::Rng camera(1);
  const model::StaticModel model;
  Agent agent(scene.objects[0].size, model, AgentConfig{});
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

}  // namespace
}  // namespace clutterpick::agent
