#pragma once

#include <string>
#include <vector>

#include "planning_commands.h"

// The studies: evaluate and demo (many episodes, tables and a report), and pomdp-bench
// (the search engine on Tiger and RockSample).
// Each parses nothing itself (main.cc owns the flags) and returns the process exit code
// (command_support.h).
namespace clutterpick::app {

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

}  // namespace clutterpick::app
