#pragma once

#include <cstdint>
#include <cstdlib>
#include <type_traits>
#include <vector>

#include "clutterpick/core/rng.h"

namespace clutterpick::pomdp {

// What one step of a problem's simulator gives (Silver & Veness 2010: the generative model G).
struct StepResult {
  uint64_t observation = 0;  // a key: equal keys branch to the same node of the search tree
  double reward = 0.0;
  bool terminal = false;
};

// One step of a history: the action taken and the observation that followed.
struct HistoryEntry {
  int action = 0;
  uint64_t observation = 0;
};
using History = std::vector<HistoryEntry>;

// What one search writes while it asks a problem: caches, buffers and counters. The problem
// itself stays constant during a search, so that trees on several threads share it, each with
// a workspace of its own (MuJoCo's mjModel beside its mjData). A problem with buffers of its own
// derives its workspace from this one.
struct BaseWorkspace {
  std::vector<int> legal_actions;  // the default rollout policy's
};

// A POMDP as the search sees it: a generative model, no probabilities. Actions are integers in
// [0, NumActions()). `State` is a value type the engine copies (particles, the simulated state).
// Every method is const and writes only the workspace it is given. The required methods are
// pure; the optional ones have the defaults described.
template <typename StateT, typename WorkspaceT = BaseWorkspace>
class Problem {
  static_assert(std::is_base_of_v<BaseWorkspace, WorkspaceT>);

 public:
  using State = StateT;
  using Workspace = WorkspaceT;
  virtual ~Problem() = default;

  // --- Required -------------------------------------------------------------------------------
  virtual int NumActions() const = 0;
  virtual double Discount() const = 0;
  // The largest minus the smallest reward of one step: the default exploration constant c.
  virtual double RewardRange() const = 0;
  // A state drawn from the initial belief.
  virtual State SampleStartState(core::Rng& rng) const = 0;
  // Advances `state` by `action`. Deterministic given the generator's state: every random choice
  // comes from `rng`.
  virtual StepResult Step(Workspace& ws, State& state, int action, core::Rng& rng) const = 0;

  // --- Optional -------------------------------------------------------------------------------
  // A workspace for one search thread. Default: a default-constructed one; a problem whose
  // workspace needs arguments must override this.
  virtual Workspace NewWorkspace() const {
    if constexpr (std::is_default_constructible_v<Workspace>) {
      return Workspace();
    } else {
      std::abort();
    }
  }
  // Step inside a rollout, where no tree node is looked up: a problem whose observation is
  // costly may leave it 0, as long as the state, reward, terminal flag and every draw from
  // `rng` are Step's. Default: Step.
  virtual StepResult RolloutStep(Workspace& ws, State& state, int action, core::Rng& rng) const {
    return Step(ws, state, action, rng);
  }
  // The actions allowed after `history` in `state` (appended to `actions`); none ends a
  // simulation there. Default: all.
  virtual void LegalActions(Workspace& ws, const State& state, const History& history,
                            std::vector<int>* actions) const {
    (void)ws;
    (void)state;
    (void)history;
    for (int a = 0; a < NumActions(); ++a) actions->push_back(a);
  }
  // Domain knowledge: legal actions worth trying first (appended to `actions`). A new tree node
  // starts them with the search's prior visits and value (POMCP's "smart" knowledge). Default:
  // none.
  virtual void PreferredActions(Workspace& ws, const State& state, const History& history,
                                std::vector<int>* actions) const {
    (void)ws;
    (void)state;
    (void)history;
    (void)actions;
  }
  // The rollout (default) policy; -1 where no action is legal ends the rollout. Default: a
  // uniformly random legal action.
  virtual int RolloutAction(Workspace& ws, const State& state, const History& history,
                            core::Rng& rng) const {
    std::vector<int>& legal = ws.legal_actions;  // reused: a rollout allocates nothing once warm
    legal.clear();
    LegalActions(ws, state, history, &legal);
    return legal.empty() ? -1 : legal[rng.UniformInt(static_cast<int>(legal.size()))];
  }
  // Particle reinvigoration (POMCP's local transformations). `state` is a particle of the last
  // belief stepped with the real action, which gave `simulated_observation`; `history` ends with
  // the real action and observation. Turn it into a state consistent with the history and
  // return true, or return false to drop it. Default: keep it when the observations agree
  // (rejection sampling).
  virtual bool Reinvigorate(Workspace& ws, State* state, uint64_t simulated_observation,
                            const History& history, core::Rng& rng) const {
    (void)ws;
    (void)state;
    (void)rng;
    return simulated_observation == history.back().observation;
  }
};

}  // namespace clutterpick::pomdp
