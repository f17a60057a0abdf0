#pragma once

#include "clutterpick/pomdp/problem.h"

namespace clutterpick::pomdp {

// The tiger problem (Kaelbling, Littman & Cassandra 1998), episodic: a tiger is behind the left
// or the right door with equal chance. Listening costs 1 and reports the tiger's side correctly
// with probability 0.85; opening the tiger's door costs 100, the other door pays 10, and either
// ends the episode. Discount 0.95. docs/pomdp.md gives the sources.
struct TigerState {
  bool tiger_left = true;
};

class Tiger final : public Problem<TigerState> {
 public:
  enum Action { kListen = 0, kOpenLeft = 1, kOpenRight = 2 };
  enum Observation : uint64_t { kHearLeft = 0, kHearRight = 1, kNone = 2 };
  static constexpr double kListenAccuracy = 0.85;

  int NumActions() const override { return 3; }
  double Discount() const override { return 0.95; }
  double RewardRange() const override { return 110.0; }  // +10 down to -100
  TigerState SampleStartState(core::Rng& rng) const override;
  StepResult Step(Workspace& ws, TigerState& state, int action, core::Rng& rng) const override;
};

// The hand policy: listen until one side has been heard two times more than the other, then
// open the other door.
int TigerHandPolicy(const History& history);

}  // namespace clutterpick::pomdp
