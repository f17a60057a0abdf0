// The slide suite's piles: what each family promises, checked on the scene and in the world.
#include "clutterpick/scenario/slide_scenes.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "clutterpick/cell/hands.h"
#include "clutterpick/cell/rules.h"
#include "clutterpick/core/state.h"
#include "clutterpick/world/world.h"

namespace clutterpick::scenario {
namespace {

namespace fs = std::filesystem;

// The boxes lying over the target.
std::vector<int> Over(const core::State& state) {
  std::vector<int> over;
  for (int k = 1; k < state.size(); ++k) {
    if (cell::LiesAboveTarget(state, k)) over.push_back(k);
  }
  return over;
}

TEST(SlideScenesTest, EveryFamilyRestsAsWrittenAndKeepsItsPromise) {
  const PileConfig config;
  const cell::GripperConfig gripper;
  for (const SlideFamily family : kSlideFamilies) {
    for (uint64_t seed = 0; seed < 4; ++seed) {
      core::Rng rng(seed);
      const core::Scene scene = SlidePile(family, config, rng, "pile");
      SCOPED_TRACE(SlideFamilyName(family) + " seed " + std::to_string(seed));
      core::Rng again(seed);
      EXPECT_EQ(core::DumpScene(SlidePile(family, config, again, "pile")), core::DumpScene(scene));
      EXPECT_NO_THROW(core::ParseScene(core::DumpScene(scene), "generated"));
      const world::SettleReport settle = CheckStability(scene);
      EXPECT_TRUE(settle.stable);
      EXPECT_LE(settle.max_shift_m, config.rest_shift_m);

      const core::State state = core::StateFromScene(scene);
      EXPECT_GE(core::OcclusionRatio(state), 0.15);
      const std::vector<int> over = Over(state);
      ASSERT_FALSE(over.empty());
      // Every box over the target keeps standing without it: its load's centre lies inside
      // what holds it up once the target is gone.
      core::State without_target = state;
      without_target.objects[0].present = false;
      for (int k : over) {
        EXPECT_GT(cell::LoadedSupportMargin(without_target, k, cell::SupportTolerances{}), 0.0)
            << scene.objects[k].id;
      }
      switch (family) {
        case SlideFamily::kBoard:
          ASSERT_EQ(over.size(), 1u);
          EXPECT_FALSE(cell::FitsJaws(state.objects[over[0]], gripper));
          break;
        case SlideFamily::kEdge:
          EXPECT_GE(over.size(), 2u);
          EXPECT_LE(over.size(), 3u);
          for (int k : over) {
            core::State fewer = state;
            fewer.objects[k].present = false;
            EXPECT_GE(core::OcclusionRatio(fewer), 0.12) << "one remove uncovers the target";
          }
          break;
        case SlideFamily::kStack: {
          ASSERT_EQ(scene.objects[2].id, "s1");
          ASSERT_EQ(scene.objects[3].id, "s2");
          EXPECT_TRUE(cell::RestsOn(state, 3, 2, cell::SupportTolerances{}));
          EXPECT_TRUE(cell::RestsOn(state, 2, 0, cell::SupportTolerances{}));
          break;
        }
      }
    }
  }
}

TEST(SlideScenesTest, TheShippedSuiteIsWhatGenerateMakes) {
  // scenes/slide_*.json are `clutterpick generate slide --count 15 --seed 1`.
  core::Rng root(1);
  for (int k = 0; k < 15; ++k) {
    const SlideFamily family = kSlideFamilies[k % 3];
    const std::string name = "slide_" + SlideFamilyName(family) + "_00" + std::to_string(k / 3 + 1);
    core::Rng rng = root.Fork(static_cast<uint64_t>(k));
    const core::Scene made = SlidePile(family, PileConfig{}, rng, name);
    const core::Scene shipped =
        core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / (name + ".json"));
    EXPECT_EQ(core::DumpScene(made), core::DumpScene(shipped)) << name;
  }
}

}  // namespace
}  // namespace clutterpick::scenario
