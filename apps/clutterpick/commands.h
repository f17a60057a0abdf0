#pragma once

#include <string>
#include <vector>

// The subcommands of the `clutterpick` program. Each parses nothing itself (main.cc owns the
// flags) and returns the process exit code: 0 success, 2 bad input, 1 internal failure.
namespace clutterpick::app {

constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 1;

struct ValidateOptions {
  std::vector<std::string> scenes;
  bool settle = true;
  bool strict = false;          // the default; accepted for scripts written before 2026-12
  bool allow_unstable = false;  // an unstable scene is reported, not an error
};
int Validate(const ValidateOptions& options);

struct SimulateOptions {
  std::string scene;
  std::vector<std::string> actions;
  bool json = false;
  unsigned long seed = 0;
};
int Simulate(const SimulateOptions& options);

struct GenerateOptions {
  std::string kind;  // random | perturb | slide | board | edge | stack
  std::string base;  // scene to perturb
  int count = 10;
  std::string out_dir;
  std::string prefix;
  double shift_m = 0.015;
  double turn_deg = 10.0;
  unsigned long seed = 0;
  bool quiet = false;  // no progress lines
};
int Generate(const GenerateOptions& options);

struct ObserveOptions {
  std::string scene;
  std::string out_dir;
  unsigned long seed = 0;
};
int Observe(const ObserveOptions& options);

struct DatasetOptions {
  std::string kind;
  long samples = 3000;
  std::string out;
  unsigned long seed = 0;
  int threads = 2;
  bool quiet = false;  // no progress lines
};
int Dataset(const DatasetOptions& options);

struct TrainOptions {
  std::vector<std::string> data;
  std::string out;
  int epochs = 400;
  std::string loss = "mse";
  unsigned long seed = 0;
  bool quiet = false;  // no progress lines
};
int Train(const TrainOptions& options);

struct ModelEvalOptions {
  std::string model;
  std::string data;
  bool json = false;
  bool physics = false;
  long physics_samples = 200;  // the oracle is slow: the first this many samples
  unsigned long seed = 0;      // the bootstrap intervals' resampling
};
int ModelEval(const ModelEvalOptions& options);

struct PomdpBenchOptions {
  std::string problem;  // tiger | rocksample
  int size = 7;
  int rocks = 8;
  long simulations = 0;  // per move; or
  double seconds = 0.0;  // per move
  int runs = 100;
  int threads = 1;
  double exploration = -1.0;  // negative: the problem's default
  unsigned long seed = 0;
  bool json = false;
};
int PomdpBench(const PomdpBenchOptions& options);

// The planner's options shared by plan, run, evaluate and demo.
struct PlanningOptions {
  // A model file, or "static" / "physics" for the baseline and the oracle (the ablation);
  // empty: the shipped models/default.pt.
  std::string model;
  long simulations = 1000;
  double collapse_penalty = 10.0;
  double exploration = -1.0;            // negative: ClutterConfig's default (5)
  std::vector<double> slide_lengths_m;  // empty: ClutterConfig's default (3, 6, 9 cm)
  unsigned long seed = 0;
  bool allow_unstable = false;  // run a scene that does not settle stably
  bool reuse_tree = false;      // keep the search tree from one decision to the next
  int search_threads = 1;       // root-parallel search trees, one thread each
};

struct PlanOptions {
  std::string scene;
  std::string method = "proposed";
  PlanningOptions planning;
  bool json = false;
};
int Plan(const PlanOptions& options);

struct RunOptions {
  std::string scene;
  std::string method = "proposed";
  PlanningOptions planning;
  std::string report_dir;  // writes report.html there when set
  bool json = false;
};
int Run(const RunOptions& options);

struct EvaluateOptions {
  std::vector<std::string> scenes;  // directories (every *.json) or files
  std::string methods = "proposed,single-arm,simple";
  int repeats = 1;
  std::string out_dir;
  PlanningOptions planning;
  int threads = 2;
  // Pictures in report.html: "auto" (every scene that is not a random pile), "all", "none".
  std::string pictures = "auto";
  bool quiet = false;  // no progress lines
};
int Evaluate(const EvaluateOptions& options);

struct DemoOptions {
  std::string out_dir = "demo-out";
  std::string scenes_dir;
  PlanningOptions planning;
  int threads = 2;
  bool quiet = false;  // no progress lines
};
int Demo(const DemoOptions& options);

}  // namespace clutterpick::app
