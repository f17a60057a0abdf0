#pragma once

#include <cstdint>

namespace clutterpick::core {

// The project's only source of randomness: explicit, seeded, and identical on every platform
// (xoshiro256** seeded through splitmix64; the normal variate is our own Box-Muller, because the
// standard library's distributions differ between implementations).
class Rng {
 public:
  explicit Rng(uint64_t seed);

  uint64_t NextU64();
  // Uniform in [0, 1).
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  // Uniform integer in [0, n); n must be positive.
  int UniformInt(int n);
  // Normal with the given mean and standard deviation.
  double Normal(double mean, double sigma);
  bool Bernoulli(double p) { return Uniform() < p; }

  // An independent generator derived from this one's seed and `stream`, so that work split into
  // parts (per image, per scene, per thread) draws the same numbers however it is scheduled.
  Rng Fork(uint64_t stream) const;

 private:
  uint64_t seed_;
  uint64_t s_[4];
};

}  // namespace clutterpick::core
