#include "clutterpick/core/rng.h"

#include <cmath>

#include <gtest/gtest.h>

namespace clutterpick::core {
namespace {

TEST(RngTest, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs |= x != c.NextU64();
  }
  EXPECT_TRUE(differs);
}

TEST(RngTest, UniformAndNormalHaveTheirMoments) {
  Rng rng(7);
  constexpr int kSamples = 200000;
  double sum = 0, sum_sq = 0, normal_sum = 0, normal_sq = 0;
  for (int i = 0; i < kSamples; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
    const double z = rng.Normal(1.0, 2.0);
    normal_sum += z;
    normal_sq += (z - 1.0) * (z - 1.0);
  }
  // Uniform: mean 1/2, variance 1/12; normal: mean 1, variance 4. Tolerances are ~5 standard
  // errors of each estimate.
  EXPECT_NEAR(sum / kSamples, 0.5, 5 * std::sqrt(1.0 / 12 / kSamples));
  EXPECT_NEAR(sum_sq / kSamples - 0.25, 1.0 / 12, 0.002);
  EXPECT_NEAR(normal_sum / kSamples, 1.0, 5 * 2.0 / std::sqrt(kSamples));
  EXPECT_NEAR(normal_sq / kSamples, 4.0, 5 * 4.0 * std::sqrt(2.0 / kSamples));
}

TEST(RngTest, UniformIntCoversItsRangeEvenly) {
  Rng rng(3);
  int counts[5] = {};
  for (int i = 0; i < 50000; ++i) ++counts[rng.UniformInt(5)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

TEST(RngTest, ForksAreReproducibleAndIndependentOfTheParentsUse) {
  Rng parent(9);
  Rng fork_before = parent.Fork(1);
  for (int i = 0; i < 10; ++i) parent.NextU64();
  Rng fork_after = parent.Fork(1);
  EXPECT_EQ(fork_before.NextU64(), fork_after.NextU64());
  EXPECT_NE(parent.Fork(1).NextU64(), parent.Fork(2).NextU64());
}

}  // namespace
}  // namespace clutterpick::core
