// Speed of the robot cell on a 10-box pile: raw MuJoCo steps, whole actions, camera frames.
#include <stdexcept>

#include <benchmark/benchmark.h>

#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/eval/scene_generator.h"
#include "clutterpick/eval/scripted_slide.h"
#include "clutterpick/world/world.h"

namespace {

using namespace clutterpick;

// A fixed, stable 10-box pile: pattern 9 (a tower on the target) with five more boxes around,
// two of them stacked.
const core::Scene& TenBoxPile() {
  static const core::Scene scene = [] {
    core::Scene pile = core::LoadScene(CLUTTERPICK_SOURCE_DIR "/scenes/pattern09.json");
    pile.name = "bench10";
    const double extra[5][6] = {{0.18, 0.10, 0.08, 0.08, 0.04, 0.0},
                                {0.18, -0.10, 0.08, 0.08, 0.04, 0.0},
                                {0.18, 0.10, 0.06, 0.06, 0.03, 0.3},
                                {-0.20, -0.15, 0.10, 0.06, 0.05, 0.2},
                                {0.18, -0.10, 0.05, 0.05, 0.03, -0.4}};
    for (int k = 0; k < 5; ++k) {
      core::Box box;
      box.id = "x" + std::to_string(k);
      box.pos = {extra[k][0], extra[k][1], 0.0};
      box.size = {extra[k][2], extra[k][3], extra[k][4]};
      box.yaw = extra[k][5];
      pile.objects.push_back(box);
    }
    std::vector<int> order(pile.objects.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    eval::DropBoxes(pile, order);
    core::ValidateSceneGeometry(pile, pile.name);
    if (!eval::CheckStability(pile).stable)
      throw std::runtime_error("the 10-box bench pile is unstable");
    return pile;
  }();
  return scene;
}

// Simulated time steps per second with the hands parked (Wait runs plain mj_step).
void BM_MujocoSteps(benchmark::State& state) {
  world::World world(TenBoxPile());
  world.Settle();
  const double dt = world.config().timestep_s;
  constexpr int kSteps = 500;
  for (auto _ : state) benchmark::DoNotOptimize(world.Wait(kSteps * dt));
  state.SetItemsProcessed(state.iterations() * kSteps);
}
BENCHMARK(BM_MujocoSteps)->Unit(benchmark::kMillisecond);

// Whole supported slides (place the hands, press, slide, withdraw, settle), on a fresh world.
void BM_SupportedSlide(benchmark::State& state) {
  world::World settled(TenBoxPile());
  settled.Settle();
  const core::Slide slide = eval::ScriptedSupportedSlides(settled.TrueState()).front();
  for (auto _ : state) {
    state.PauseTiming();
    world::World world(TenBoxPile());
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
  world::World probe(TenBoxPile());
  int free_box = -1;
  for (size_t i = 0; i < probe.ids().size(); ++i) {
    if (probe.ids()[i] == "x3") free_box = static_cast<int>(i);
  }
  for (auto _ : state) {
    state.PauseTiming();
    world::World world(TenBoxPile());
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
    world::World world(TenBoxPile());
    benchmark::DoNotOptimize(world.Settle());
  }
}
BENCHMARK(BM_BuildAndSettle)->Unit(benchmark::kMillisecond);

// One 640 x 480 RGB-D frame by ray casting.
void BM_RenderRgbd(benchmark::State& state) {
  world::World world(TenBoxPile());
  world.Settle();
  core::Rng rng(1);
  for (auto _ : state) benchmark::DoNotOptimize(world.Render(rng));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderRgbd)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
