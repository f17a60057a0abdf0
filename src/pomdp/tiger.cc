#include "clutterpick/pomdp/tiger.h"

namespace clutterpick::pomdp {

TigerState Tiger::SampleStartState(core::Rng& rng) const { return {rng.Bernoulli(0.5)}; }

StepResult Tiger::Step(Workspace&, TigerState& state, int action, core::Rng& rng) const {
  if (action == kListen) {
    const bool hear_left = rng.Bernoulli(kListenAccuracy) == state.tiger_left;
    return {hear_left ? kHearLeft : kHearRight, -1.0, false};
  }
  const bool opened_tiger = (action == kOpenLeft) == state.tiger_left;
  return {kNone, opened_tiger ? -100.0 : 10.0, true};
}

int TigerHandPolicy(const History& history) {
  int lead_left = 0;
  for (const HistoryEntry& e : history) {
    if (e.action != Tiger::kListen) continue;
    lead_left += e.observation == Tiger::kHearLeft ? 1 : -1;
  }
  if (lead_left >= 2) return Tiger::kOpenRight;
  if (lead_left <= -2) return Tiger::kOpenLeft;
  return Tiger::kListen;
}

}  // namespace clutterpick::pomdp
