// The world keeps still what stands still: seeded lone boxes, random piles and boards across two
// boxes left alone for 5 s (bench/stability_study runs the full counts).
#include "clutterpick/scenario/stability.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "clutterpick/scenario/scene_generator.h"

namespace clutterpick::scenario {
namespace {

TEST(StabilityTest, LoneBoxesLieWhollyOnTheTableAndRestOnIt) {
  for (uint64_t seed = 0; seed < 200; ++seed) {
    core::Rng rng(seed);
    const core::Scene scene = LoneBox(rng, "lone");
    ASSERT_EQ(scene.objects.size(), 1u);
    const core::Box& box = scene.objects[0];
    EXPECT_DOUBLE_EQ(box.pos.z(), 0.5 * box.size.z());
    for (const core::Vec2& corner : box.Geometry().Footprint().Corners()) {
      EXPECT_LE(std::abs(corner.x()), 0.5 * scene.table.size.x());
      EXPECT_LE(std::abs(corner.y()), 0.5 * scene.table.size.y());
    }
  }
}

TEST(StabilityTest, NoLoneBoxMovesAMillimetreOrTiltsADegreeInFiveSeconds) {
  for (uint64_t k = 0; k < 100; ++k) {
    core::Rng rng(10000 + k);  // the benchmark's first hundred
    const Drift drift = LeaveAlone(LoneBox(rng, fmt::format("lone{}", k)), 5.0);
    EXPECT_FALSE(drift.fault) << k;
    EXPECT_LT(drift.max_shift_m, 0.001) << k;
    EXPECT_LT(drift.max_tilt_deg, 1.0) << k;
  }
}

TEST(StabilityTest, RandomPilesStandAsWrittenForFiveSeconds) {
  const core::Rng root(0);  // `generate random --seed 0`
  std::vector<double> drifts;
  for (uint64_t k = 0; k < 12; ++k) {
    core::Rng rng = root.Fork(k);
    const core::Scene scene = RandomPile(PileConfig{}, rng, fmt::format("pile_{:03d}", k + 1));
    const Drift drift = LeaveAlone(scene, 5.0);
    EXPECT_FALSE(drift.fault) << scene.name;
    // The validate rule, and far less for most.
    EXPECT_LE(drift.max_shift_m, 0.005) << scene.name;
    EXPECT_LE(drift.max_tilt_deg, 5.0) << scene.name;
    drifts.push_back(drift.max_shift_m);
  }
  std::sort(drifts.begin(), drifts.end());
  EXPECT_LT(0.5 * (drifts[5] + drifts[6]), 0.0005);
}

TEST(StabilityTest, BoardsAcrossTwoBoxesStayWithinAMillimetre) {
  for (uint64_t k = 0; k < 10; ++k) {
    core::Rng rng(20000 + k);
    const core::Scene scene = BoardAcrossTwo(rng, fmt::format("board{}", k));
    // The board is wider than the gripper opens, both ways.
    EXPECT_GT(std::min(scene.objects[2].size.x(), scene.objects[2].size.y()), 0.14);
    const Drift drift = LeaveAlone(scene, 5.0);
    EXPECT_LT(drift.max_shift_m, 0.001) << scene.name;
    EXPECT_LT(drift.max_tilt_deg, 1.0) << scene.name;
  }
}

}  // namespace
}  // namespace clutterpick::scenario
