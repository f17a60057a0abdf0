// An episode's actions, written as `run --json` prints them, replayed in a fresh world of the
// same scene give the episode's world states exactly: the replay is the episode.
#include <filesystem>

#include <gtest/gtest.h>

#include "clutterpick/cell/scripted_action.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/world/world.h"

namespace clutterpick::eval {
namespace {

namespace fs = std::filesystem;

// The demo's scenes: the ten patterns, Scenes A and B and the slide suite.
std::vector<std::string> DemoScenes() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

const model::MlpModel& Network() {
  static const model::MlpModel network = model::MlpModel::Load(
      fs::path(CLUTTERPICK_SOURCE_DIR) / "models" / "default.pt", cell::CellConfig{});
  return network;
}

class ReplayTest : public testing::TestWithParam<std::string> {};

TEST_P(ReplayTest, TheEpisodesActionsReplayedGiveItsWorldStatesExactly) {
  const std::vector<std::string> scenes = DemoScenes();
  const size_t index = std::find(scenes.begin(), scenes.end(), GetParam()) - scenes.begin();
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / (GetParam() + ".json"));
  // Each method in turn over the scenes, so that every kind of action is replayed.
  const std::array<planner::Method, 4> methods = {
      planner::Method::kProposed, planner::Method::kSingleArm, planner::Method::kSimple,
      planner::Method::kSimpleTarget};
  EpisodeConfig config;
  config.agent.method = methods[index % methods.size()];
  config.agent.planner.simulations = 100;
  config.agent.seed = index;
  const EpisodeResult episode = RunEpisode(scene, Network(), config);
  ASSERT_FALSE(episode.steps.empty()) << episode.failure;

  world::World world(scene);
  world.Settle();
  for (const EpisodeStep& step : episode.steps) {
    ASSERT_TRUE(world.TrueState() == step.true_before) << "before " << step.replay;
    const cell::ScriptedAction action =
        cell::ParseScriptedAction(step.replay, world.ids(), "replay");
    EXPECT_EQ(action.action, step.world_action) << step.replay;
    const world::ActionResult result = world.Execute(action.action, action.pose);
    EXPECT_EQ(result.ok, step.ok) << step.replay;
    EXPECT_EQ(result.collapse, step.collapse) << step.replay;
    if (result.fault) break;
  }
  EXPECT_TRUE(world.TrueState() == episode.final_state) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(DemoScenes, ReplayTest, testing::ValuesIn(DemoScenes()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace clutterpick::eval
