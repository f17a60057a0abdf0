// Transition model speed: the MLP at batch 1, 16 and 256 (with the floating-point rate it
// reaches) and a memoised prediction, the network alone (packed, and LibTorch's), its input
// features alone, the static baseline, and the physics oracle. Run with OPENBLAS_CORETYPE and
// OPENBLAS_L2_SIZE unset (see docs/benchmarks.md).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>

#include "clutterpick/cell/rules.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/physics/physics_model.h"

namespace {

using namespace clutterpick;

// Slot states of a plausible shape: a target and up to nine boxes around it on the table.
std::vector<core::State> RandomSlots(int count, core::Rng& rng) {
  std::vector<core::State> states;
  for (int i = 0; i < count; ++i) {
    core::State s;
    s.objects.resize(model::kSlots);
    const int present = 3 + rng.UniformInt(model::kSlots - 2);
    for (int k = 0; k < model::kSlots; ++k) {
      core::ObjectState& o = s.objects[k];
      o.present = k < present;
      const double h = rng.Uniform(0.02, 0.06);
      o.size = core::Vec3(rng.Uniform(0.04, 0.14), rng.Uniform(0.04, 0.14), h);
      o.pos = core::Vec3(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), 0.5 * h);
      o.yaw = rng.Uniform(-1.5, 1.5);
    }
    states.push_back(s);
  }
  return states;
}

const model::MlpModel& Network() {
  static const model::MlpModel mlp = [] {
    // Inference cost does not depend on the weights: one epoch on synthetic samples.
    core::Rng rng(1);
    std::vector<model::Sample> samples;
    for (const core::State& s : RandomSlots(64, rng)) samples.push_back({s, s, {0.0, 0.03, true}});
    model::TrainConfig config;
    config.epochs = 1;
    return model::MlpModel::Train(samples, config, nullptr);
  }();
  return mlp;
}

// The shipped network, and inputs of the kind the planner gives it: every shipped scene with
// the target slid 3 cm in each of the 16 directions, holding nothing and holding each box that
// rests on the target. A one-row pass reads only the weights of nonzero inputs, so its cost
// depends on the weights and on the piles.
const model::MlpModel& ShippedNetwork() {
  static const model::MlpModel mlp =
      model::MlpModel::Load(CLUTTERPICK_SOURCE_DIR "/models/default.pt", cell::CellConfig{});
  return mlp;
}

// Piles in slot order and slides of the planner's kind: every shipped scene's target slid
// `distance_m` in each of the 16 directions, holding nothing and holding each box that rests on
// the target.
struct PlannerSlides {
  std::vector<core::State> slots;
  std::vector<model::SlideAction> actions;
};

PlannerSlides PlannerSlidesOf(const std::vector<double>& distances_m) {
  PlannerSlides out;
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(CLUTTERPICK_SOURCE_DIR "/scenes"))
    files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    const core::State state = core::StateFromScene(core::LoadScene(file));
    for (int support = -1; support < state.size(); ++support) {
      if (support == 0 || (support > 0 && !cell::LiesAboveTarget(state, support))) continue;
      const core::State slots =
          model::ToSlots(state, model::SlotOrder(state, 0, std::max(support, -1)));
      for (const double distance : distances_m) {
        for (int d = 0; d < core::kSlideDirections; ++d) {
          out.slots.push_back(slots);
          out.actions.push_back({core::SlideDirectionAngle(d), distance, support > 0});
        }
      }
    }
  }
  return out;
}

const std::vector<float>& PlannerInputs() {
  static const std::vector<float> inputs = [] {
    const PlannerSlides slides = PlannerSlidesOf({0.03});
    std::vector<float> x(slides.slots.size() * model::kInputSize);
    for (size_t i = 0; i < slides.slots.size(); ++i) {
      model::EncodeInput(slides.slots[i], slides.actions[i], x.data() + i * model::kInputSize);
    }
    return x;
  }();
  return inputs;
}

// The shipped network on `batch` planner inputs at a time, cycling through all of them, on the
// best kernels this CPU has (second argument 0) or on the AVX2 ones (1).
void BM_ShippedNetwork(benchmark::State& state) {
  const model::MlpModel& mlp = ShippedNetwork();
  const std::vector<float>& all = PlannerInputs();
  const int batch = static_cast<int>(state.range(0));
  const auto pass =
      state.range(1) == 0 ? model::MlpModel::Pass::kPacked : model::MlpModel::Pass::kPackedAvx2;
  const int rows = static_cast<int>(all.size() / model::kInputSize);
  std::vector<std::vector<float>> batches;
  for (int first = 0; first + batch <= rows; first += batch) {
    batches.emplace_back(
        all.begin() + static_cast<std::ptrdiff_t>(first) * model::kInputSize,
        all.begin() + static_cast<std::ptrdiff_t>(first + batch) * model::kInputSize);
  }
  size_t next = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(mlp.Outputs(batches[next], pass));
    next = (next + 1) % batches.size();
  }
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["rows"] = rows;
  state.counters["gflops"] = benchmark::Counter(
      mlp.FlopsPerSample() * static_cast<double>(state.iterations() * batch) * 1e-9,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ShippedNetwork)
    ->ArgsProduct({{1, 16, 256}, {0, 1}})
    ->ArgNames({"batch", "avx2"})
    ->Unit(benchmark::kMicrosecond);

// The shipped network's predictions with their input encoding, on `batch` of the planner's
// slides at a time: four distances, so that at batch 1 the piles cycle through six times more
// than the memo holds and nearly every call is computed.
void BM_ShippedPrediction(benchmark::State& state) {
  const model::MlpModel& mlp = ShippedNetwork();
  static const PlannerSlides all = PlannerSlidesOf({0.02, 0.03, 0.04, 0.05});
  const size_t batch = static_cast<size_t>(state.range(0));
  std::vector<core::State> slots(batch), out;
  std::vector<model::SlideAction> actions(batch);
  model::Workspace ws;
  size_t next = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < batch; ++i, next = (next + 1) % all.slots.size()) {
      slots[i] = all.slots[next];
      actions[i] = all.actions[next];
    }
    mlp.PredictSlotsInto(slots, actions, nullptr, ws, &out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(batch));
  state.counters["piles"] = static_cast<double>(all.slots.size());
}
BENCHMARK(BM_ShippedPrediction)->Arg(1)->Arg(16)->Arg(256)->Unit(benchmark::kMicrosecond);

// Predictions of `batch` piles at a time. A one-row prediction is memoised (a pile asked about
// again costs a lookup), so at batch 1 the piles cycle through four times more than the memo
// holds and every call is computed, unless `repeat` asks the same pile every time.
void RunBatch(benchmark::State& state, const model::TransitionModel& model, int batch,
              bool repeat = false) {
  core::Rng rng(2);
  const std::vector<core::State> pool = RandomSlots(batch == 1 && !repeat ? 4096 : batch, rng);
  std::vector<core::State> slots(pool.begin(), pool.begin() + batch);
  const std::vector<model::SlideAction> actions(batch, model::SlideAction{0.3, 0.03, true});
  model::Workspace ws;
  std::vector<core::State> out;
  size_t next = 0;
  for (auto _ : state) {
    if (batch == 1) slots[0] = pool[next];
    model.PredictSlotsInto(slots, actions, &rng, ws, &out);
    benchmark::DoNotOptimize(out.data());
    next = (next + 1) % pool.size();
  }
  state.SetItemsProcessed(state.iterations() * batch);
}

void BM_MlpBatch(benchmark::State& state) {
  const model::MlpModel& mlp = Network();
  RunBatch(state, mlp, static_cast<int>(state.range(0)));
  state.counters["flops_per_sample"] = mlp.FlopsPerSample();
  state.counters["gflops"] = benchmark::Counter(
      mlp.FlopsPerSample() * static_cast<double>(state.iterations() * state.range(0)) * 1e-9,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MlpBatch)->Arg(1)->Arg(16)->Arg(256)->Unit(benchmark::kMicrosecond);

// A one-row prediction of a pile asked about before: the memo's lookup and the noise.
void BM_MlpMemoHit(benchmark::State& state) { RunBatch(state, Network(), 1, /*repeat=*/true); }
BENCHMARK(BM_MlpMemoHit)->Unit(benchmark::kMicrosecond);

// The network alone on encoded inputs: the packed pass that predictions use, and LibTorch's.
void RunNetwork(benchmark::State& state, model::MlpModel::Pass pass) {
  const model::MlpModel& mlp = Network();
  const int batch = static_cast<int>(state.range(0));
  core::Rng rng(2);
  std::vector<float> inputs(static_cast<size_t>(batch) * model::kInputSize);
  const std::vector<core::State> slots = RandomSlots(batch, rng);
  for (int i = 0; i < batch; ++i) {
    model::EncodeInput(slots[i], {0.3, 0.03, true}, inputs.data() + i * model::kInputSize);
  }
  for (auto _ : state) benchmark::DoNotOptimize(mlp.Outputs(inputs, pass));
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["gflops"] = benchmark::Counter(
      mlp.FlopsPerSample() * static_cast<double>(state.iterations() * batch) * 1e-9,
      benchmark::Counter::kIsRate);
}
void BM_NetworkPacked(benchmark::State& state) {
  RunNetwork(state, model::MlpModel::Pass::kPacked);
}
void BM_NetworkLibTorch(benchmark::State& state) {
  RunNetwork(state, model::MlpModel::Pass::kLibTorch);
}
BENCHMARK(BM_NetworkPacked)->Arg(1)->Arg(16)->Arg(256)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NetworkLibTorch)->Arg(1)->Arg(16)->Arg(256)->Unit(benchmark::kMicrosecond);

void BM_StaticBatch(benchmark::State& state) {
  RunBatch(state, model::StaticModel(), static_cast<int>(state.range(0)));
}
BENCHMARK(BM_StaticBatch)->Arg(256)->Unit(benchmark::kMicrosecond);

// The network's inputs alone: the slot features, the slide geometry and the hands' contacts
// (cell::SupportContact and PressContact), the part of a prediction that is not the network.
void BM_EncodeInput(benchmark::State& state) {
  core::Rng rng(2);
  const std::vector<core::State> slots = RandomSlots(256, rng);
  const model::SlideAction action{0.3, 0.03, true};
  std::vector<float> input(model::kInputSize);
  const cell::CellConfig cell;
  for (auto _ : state) {
    for (const core::State& s : slots) {
      model::EncodeInput(s, action, input.data(), cell);
      benchmark::DoNotOptimize(input.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(slots.size()));
}
BENCHMARK(BM_EncodeInput)->Unit(benchmark::kMicrosecond);

void BM_Physics(benchmark::State& state) {
  // A calm three-box pile: build the world, settle, slide with support.
  core::State s;
  s.objects.resize(model::kSlots);
  for (auto& o : s.objects) o.present = false;
  s.objects[0] = {core::Vec3(0.0, 0.0, 0.02), 0.0, core::Vec3(0.14, 0.09, 0.04), true};
  s.objects[1] = {core::Vec3(0.04, 0.0, 0.065), 0.2, core::Vec3(0.06, 0.06, 0.05), true};
  s.objects[2] = {core::Vec3(-0.15, 0.08, 0.025), 0.4, core::Vec3(0.08, 0.06, 0.05), true};
  const physics::PhysicsModel physics;
  for (auto _ : state) {
    benchmark::DoNotOptimize(physics.PredictSlots({s}, {{0.0, 0.03, true}}, nullptr));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Physics)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
