// Simulations per second of the POMCP engine on Tiger and RockSample(7, 8), one tree and two
// trees in parallel, searching from the start belief.
#include <benchmark/benchmark.h>

#include "clutterpick/pomdp/pomcp.h"
#include "clutterpick/pomdp/rocksample.h"
#include "clutterpick/pomdp/tiger.h"

namespace clutterpick::pomdp {
namespace {

template <typename Problem>
void SearchFromTheStart(benchmark::State& state, const Problem& problem) {
  const long simulations = state.range(0);
  const int threads = static_cast<int>(state.range(1));
  uint64_t seed = 0;
  for (auto _ : state) {
    PomcpConfig config;
    config.seed = seed++;
    ParallelPomcp<typename Problem::State> search(problem, config, threads);
    benchmark::DoNotOptimize(search.Search({.simulations = simulations}));
  }
  state.SetItemsProcessed(state.iterations() * simulations);  // items: simulations
  state.counters["bytes_per_node"] = static_cast<double>(
      Pomcp<typename Problem::State>::kBytesPerObservationNode +
      Pomcp<typename Problem::State>::kBytesPerActionNode * problem.NumActions());
}

void BM_RockSample78(benchmark::State& state) { SearchFromTheStart(state, RockSample(7, 8)); }
void BM_Tiger(benchmark::State& state) { SearchFromTheStart(state, Tiger()); }

BENCHMARK(BM_RockSample78)
    ->Args({1 << 14, 1})
    ->Args({1 << 14, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Tiger)
    ->Args({1 << 16, 1})
    ->Args({1 << 16, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace clutterpick::pomdp

BENCHMARK_MAIN();
