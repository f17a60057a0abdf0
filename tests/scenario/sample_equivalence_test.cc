// Samples of the sim dataset made in the faster world against the fixed-phase world, which is
// the world as it was before 2026-12-25 (docs/benchmarks.md, "Physics at MuJoCo's speed").
#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "clutterpick/scenario/data_generation.h"
#include "clutterpick/scenario/scene_generator.h"
#include "clutterpick/world/world.h"

namespace clutterpick::scenario {
namespace {

// The largest box differences of the first `piles` sim piles, made in both worlds; the piles
// themselves are drawn as the fixed-phase world builds them, so that both worlds get the same.
std::vector<double> Differences(const world::WorldConfig& faster, int piles) {
  GenerationConfig fixed_config, faster_config;
  fixed_config.pile.world = world::FixedPhaseWorld();
  faster_config.pile.world = faster;
  std::vector<double> differences;
  for (int index = 0; index < piles; ++index) {
    core::Rng rng = core::Rng(0).Fork(static_cast<uint64_t>(index));
    const core::Scene scene = RandomPile(fixed_config.pile, rng, "sample");
    core::Rng fixed_rng = rng, faster_rng = rng;
    const auto a = PileSlideSample(scene, fixed_config, fixed_rng);
    const auto b = PileSlideSample(scene, faster_config, faster_rng);
    EXPECT_EQ(a.has_value(), b.has_value()) << "pile " << index;
    if (a && b) differences.push_back(LargestPoseDifference(*a, *b));
  }
  std::sort(differences.begin(), differences.end());
  return differences;
}

TEST(SampleEquivalenceTest, TheSparseSolverGivesTheFixedPhaseSamplesToRounding) {
  // Only the solver's matrices differ: the same equations, rounded otherwise.
  world::WorldConfig sparse_only = world::FixedPhaseWorld();
  sparse_only.sparse_solver = true;
  const std::vector<double> differences = Differences(sparse_only, 20);
  ASSERT_GE(differences.size(), 10u);
  EXPECT_LT(differences[differences.size() * 9 / 10], 1e-5);
  EXPECT_LT(differences.back(), 0.001);
}

TEST(SampleEquivalenceTest, HalfTheFasterWorldsSamplesMatchTheFixedPhaseOnesWithinAMillimetre) {
  // The faster world leaves out about a second of holding and waiting on piles it finds at rest,
  // that is slower than 1 mm/s (docs/decisions.md, "Settling"): a pile that creeps under
  // MuJoCo's soft contacts moves less, by up to a millimetre. A pile that topples takes another
  // course, so only the median is bounded (docs/benchmarks.md has the spread).
  const std::vector<double> differences = Differences(world::WorldConfig{}, 20);
  ASSERT_GE(differences.size(), 10u);
  EXPECT_LT(differences[differences.size() / 2], 0.001);
}

}  // namespace
}  // namespace clutterpick::scenario
