// Time per perception stage on the 10-box bench pile: camera frame, segmentation, the whole
// perception (boxes, target, hypotheses, occlusion, graspability), graspability alone on the
// image and on a state, the prior belief, and the observation model of one particle.
#include <benchmark/benchmark.h>

#include "bench_piles.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/graspability.h"
#include "clutterpick/perception/observation_model.h"
#include "clutterpick/perception/perception.h"
#include "clutterpick/perception/segmentation.h"
#include "clutterpick/world/world.h"

namespace {

using namespace clutterpick;

// One settled world and its frame, shared by the stages.
struct Frame {
  world::World world{bench::TenBoxPile()};
  cell::RgbdImage image;
  core::Vec3 target_size;
  Frame() {
    world.Settle();
    core::Rng rng(1);
    image = world.Render(rng);
    target_size = world.TrueState().target().size;
  }
  const cell::CellConfig& cell() const { return world.config().cell; }
};

Frame& SharedFrame() {
  static Frame frame;
  return frame;
}

void BM_CameraFrame(benchmark::State& state) {
  Frame& f = SharedFrame();
  core::Rng rng(2);
  for (auto _ : state) benchmark::DoNotOptimize(f.world.Render(rng));
}
BENCHMARK(BM_CameraFrame)->Unit(benchmark::kMillisecond);

void BM_Segmentation(benchmark::State& state) {
  Frame& f = SharedFrame();
  for (auto _ : state) {
    const perception::DepthView view(f.image, 0.001);
    benchmark::DoNotOptimize(perception::Segment(view));
  }
}
BENCHMARK(BM_Segmentation)->Unit(benchmark::kMillisecond);

void BM_PerceiveWhole(benchmark::State& state) {
  Frame& f = SharedFrame();
  for (auto _ : state) {
    const perception::DepthView view(f.image, 0.001);
    benchmark::DoNotOptimize(perception::Perceive(view, f.target_size, f.cell()));
  }
}
BENCHMARK(BM_PerceiveWhole)->Unit(benchmark::kMillisecond);

void BM_GraspabilityOnImage(benchmark::State& state) {
  Frame& f = SharedFrame();
  const perception::DepthView view(f.image, 0.001);
  const perception::Perception seen = perception::Perceive(view, f.target_size, f.cell());
  perception::GraspabilityEvaluator evaluator(f.cell());
  // The highest box: fully visible, the usual candidate for a remove.
  for (auto _ : state) {
    benchmark::DoNotOptimize(perception::EvaluateGraspabilityOnImage(evaluator, view, seen, 0));
  }
}
BENCHMARK(BM_GraspabilityOnImage)->Unit(benchmark::kMillisecond);

void BM_GraspabilityOnState(benchmark::State& state) {
  Frame& f = SharedFrame();
  const core::State truth = f.world.TrueState();
  perception::GraspabilityEvaluator evaluator(f.cell());
  for (auto _ : state) benchmark::DoNotOptimize(evaluator.EvaluateOnState(truth, 0));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GraspabilityOnState)->Unit(benchmark::kMicrosecond);

// The planner's question ("graspable?") on every box of the pile in turn: the occlusion rule
// first, the search stopping at the first good grasp.
void BM_GraspableDecisionOnState(benchmark::State& state) {
  Frame& f = SharedFrame();
  const core::State truth = f.world.TrueState();
  perception::GraspabilityEvaluator evaluator(f.cell());
  int object = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(evaluator.EvaluateOnState(truth, object, /*decide_only=*/true));
    object = (object + 1) % truth.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GraspableDecisionOnState)->Unit(benchmark::kMicrosecond);

void BM_PriorBelief(benchmark::State& state) {
  Frame& f = SharedFrame();
  const perception::DepthView view(f.image, 0.001);
  const perception::Perception seen = perception::Perceive(view, f.target_size, f.cell());
  core::Rng rng(3);
  for (auto _ : state) benchmark::DoNotOptimize(perception::PriorBelief(seen, rng));
}
BENCHMARK(BM_PriorBelief)->Unit(benchmark::kMillisecond);

void BM_ObservationModel(benchmark::State& state) {
  Frame& f = SharedFrame();
  const core::State truth = f.world.TrueState();
  for (auto _ : state) {
    benchmark::DoNotOptimize(perception::PredictObservation(truth, f.image.intrinsics));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ObservationModel)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
