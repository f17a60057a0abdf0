#pragma once

#include <cmath>
#include <vector>

#include "clutterpick/pomdp/pomcp.h"

namespace clutterpick::pomdp {

struct EpisodeResult {
  double discounted_return = 0.0;
  double undiscounted_return = 0.0;
  int steps = 0;
  long simulations = 0;
  double search_seconds = 0.0;
  int belief_resets = 0;  // times no particle was consistent with the history
};

// One episode against a "real" state drawn from the start distribution with `world_seed` (the
// world's randomness is separate from the planner's): plan, act, observe, update, until a
// terminal step or `max_steps`. A belief that runs out is restarted from the start
// distribution, and counted.
template <typename State, typename Workspace>
EpisodeResult RunEpisode(const Problem<State, Workspace>& problem, const PomcpConfig& config,
                         const Budget& budget, int threads, uint64_t world_seed, int max_steps) {
  core::Rng world(world_seed);
  State truth = problem.SampleStartState(world);
  Workspace world_workspace = problem.NewWorkspace();  // the real steps' own
  ParallelPomcp<State, Workspace> planner(problem, config, threads);
  EpisodeResult result;
  double weight = 1.0;
  for (int step = 0; step < max_steps; ++step) {
    const SearchReport report = planner.Search(budget);
    result.simulations += report.simulations;
    result.search_seconds += report.seconds;
    const int action = planner.BestAction();
    const StepResult outcome = problem.Step(world_workspace, truth, action, world);
    result.discounted_return += weight * outcome.reward;
    result.undiscounted_return += outcome.reward;
    weight *= problem.Discount();
    result.steps = step + 1;
    if (outcome.terminal) break;
    if (!planner.Update(action, outcome.observation)) {
      ++result.belief_resets;
      PomcpConfig fresh = config;
      fresh.seed = config.seed + 7919 * static_cast<uint64_t>(step + 1);
      planner = ParallelPomcp<State, Workspace>(problem, fresh, threads);
    }
  }
  return result;
}

// Mean and standard error of the mean.
struct Summary {
  double mean = 0.0;
  double standard_error = 0.0;
};

inline Summary Summarise(const std::vector<double>& values) {
  Summary s;
  if (values.empty()) return s;
  for (double v : values) s.mean += v;
  s.mean /= static_cast<double>(values.size());
  if (values.size() > 1) {
    double squares = 0.0;
    for (double v : values) squares += (v - s.mean) * (v - s.mean);
    s.standard_error = std::sqrt(squares / static_cast<double>(values.size() - 1) /
                                 static_cast<double>(values.size()));
  }
  return s;
}

}  // namespace clutterpick::pomdp
