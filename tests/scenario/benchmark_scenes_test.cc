// Every shipped benchmark scene is valid and settles stably (docs/scene-format.md).
#include <filesystem>

#include <gtest/gtest.h>

#include "clutterpick/core/scene.h"
#include "clutterpick/core/state.h"
#include "clutterpick/scenario/scene_generator.h"

namespace clutterpick::scenario {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> BenchmarkScenes() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(BenchmarkScenesTest, TheSuiteHasTenPatternsAndTenEachOfScenesAAndB) {
  int patterns = 0, scene_a = 0, scene_b = 0;
  for (const std::string& name : BenchmarkScenes()) {
    patterns += name.rfind("pattern", 0) == 0;
    scene_a += name.rfind("sceneA_", 0) == 0;
    scene_b += name.rfind("sceneB_", 0) == 0;
  }
  EXPECT_EQ(patterns, 10);
  EXPECT_EQ(scene_a, 10);
  EXPECT_EQ(scene_b, 10);
}

TEST(BenchmarkScenesTest, TargetIsOnTheTableInPatterns1To2And6To10AndStackedIn3To5) {
  for (int k = 1; k <= 10; ++k) {
    const core::Scene scene =
        core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" /
                        ("pattern" + std::string(k < 10 ? "0" : "") + std::to_string(k) + ".json"));
    const core::State state = core::StateFromScene(scene);
    const double bottom = state.target().pos.z() - 0.5 * state.target().size.z();
    const bool stacked = bottom > 0.005;
    EXPECT_EQ(stacked, k >= 3 && k <= 5) << scene.name;
    // Every pattern hides part of the target: there is something to plan.
    EXPECT_GT(core::OcclusionRatio(state), 0.05) << scene.name;
  }
}

class BenchmarkSceneTest : public testing::TestWithParam<std::string> {};

TEST_P(BenchmarkSceneTest, ValidatesAndSettlesStably) {
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / (GetParam() + ".json"));
  EXPECT_EQ(scene.name, GetParam());
  const world::SettleReport report = CheckStability(scene);
  EXPECT_TRUE(report.stable) << "shift " << report.max_shift_m * 1e3 << " mm, tilt "
                             << report.max_tilt_deg << " deg";
  EXPECT_FALSE(report.fault);
}

INSTANTIATE_TEST_SUITE_P(Shipped, BenchmarkSceneTest, testing::ValuesIn(BenchmarkScenes()));

}  // namespace
}  // namespace clutterpick::scenario
