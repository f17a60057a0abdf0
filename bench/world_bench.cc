// Speed of the robot cell on a 10-box pile: raw MuJoCo steps, whole actions, camera frames.
#include <benchmark/benchmark.h>

#include "bench_piles.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/scenario/scene_generator.h"
#include "clutterpick/scenario/scripted_slide.h"
#include "clutterpick/world/world.h"

namespace {

using namespace clutterpick;

// Simulated time steps per second with the hands parked (Wait runs plain mj_step).
void BM_MujocoSteps(benchmark::State& state) {
  world::World world(bench::TenBoxPile());
  world.Settle();
  const double dt = world.config().timestep_s;
  constexpr int kSteps = 500;
  for (auto _ : state) benchmark::DoNotOptimize(world.Wait(kSteps * dt));
  state.SetItemsProcessed(state.iterations() * kSteps);
}
BENCHMARK(BM_MujocoSteps)->Unit(benchmark::kMillisecond);

// Whole supported slides (place the hands, press, slide, withdraw, settle), on a fresh world.
void BM_SupportedSlide(benchmark::State& state) {
  world::World settled(bench::TenBoxPile());
  settled.Settle();
  const core::Slide slide = scenario::ScriptedSupportedSlides(settled.TrueState()).front();
  for (auto _ : state) {
    state.PauseTiming();
    world::World world(bench::TenBoxPile());
    world.Settle();
    state.ResumeTiming();
    const world::ActionResult result = world.Slide(slide);
    if (!result.ok) state.SkipWithError(("slide failed: " + result.reason).c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SupportedSlide)->Unit(benchmark::kMillisecond);

// Removing a free box (descend, close, lift, carry away, settle the rest); "x3" stands alone.
void BM_RemoveFreeBox(benchmark::State& state) {
  world::World probe(bench::TenBoxPile());
  int free_box = -1;
  for (size_t i = 0; i < probe.ids().size(); ++i) {
    if (probe.ids()[i] == "x3") free_box = static_cast<int>(i);
  }
  for (auto _ : state) {
    state.PauseTiming();
    world::World world(bench::TenBoxPile());
    world.Settle();
    state.ResumeTiming();
    const world::ActionResult result = world.Execute(core::Remove{free_box});
    if (!result.ok) state.SkipWithError(("remove failed: " + result.reason).c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RemoveFreeBox)->Unit(benchmark::kMillisecond);

// Building the MJCF, compiling it and settling the pile.
void BM_BuildAndSettle(benchmark::State& state) {
  for (auto _ : state) {
    world::World world(bench::TenBoxPile());
    benchmark::DoNotOptimize(world.Settle());
  }
}
BENCHMARK(BM_BuildAndSettle)->Unit(benchmark::kMillisecond);

// One 640 x 480 RGB-D frame by ray casting.
void BM_RenderRgbd(benchmark::State& state) {
  world::World world(bench::TenBoxPile());
  world.Settle();
  core::Rng rng(1);
  for (auto _ : state) benchmark::DoNotOptimize(world.Render(rng));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderRgbd)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
