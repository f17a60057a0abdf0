#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "clutterpick/pomdp/problem.h"

namespace clutterpick::pomdp {

// RockSample(n, k) (Smith & Simmons, "Heuristic Search Value Iteration for POMDPs", UAI 2004),
// as the POMCP paper and its public code define it: an n x n grid, k rocks at known cells, each
// good or bad with equal chance. Moving north, east, south or west; sampling the rock under the
// rover (+10 if good, then it is bad; -10 if bad); checking rock i, which reports its type
// correctly with probability (1 + 2^(-d / d0)) / 2 at distance d (d0 = 20); leaving the grid
// east ends the episode with +10. Discount 0.95. docs/pomdp.md gives the sources.
inline constexpr int kMaxRocks = 24;

struct RockSampleState {
  int8_t x = 0, y = 0;
  uint32_t good = 0;       // bit i: rock i is good
  uint32_t collected = 0;  // bit i: rock i has been sampled
  // What the history says of each rock, the same in every particle of a belief (POMCP keeps it
  // in the state too): good minus bad reports, checks made, and whether a check from its own
  // cell (which cannot err) settled it.
  std::array<int8_t, kMaxRocks> reports{};
  std::array<int8_t, kMaxRocks> checks{};
  uint32_t settled = 0;
};

class RockSample final : public Problem<RockSampleState> {
 public:
  enum Action { kNorth = 0, kEast = 1, kSouth = 2, kWest = 3, kSample = 4, kFirstCheck = 5 };
  enum Observation : uint64_t { kNone = 0, kGood = 1, kBad = 2 };
  struct Cell {
    int x = 0, y = 0;
  };

  // The rock cells and start of Smith & Simmons for (7, 8) and (11, 11); other sizes draw
  // distinct rock cells with a fixed seed and start at (0, n / 2), as the POMCP code does.
  // Throws core::InputError for an impossible grid (n < 1, k < 0, k > n^2 or k > kMaxRocks).
  RockSample(int size, int rocks);

  int size() const { return size_; }
  int rocks() const { return static_cast<int>(rock_cells_.size()); }
  const std::vector<Cell>& rock_cells() const { return rock_cells_; }
  Cell start() const { return start_; }
  double CheckAccuracy(const RockSampleState& state, int rock) const;

  int NumActions() const override { return kFirstCheck + rocks(); }
  double Discount() const override { return 0.95; }
  double RewardRange() const override { return 20.0; }
  RockSampleState SampleStartState(core::Rng& rng) const override;
  StepResult Step(Workspace& ws, RockSampleState& state, int action, core::Rng& rng) const override;
  void LegalActions(Workspace& ws, const RockSampleState& state, const History& history,
                    std::vector<int>* actions) const override;
  // POMCP's knowledge: sample a rock reported good more often than bad; head east once every
  // remaining rock looks bad; otherwise move towards rocks not yet looking bad, and check rocks
  // that are still uncertain (fewer than 5 checks, reports within one of even).
  void PreferredActions(Workspace& ws, const RockSampleState& state, const History& history,
                        std::vector<int>* actions) const override;
  // A random preferred action, or a random legal one when there is none.
  int RolloutAction(Workspace& ws, const RockSampleState& state, const History& history,
                    core::Rng& rng) const override;
  // POMCP's local transformation: turn one random rock's type, and keep the state only if it
  // then gives the real report of a check just made.
  bool Reinvigorate(Workspace& ws, RockSampleState* state, uint64_t simulated_observation,
                    const History& history, core::Rng& rng) const override;

 private:
  int RockAt(int x, int y) const { return grid_[static_cast<size_t>(y) * size_ + x]; }
  uint64_t Report(const RockSampleState& state, int rock, core::Rng& rng) const;

  int size_;
  Cell start_;
  std::vector<Cell> rock_cells_;
  std::vector<int> grid_;  // rock index per cell, -1 for none
  double half_efficiency_distance_ = 20.0;
};

}  // namespace clutterpick::pomdp
