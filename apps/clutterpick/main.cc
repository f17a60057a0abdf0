// clutterpick: the command-line program. It parses flags and calls the library, nothing more.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_text.h"
#include "clutterpick/core/error.h"
#include "clutterpick/core/sha256.h"
#include "commands.h"
#include "distributed.h"
#include "paths.h"

namespace {

using clutterpick::app::kExitBadInput;
using clutterpick::app::kExitInternal;

// Every subcommand's --seed: an unsigned number, so that "-3" is refused rather than wrapped
// round to 2^64 - 3.
void AddSeedOption(CLI::App* command, unsigned long* seed, const std::string& help) {
  const CLI::Validator unsigned_number(
      [](std::string& text) {
        return text.find('-') == std::string::npos
                   ? std::string()
                   : "expected a whole number from 0 up, got " + text;
      },
      "");
  command->add_option("--seed", *seed, help)
      ->default_val(0)
      ->check(unsigned_number)
      ->option_text("N");
}

void AddQuietFlag(CLI::App* command, bool* quiet) {
  command->add_flag("--quiet", *quiet, "No progress lines on stderr");
}

// "--version": the program's version and the shipped model it plans with, by its SHA-256.
std::string VersionText() {
  const std::filesystem::path model = clutterpick::app::DefaultModelPath();
  return std::string("clutterpick ") + CLUTTERPICK_VERSION + "\nmodel " + model.string() +
         " sha256 " + clutterpick::core::Sha256HexOfFile(model) + "\ndata " +
         model.parent_path().parent_path().string();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace clutterpick;
  CLI::App app{"clutterpick: slide-support manipulation planning in clutter"};
  app.formatter(std::make_shared<app::HelpFormatter>());  // subcommands inherit it
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every subcommand");
  app.set_version_flag("--version", VersionText, "Print the version and the shipped model's hash");
  app.footer(
      "\nStart with docs/getting-started.md. Every subcommand has --help with an example.\n"
      "Exit status: 0 done, 2 a mistake in the input (one line on stderr says which), 1 an\n"
      "internal failure.");

  app::ValidateOptions validate;
  CLI::App* validate_cmd =
      app.add_subcommand("validate", "Check scene files (schema, geometry, stability)");
  validate_cmd->add_option("scenes", validate.scenes, "Scene files (clutterpick.scene/1)")
      ->required()
      ->option_text("FILE ...");
  validate_cmd->add_flag("!--no-settle", validate.settle, "Skip the settling (stability) check");
  CLI::Option* allow_unstable = validate_cmd->add_flag(
      "--allow-unstable", validate.allow_unstable,
      "Report a scene that does not settle stably as ok (unstable, allowed) instead of an error");
  validate_cmd
      ->add_flag("--strict", validate.strict,
                 "An unstable scene is an error (the default; kept for scripts)")
      ->excludes(allow_unstable);

  app::SimulateOptions simulate;
  CLI::App* simulate_cmd =
      app.add_subcommand("simulate", "Settle a scene and carry out actions in the world");
  simulate_cmd->add_option("scene", simulate.scene, "Scene file")->required()->option_text("FILE");
  simulate_cmd
      ->add_option("--do", simulate.actions,
                   "An action, repeatable: \"slide DIR DIST [HELD_ID]\" (DIR 0-15 in 22.5 degree "
                   "steps from +x, DIST in m), \"remove ID [at X Y YAW OPENING]\", \"grasp [at X "
                   "Y YAW OPENING]\" (the gripper's centre in m, closing direction in rad, "
                   "opening in m; docs/actions.md)")
      ->option_text("ACTION");
  simulate_cmd->add_flag("--json", simulate.json, "Print one JSON document");
  AddSeedOption(simulate_cmd, &simulate.seed, "Random seed");

  app::GenerateOptions generate;
  CLI::App* generate_cmd =
      app.add_subcommand("generate", "Write random stable piles or perturbations of a scene");
  generate_cmd
      ->add_option("kind", generate.kind,
                   "random | perturb | slide (the slide suite: board, edge and stack in turn) | "
                   "board | edge | stack")
      ->required()
      ->check(CLI::IsMember({"random", "perturb", "slide", "board", "edge", "stack"}));
  generate_cmd->add_option("--base", generate.base, "Scene to perturb (perturb only)")
      ->option_text("FILE");
  generate_cmd->add_option("--count", generate.count, "How many scenes")
      ->default_val(10)
      ->check(CLI::Range(1, 100000));
  generate_cmd->add_option("--out", generate.out_dir, "Output directory (created)")
      ->required()
      ->option_text("DIR");
  generate_cmd->add_option("--prefix", generate.prefix,
                           "File name prefix (default: pile or the base's name)");
  generate_cmd->add_option("--shift", generate.shift_m, "Largest shift of a box (m, perturb)")
      ->default_val(0.015)
      ->check(CLI::Range(0.0, 0.1));
  generate_cmd->add_option("--turn", generate.turn_deg, "Largest turn of a box (degrees, perturb)")
      ->default_val(10.0)
      ->check(CLI::Range(0.0, 90.0));
  AddSeedOption(generate_cmd, &generate.seed, "Random seed");
  AddQuietFlag(generate_cmd, &generate.quiet);

  app::ObserveOptions observe;
  CLI::App* observe_cmd = app.add_subcommand(
      "observe", "Settle a scene, take a camera frame and write what perception makes of it");
  observe_cmd->add_option("scene", observe.scene, "Scene file")->required()->option_text("FILE");
  observe_cmd
      ->add_option("--out", observe.out_dir,
                   "Output directory (created): depth.png, depth_preview.png, segments.png, "
                   "scene.png, observation.json, belief.json")
      ->required()
      ->option_text("DIR");
  AddSeedOption(observe_cmd, &observe.seed, "Random seed (camera noise, belief sampling)");

  app::DatasetOptions dataset;
  CLI::App* dataset_cmd = app.add_subcommand(
      "dataset", "Generate a transition dataset (HDF5); resumes an interrupted file");
  dataset_cmd
      ->add_option("--kind", dataset.kind,
                   "sim | real | slide (slide-suite piles, the target slid, a box over it held)")
      ->required()
      ->check(CLI::IsMember({"sim", "real", "slide"}));
  dataset_cmd->add_option("--samples", dataset.samples, "Rows (real: after augmentation)")
      ->default_val(3000)
      ->check(CLI::Range(1L, 10000000L));
  dataset_cmd->add_option("--out", dataset.out, "Output file (.h5; its folder is created)")
      ->required()
      ->option_text("FILE");
  AddSeedOption(dataset_cmd, &dataset.seed, "Random seed");
  dataset_cmd->add_option("--threads", dataset.threads, "Worker threads")
      ->default_val(2)
      ->check(CLI::Range(1, 64));
  AddQuietFlag(dataset_cmd, &dataset.quiet);

  app::TrainOptions train;
  CLI::App* train_cmd = app.add_subcommand("train", "Train the transition network");
  train_cmd->add_option("--data", train.data, "Dataset files (repeatable)")
      ->required()
      ->option_text("FILE ...");
  train_cmd
      ->add_option("--out", train.out,
                   "Model file to write (.pt; its folder is created); also OUT.loss.csv, "
                   "OUT.loss.png")
      ->required()
      ->option_text("FILE");
  train_cmd->add_option("--epochs", train.epochs, "Epochs")
      ->default_val(400)
      ->check(CLI::Range(1, 100000));
  AddSeedOption(train_cmd, &train.seed, "Random seed");
  train_cmd->add_option("--loss", train.loss, "Loss of the motion: mse (the paper's) | huber | l1")
      ->default_val("mse")
      ->check(CLI::IsMember({"mse", "huber", "l1"}));
  AddQuietFlag(train_cmd, &train.quiet);

  app::ModelEvalOptions model_eval;
  CLI::App* model_eval_cmd = app.add_subcommand(
      "model-eval", "Errors of the learned, static (and physics) models on a dataset");
  model_eval_cmd->add_option("--model", model_eval.model, "Model file")
      ->required()
      ->option_text("FILE");
  model_eval_cmd->add_option("--data", model_eval.data, "Dataset file")
      ->required()
      ->option_text("FILE");
  model_eval_cmd->add_flag("--json", model_eval.json, "Print one JSON document");
  model_eval_cmd->add_flag("--physics", model_eval.physics,
                           "Also run the physics oracle (slow: the first --physics-samples)");
  model_eval_cmd
      ->add_option("--physics-samples", model_eval.physics_samples,
                   "Samples for the physics oracle")
      ->default_val(200)
      ->check(CLI::Range(1L, 1000000L));
  AddSeedOption(model_eval_cmd, &model_eval.seed, "Seed of the bootstrap intervals");

  app::PomdpBenchOptions pomdp_bench;
  CLI::App* pomdp_bench_cmd = app.add_subcommand(
      "pomdp-bench", "POMCP on Tiger or RockSample(n, k): mean discounted return and speed");
  pomdp_bench_cmd->add_option("problem", pomdp_bench.problem, "tiger | rocksample")
      ->required()
      ->check(CLI::IsMember({"tiger", "rocksample"}));
  pomdp_bench_cmd->add_option("--size", pomdp_bench.size, "RockSample grid size n")
      ->default_val(7)
      ->check(CLI::Range(1, 64));
  pomdp_bench_cmd->add_option("--rocks", pomdp_bench.rocks, "RockSample rocks k")
      ->default_val(8)
      ->check(CLI::Range(0, 24));
  CLI::Option* sims =
      pomdp_bench_cmd->add_option("--sims", pomdp_bench.simulations, "Simulations per move")
          ->check(CLI::Range(1L, 1L << 30));
  CLI::Option* seconds =
      pomdp_bench_cmd
          ->add_option("--seconds", pomdp_bench.seconds, "Wall time per move (s); not reproducible")
          ->check(CLI::Range(1e-6, 3600.0));
  sims->excludes(seconds);
  pomdp_bench_cmd->add_option("--runs", pomdp_bench.runs, "Episodes")
      ->default_val(100)
      ->check(CLI::Range(1, 1000000));
  pomdp_bench_cmd->add_option("--threads", pomdp_bench.threads, "Trees searched in parallel")
      ->default_val(1)
      ->check(CLI::Range(1, 64));
  pomdp_bench_cmd
      ->add_option("--exploration", pomdp_bench.exploration,
                   "UCT constant c (default: the problem's, docs/pomdp.md)")
      ->check(CLI::Range(0.0, 1e9));
  AddSeedOption(pomdp_bench_cmd, &pomdp_bench.seed, "Random seed");
  pomdp_bench_cmd->add_flag("--json", pomdp_bench.json, "Print one JSON document");

  // The planner's flags, shared by plan, run, evaluate and demo.
  auto add_planning = [](CLI::App* cmd, app::PlanningOptions& planning) {
    cmd->add_option("--model", planning.model,
                    "Transition model: a model file, \"static\" or \"physics\" (default: the "
                    "shipped models/default.pt)")
        ->option_text("FILE|static|physics");
    cmd->add_option("--sims", planning.simulations, "POMCP simulations per decision")
        ->default_val(1000)
        ->check(CLI::Range(1L, 100000000L));
    cmd->add_option("--slide-lengths", planning.slide_lengths_m,
                    "Slide lengths the planner offers, in metres (default 0.03 0.06 0.09, "
                    "single-arm 0.03; "
                    "--slide-lengths 0.03 for the paper's alone; a length above 0.03 is "
                    "predicted by the network in 3 cm steps)")
        ->check(CLI::Range(0.005, 0.2))
        ->option_text("M ...");
    cmd->add_option("--collapse-penalty", planning.collapse_penalty,
                    "Penalty of a predicted collapse (0: the paper's rewards)")
        ->default_val(10.0)
        ->check(CLI::Range(0.0, 1000.0));
    cmd->add_option("--exploration", planning.exploration,
                    "UCT's exploration constant c (default 5, not the reward range: "
                    "docs/decisions.md)")
        ->check(CLI::Range(0.0, 1000.0));
    AddSeedOption(cmd, &planning.seed, "Random seed");
    cmd->add_flag("--allow-unstable", planning.allow_unstable,
                  "Run a scene that does not settle stably (refused otherwise, as validate "
                  "refuses it); the output says it was unstable");
    cmd->add_flag("--reuse-tree", planning.reuse_tree,
                  "Keep the search tree from one decision to the next: the subtree below the "
                  "action taken and the observation seen is searched on");
    cmd->add_option("--search-threads", planning.search_threads,
                    "Search trees per decision, each on a thread of its own, the simulations "
                    "shared between them (root parallelism)")
        ->default_val(1)
        ->check(CLI::Range(1, 64));
  };
  const auto methods = CLI::IsMember({"proposed", "single-arm", "simple", "simple-target"});

  app::PlanOptions plan;
  CLI::App* plan_cmd = app.add_subcommand(
      "plan", "Observe a scene and choose one action: the root's action values and visits");
  plan_cmd->add_option("scene", plan.scene, "Scene file")->required()->option_text("FILE");
  plan_cmd->add_option("--method", plan.method, "proposed | single-arm | simple | simple-target")
      ->option_text("METHOD")
      ->default_val("proposed")
      ->check(methods);
  add_planning(plan_cmd, plan.planning);
  plan_cmd->add_flag("--json", plan.json, "Print one JSON document");

  app::RunOptions run;
  CLI::App* run_cmd = app.add_subcommand(
      "run", "One closed-loop episode: observe, update the belief, plan, act, until done");
  run_cmd->add_option("scene", run.scene, "Scene file")->required()->option_text("FILE");
  run_cmd->add_option("--method", run.method, "proposed | single-arm | simple | simple-target")
      ->option_text("METHOD")
      ->default_val("proposed")
      ->check(methods);
  add_planning(run_cmd, run.planning);
  run_cmd
      ->add_option("--report", run.report_dir,
                   "Write report.html, results.json and the tables in this directory (created)")
      ->option_text("DIR");
  run_cmd->add_flag("--json", run.json,
                    "Print one JSON document; each step's \"do\" replays it with simulate --do");

  app::EvaluateOptions evaluate;
  CLI::App* evaluate_cmd = app.add_subcommand(
      "evaluate", "Many scenes x methods x repeats on both cores: results, tables, report");
  evaluate_cmd
      ->add_option("--scenes", evaluate.scenes,
                   "Scene directories (every *.json) or files; a directory names its scene set "
                   "in the tables unless the scenes are the shipped ones")
      ->required()
      ->option_text("PATH ...");
  evaluate_cmd
      ->add_option("--methods", evaluate.methods,
                   "Comma-separated: proposed, single-arm, simple, simple-target")
      ->option_text("LIST")
      ->default_val("proposed,single-arm,simple,simple-target");
  evaluate_cmd->add_option("--repeats", evaluate.repeats, "Episodes per scene and method")
      ->default_val(1)
      ->check(CLI::Range(1, 10000));
  evaluate_cmd->add_option("--out", evaluate.out_dir, "Output directory (created)")
      ->required()
      ->option_text("DIR");
  evaluate_cmd->add_option("--threads", evaluate.threads, "Episodes run side by side")
      ->default_val(2)
      ->check(CLI::Range(1, 64));
  evaluate_cmd
      ->add_option("--pictures", evaluate.pictures,
                   "Pictures of each step in report.html: auto (every scene but random piles, "
                   "whose hundreds of episodes would make the page heavy) | all | none")
      ->default_val("auto")
      ->check(CLI::IsMember({"auto", "all", "none"}));
  add_planning(evaluate_cmd, evaluate.planning);
  AddQuietFlag(evaluate_cmd, &evaluate.quiet);

  app::DemoOptions demo;
  CLI::App* demo_cmd = app.add_subcommand(
      "demo",
      "The main job: every method on the shipped patterns, Scenes A and B and the slide suite");
  demo_cmd->add_option("--out", demo.out_dir, "Output directory (created)")
      ->default_val("demo-out")
      ->option_text("DIR");
  demo_cmd
      ->add_option("--scenes", demo.scenes_dir,
                   "Scene directory with pattern*, sceneA*, sceneB* and slide* files (default: "
                   "the shipped scenes)")
      ->option_text("DIR");
  demo_cmd->add_option("--threads", demo.threads, "Episodes run side by side")
      ->default_val(2)
      ->check(CLI::Range(1, 64));
  add_planning(demo_cmd, demo.planning);
  AddQuietFlag(demo_cmd, &demo.quiet);

  // One example each, runnable from the repository's root.
  validate_cmd->footer(
      "\nExample:\n  clutterpick validate scenes/pattern01.json scenes/sceneA_001.json");
  simulate_cmd->footer(
      "\nExample:\n  clutterpick simulate scenes/pattern01.json --do \"slide 4 0.03 b1\" --do "
      "grasp");
  generate_cmd->footer(
      "\nExamples:\n  clutterpick generate random --count 20 --seed 1 --out my-piles\n"
      "  clutterpick generate perturb --base scenes/pattern01.json --count 5 --out my-patterns");
  observe_cmd->footer("\nExample:\n  clutterpick observe scenes/pattern01.json --out seen");
  dataset_cmd->footer(
      "\nExample:\n  clutterpick dataset --kind sim --samples 200 --out data/sim200.h5");
  train_cmd->footer(
      "\nExample:\n  clutterpick train --data data/sim200.h5 --epochs 50 --out models/mine.pt");
  model_eval_cmd->footer(
      "\nExample:\n  clutterpick model-eval --model models/mine.pt --data data/sim200.h5");
  pomdp_bench_cmd->footer(
      "\nExample:\n  clutterpick pomdp-bench rocksample --size 7 --rocks 8 --sims 1000 --runs 20");
  plan_cmd->footer("\nExample:\n  clutterpick plan scenes/pattern01.json --sims 300");
  run_cmd->footer(
      "\nExample:\n  clutterpick run scenes/pattern01.json --report my-run   (then open "
      "my-run/report.html)");
  evaluate_cmd->footer(
      "\nExample:\n  clutterpick evaluate --scenes my-piles --methods proposed,simple --out "
      "my-study");
  demo_cmd->footer("\nExample:\n  clutterpick demo --out demo-out");

  try {
    const std::vector<std::string> words(argv + 1, argv + argc);
    if (const std::optional<std::string> unknown = app::UnknownWord(app, words)) {
      std::fprintf(stderr, "clutterpick: %s\n", unknown->c_str());
      return kExitBadInput;
    }
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "clutterpick: %s (see --help)\n", e.what());
    return kExitBadInput;
  } catch (const core::InputError& e) {  // from --version: no shipped model found
    std::fprintf(stderr, "clutterpick: %s\n", e.what());
    return kExitBadInput;
  }

  // Under mpirun every rank parses the same flags; the studies and datasets share their work,
  // every other command would only repeat itself.
  const app::Ranks& ranks = app::Ranks::Get();
  auto fail = [&](int code, const std::string& line, bool every_rank) {
    if (ranks.root() || every_rank) std::fprintf(stderr, "clutterpick: %s\n", line.c_str());
    if (ranks.size() > 1) {
      std::fflush(stderr);
      ranks.Abort(code);
    }
    return code;
  };
  try {
    if (ranks.size() > 1 && !*evaluate_cmd && !*demo_cmd && !*dataset_cmd) {
      throw core::InputError("mpirun", "",
                             "only evaluate, demo and dataset run on several processes");
    }
    if (*validate_cmd) return app::Validate(validate);
    if (*simulate_cmd) return app::Simulate(simulate);
    if (*generate_cmd) return app::Generate(generate);
    if (*observe_cmd) return app::Observe(observe);
    if (*dataset_cmd) return app::Dataset(dataset);
    if (*train_cmd) return app::Train(train);
    if (*model_eval_cmd) return app::ModelEval(model_eval);
    if (*pomdp_bench_cmd) return app::PomdpBench(pomdp_bench);
    if (*plan_cmd) return app::Plan(plan);
    if (*run_cmd) return app::Run(run);
    if (*evaluate_cmd) return app::Evaluate(evaluate);
    if (*demo_cmd) return app::Demo(demo);
  } catch (const core::InputError& e) {
    return fail(kExitBadInput, e.what(), false);  // every rank met the same input
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that cannot be made or written (permissions, a file in the way).
    return fail(kExitBadInput, e.path1().string() + ": " + e.code().message(), false);
  } catch (const std::exception& e) {
    return fail(kExitInternal, std::string("internal error: ") + e.what(), true);
  }
  return kExitInternal;
}
