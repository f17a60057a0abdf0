// One planner decision (1000 simulations, the shipped network) on the first frame of a few
// shipped scenes: the agent perceives the settled pile, builds its belief, then searches.
// Only the decision is timed. `--benchmark_filter` picks a scene and a method; `perf record` on one
// filter profiles it.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <string>

#include "clutterpick/agent/agent.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/world/world.h"

namespace {

using namespace clutterpick;

const model::MlpModel& Network() {
  static const model::MlpModel model =
      model::MlpModel::Load(std::filesystem::path(CLUTTERPICK_SOURCE_DIR) / "models" / "default.pt",
                            world::WorldConfig{}.cell);  // the hands of the worlds below
  return model;
}

void BM_Decision(benchmark::State& state, const std::string& scene_name, planner::Method method) {
  const core::Scene scene = core::LoadScene(std::filesystem::path(CLUTTERPICK_SOURCE_DIR) /
                                            "scenes" / (scene_name + ".json"));
  world::World world(scene);
  world.Settle();
  agent::AgentConfig config;
  config.method = method;
  config.seed = 7;
  core::Rng camera(3);
  const cell::RgbdImage image = world.Render(camera);
  long calls = 0;
  for (auto _ : state) {
    state.PauseTiming();
    agent::Agent robot(scene.objects[scene.TargetIndex()].size, scene.table, Network(), config,
                       world.config().cell);
    robot.Observe(image);
    state.ResumeTiming();
    const agent::Command command = robot.Decide();
    calls = command.decision.model_calls;
    benchmark::DoNotOptimize(command);
  }
  state.counters["model_calls"] = static_cast<double>(calls);
}

void Register() {
  for (const char* scene : {"pattern10", "pattern05", "sceneA_001", "sceneB_003", "slide_board_001",
                            "slide_edge_002", "slide_stack_001"}) {
    for (const planner::Method method : {planner::Method::kProposed, planner::Method::kSingleArm}) {
      benchmark::RegisterBenchmark(
          (std::string("BM_Decision/") + scene + "/" + planner::MethodName(method)).c_str(),
          [scene = std::string(scene), method](benchmark::State& s) {
            BM_Decision(s, scene, method);
          })
          ->Unit(benchmark::kMillisecond)
          ->MinTime(1.0);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
