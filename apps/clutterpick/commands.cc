#include "commands.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "clutterpick/cell/scripted_action.h"
#include "clutterpick/core/action.h"
#include "clutterpick/core/error.h"
#include "clutterpick/core/files.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/eval/data_generation.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/eval/episode_record.h"
#include "clutterpick/eval/plots.h"
#include "clutterpick/eval/report.h"
#include "clutterpick/eval/scene_generator.h"
#include "clutterpick/eval/slide_scenes.h"
#include "clutterpick/eval/study.h"
#include "clutterpick/eval/top_down_picture.h"
#include "clutterpick/eval/world_json.h"
#include "clutterpick/model/dataset.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/model/model_eval.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/perception.h"
#include "clutterpick/perception/perception_io.h"
#include "clutterpick/physics/physics_model.h"
#include "clutterpick/pomdp/episode.h"
#include "clutterpick/pomdp/rocksample.h"
#include "clutterpick/pomdp/tiger.h"
#include "clutterpick/world/world.h"
#include "distributed.h"
#include "paths.h"
#include "progress.h"
#include "studies.h"

namespace clutterpick::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

double Round(double x, int decimals) { return eval::RoundDecimals(x, decimals); }

void WarnUnstable(const std::string& source, const world::SettleReport& report,
                  const std::vector<std::string>& ids) {
  const std::string problem = world::DescribeInstability(report, ids);
  if (!problem.empty()) {
    std::fprintf(stderr, "clutterpick: warning: %s: %s\n", source.c_str(), problem.c_str());
  }
}

std::vector<fs::path> SceneFiles(const fs::path& dir, const std::string& prefix) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) throw core::InputError(dir.string(), "", "not a directory");
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".json" && name.rfind(prefix, 0) == 0)
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// An output directory a user named (made later, when there is something to write): refused
// at once when a file is in its way, before any work is done.
void CheckOutputDirectory(const std::string& dir, const std::string& flag) {
  if (fs::exists(dir) && !fs::is_directory(dir)) {
    throw core::InputError(flag, dir, "a file of that name is in the way of the output directory");
  }
}

// An output file a user named: refused when it names a directory; its folder is made.
void PrepareOutputFile(const std::string& file, const std::string& flag) {
  if (fs::is_directory(file)) {
    throw core::InputError(flag, file, "is a directory; give a file name");
  }
  const fs::path parent = fs::path(file).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
}

class Stopwatch {
 public:
  double Lap() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

int Validate(const ValidateOptions& options) {
  // Every file is checked, a bad one reported on its line; the exit status says if any was bad.
  int bad = 0;
  for (const std::string& file : options.scenes) {
    try {
      const core::Scene scene = core::LoadScene(file);
      const std::string verdict =
          eval::StabilityVerdict(scene, file, options.settle, options.allow_unstable);
      std::printf("%s: %s: %zu boxes, target \"%s\"\n", file.c_str(), verdict.c_str(),
                  scene.objects.size(), scene.target.c_str());
    } catch (const core::InputError& e) {
      std::fflush(stdout);
      std::fprintf(stderr, "clutterpick: %s\n", e.what());
      ++bad;
    }
  }
  return bad == 0 ? 0 : kExitBadInput;
}

int Simulate(const SimulateOptions& options) {
  const core::Scene scene = core::LoadScene(options.scene);
  world::World world(scene);
  // Parse every action before anything runs, so bad input costs no simulation and prints nothing.
  std::vector<cell::ScriptedAction> actions;
  for (const std::string& text : options.actions)
    actions.push_back(cell::ParseScriptedAction(text, world.ids(), "--do"));

  const world::SettleReport settle = world.Settle();
  WarnUnstable(options.scene, settle, world.ids());
  ordered_json document;
  document["scene"] = scene.name;
  document["stable"] = settle.stable;
  ordered_json settled = ordered_json::array();
  for (size_t i = 0; i < world.ids().size(); ++i) {
    settled.push_back(
        eval::ObjectPoseJson(world.ids()[i], world.Report(static_cast<int>(i)), false));
  }
  document["settled"] = settled;
  document["steps"] = ordered_json::array();
  std::string text;
  for (size_t k = 0; k < actions.size(); ++k) {
    const world::ActionResult result = world.Execute(actions[k].action, actions[k].pose);
    document["steps"].push_back(eval::ActionResultJson(options.actions[k], result, world.ids()));
    if (!options.json) {
      text += fmt::format("{}: {}{}, moving amount {:.1f} mm{}\n", options.actions[k],
                          result.ok ? "ok" : "not done: " + result.reason,
                          result.fault ? " (fault: " + *result.fault + ")" : "",
                          result.moving_amount_m * 1e3, result.collapse ? ", COLLAPSE" : "");
    }
    if (result.fault) break;
  }
  if (options.json) {
    std::cout << document.dump(2) << "\n";
  } else {
    std::cout << fmt::format("{}: settled ({}), {} boxes\n", scene.name,
                             settle.stable ? "stable" : "UNSTABLE", world.ids().size())
              << text;
  }
  return 0;
}

int Generate(const GenerateOptions& options) {
  core::Rng rng(options.seed);
  const fs::path out(options.out_dir);
  CheckOutputDirectory(options.out_dir, "--out");
  std::optional<core::Scene> base;
  if (options.kind == "perturb") {
    if (options.base.empty()) throw core::InputError("--base", "", "perturb needs a base scene");
    base = core::LoadScene(options.base);
  } else if (!options.base.empty()) {
    throw core::InputError("--base", options.base,
                           "only \"generate perturb\" takes a base scene; " + options.kind +
                               " piles are made from nothing");
  }
  const GenerateOptions defaults;
  if (!base && (options.shift_m != defaults.shift_m || options.turn_deg != defaults.turn_deg)) {
    throw core::InputError(options.shift_m != defaults.shift_m ? "--shift" : "--turn", "",
                           "only \"generate perturb\" moves the boxes of a base scene");
  }
  // The slide suite's families: one, or all three in turn.
  std::vector<eval::SlideFamily> families;
  for (const eval::SlideFamily family : eval::kSlideFamilies) {
    if (options.kind == "slide" || options.kind == eval::SlideFamilyName(family))
      families.push_back(family);
  }
  const std::string prefix = !options.prefix.empty() ? options.prefix
                             : base                  ? base->name
                             : families.empty()      ? "pile"
                                                     : "slide";
  // Generate everything first: a failure leaves no partial output.
  std::vector<core::Scene> scenes;
  Progress progress("generate", "scenes", options.count, options.quiet);
  for (int k = 0; k < options.count; ++k) {
    core::Rng scene_rng = rng.Fork(static_cast<uint64_t>(k));
    std::string name = fmt::format("{}_{:03d}", prefix, k + 1);
    if (!families.empty()) {
      const eval::SlideFamily family = families[k % families.size()];
      name = fmt::format("{}_{}_{:03d}", prefix, eval::SlideFamilyName(family),
                         k / families.size() + 1);
    }
    if (base) {
      scenes.push_back(eval::PerturbScene(*base, options.shift_m, options.turn_deg * M_PI / 180.0,
                                          scene_rng, name));
    } else if (!families.empty()) {
      scenes.push_back(
          eval::SlidePile(families[k % families.size()], eval::PileConfig{}, scene_rng, name));
    } else {
      scenes.push_back(eval::RandomPile(eval::PileConfig{}, scene_rng, name));
    }
    progress.Update(k + 1, name);
  }
  fs::create_directories(out);
  for (const core::Scene& scene : scenes) {
    const fs::path file = out / (scene.name + ".json");
    core::SaveScene(scene, file);
    std::printf("%s\n", file.c_str());
  }
  return 0;
}

}  // namespace clutterpick::app

namespace clutterpick::app {

int Observe(const ObserveOptions& options) {
  CheckOutputDirectory(options.out_dir, "--out");
  const core::Scene scene = core::LoadScene(options.scene);  // bad input: nothing written
  world::World world(scene);
  const world::SettleReport settle = world.Settle();
  WarnUnstable(options.scene, settle, world.ids());
  if (settle.fault) throw std::runtime_error(world::DescribeInstability(settle, world.ids()));

  Stopwatch clock;
  const core::Rng rng(options.seed);
  core::Rng camera_rng = rng.Fork(0);  // the frame plan and run see first with this seed
  const cell::RgbdImage image = world.Render(camera_rng);
  const double render_ms = clock.Lap();
  const perception::DepthView view(image, world.config().cell.camera.noise_sigma_at_1m_m);
  // The robot knows the target's size, as it knows its printed colour: nothing else of the
  // scene reaches perception.
  const core::Vec3 target_size = world.TrueState().target().size;
  const perception::Perception seen = perception::Perceive(view, target_size);
  const double perceive_ms = clock.Lap();
  core::Rng belief_rng = rng.Fork(2);
  const perception::Belief belief = perception::PriorBelief(seen, belief_rng);
  const double belief_ms = clock.Lap();

  const fs::path out(options.out_dir);
  fs::create_directories(out);
  perception::WriteDepthPng(image, out / "depth.png");
  core::WriteTextAtomically(out / "depth_preview.png", eval::DepthPreviewPngBytes(image, 1));
  perception::WriteSegmentsPng(seen.segmentation, image.width(), image.height(),
                               out / "segments.png");
  eval::TopDownPicture picture = eval::PictureOfState(world.TrueState(), world.ids(), scene.table);
  for (const perception::RegionBox& box : seen.boxes) picture.outlines.push_back(box.rect);
  const core::Observation& o = seen.observation;
  picture.caption = fmt::format(
      "{}: {} boxes seen (dashed), target occlusion {:.2f}, "
      "graspability {:.2f}",
      scene.name, o.boxes.size(), o.target_occlusion, o.target_graspability);
  eval::WriteTopDownPng(picture, out / "scene.png");
  core::WriteTextAtomically(out / "observation.json",
                            perception::ObservationToJson(o, world.ids()).dump(2) + "\n");
  core::WriteTextAtomically(out / "belief.json",
                            perception::BeliefToJson(belief, world.ids()).dump(1) + "\n");

  std::cout << fmt::format(
      "{}: {} boxes seen; target {}, occlusion {:.3f} (exact {:.3f}), graspability {:.2f}\n"
      "belief: {} particles from {:.0f} combinations ({} target poses)\n"
      "time: render {:.0f} ms, perception {:.0f} ms, belief {:.0f} ms\n"
      "wrote {}\n",
      scene.name, o.boxes.size(), o.target >= 0 ? "visible" : "not visible", o.target_occlusion,
      core::OcclusionRatio(world.TrueState()), o.target_graspability, belief.particles.size(),
      belief.combinations, seen.target_poses.size(), render_ms, perceive_ms, belief_ms,
      out.string());
  return 0;
}

}  // namespace clutterpick::app

namespace clutterpick::app {

namespace {

// Piles [first, first + count) made by rank `rank` of `ranks`: its share of a block, in order.
std::pair<long, int> ShareOfBlock(long first, int count, int per_rank, int rank) {
  const int begin = std::min(count, rank * per_rank);
  const int end = std::min(count, begin + per_rank);
  return {first + begin, end - begin};
}

std::vector<uint8_t> PackPiles(const std::vector<std::optional<model::Sample>>& piles) {
  ordered_json packed = ordered_json::array();
  for (const std::optional<model::Sample>& pile : piles) {
    packed.push_back(pile ? ordered_json::binary(eval::SampleToBytes(*pile)) : ordered_json());
  }
  return ordered_json::to_cbor(packed);
}

void UnpackPiles(const std::vector<uint8_t>& bytes,
                 std::vector<std::optional<model::Sample>>* out) {
  for (const auto& pile : ordered_json::from_cbor(bytes)) {
    out->push_back(pile.is_null() ? std::nullopt
                                  : std::optional(eval::SampleFromBytes(pile.get_binary())));
  }
}

}  // namespace

int Dataset(const DatasetOptions& options) {
  eval::GenerationConfig config;
  config.kind = options.kind;
  config.samples = options.samples;
  config.seed = options.seed;
  config.threads = options.threads;
  const Ranks& ranks = Ranks::Get();
  // Four piles a thread in each block: a block waits for its slowest pile.
  const int per_rank = 4 * std::max(1, options.threads);
  if (!ranks.root()) {
    // A worker: make this rank's share of each block rank 0 announces, until it says stop.
    for (;;) {
      const ordered_json order = ordered_json::from_cbor(ranks.BroadcastFromRoot({}));
      const int count = order[1].get<int>();
      if (count == 0) return 0;
      const auto [first, share] = ShareOfBlock(order[0].get<long>(), count, per_rank, ranks.rank());
      ranks.GatherToRoot(PackPiles(share > 0 ? eval::MakePiles(config, first, share)
                                             : std::vector<std::optional<model::Sample>>{}));
    }
  }
  PrepareOutputFile(options.out, "--out");
  Stopwatch clock;
  {
    Progress progress("dataset " + options.out, "samples", options.samples, options.quiet);
    eval::PileBlockMaker make_block;
    if (ranks.size() > 1) {
      make_block = [&](long first, int count) {
        ranks.BroadcastFromRoot(ordered_json::to_cbor(ordered_json::array({first, count})));
        const auto [mine, share] = ShareOfBlock(first, count, per_rank, 0);
        std::vector<std::optional<model::Sample>> block = eval::MakePiles(config, mine, share);
        const std::vector<std::vector<uint8_t>> parts = ranks.GatherToRoot(PackPiles({}));
        for (size_t r = 1; r < parts.size(); ++r) UnpackPiles(parts[r], &block);
        return block;
      };
    }
    eval::GenerateDataset(
        config, options.out, [&](long rows, long /*total*/) { progress.Update(rows); },
        ranks.size() * per_rank, make_block);
    if (ranks.size() > 1) {
      ranks.BroadcastFromRoot(ordered_json::to_cbor(ordered_json::array({0, 0})));
    }
  }
  const double seconds = clock.Lap() / 1e3;
  std::printf("%s: %ld %s samples (seed %lu) in %.1f s%s\n", options.out.c_str(), options.samples,
              options.kind.c_str(), options.seed, seconds,
              ranks.size() > 1 ? fmt::format(" on {} ranks", ranks.size()).c_str() : "");
  return 0;
}

int Train(const TrainOptions& options) {
  std::vector<model::Sample> samples;
  for (const std::string& file : options.data) {
    model::Dataset data = model::LoadDataset(file);
    samples.insert(samples.end(), data.samples.begin(), data.samples.end());
  }
  model::TrainConfig config;
  config.epochs = options.epochs;
  config.seed = options.seed;
  config.loss = options.loss;
  std::vector<model::EpochLoss> history;
  PrepareOutputFile(options.out, "--out");
  Stopwatch clock;
  std::optional<model::MlpModel> trained;
  {
    Progress progress("train " + options.out, "epochs", config.epochs, options.quiet);
    trained = model::MlpModel::Train(samples, config, &history, [&](const model::EpochLoss& e) {
      progress.Update(e.epoch,
                      fmt::format("loss train {:.4f}, validation {:.4f}", e.train, e.validation));
    });
  }
  const double seconds = clock.Lap() / 1e3;
  const fs::path out(options.out);
  trained->Save(out);
  std::string csv = "epoch,train_loss,validation_loss\n";
  std::vector<double> epochs, train_loss, validation_loss;
  for (const model::EpochLoss& e : history) {
    csv += fmt::format("{},{:.6g},{:.6g}\n", e.epoch, e.train, e.validation);
    epochs.push_back(e.epoch);
    train_loss.push_back(e.train);
    validation_loss.push_back(e.validation);
  }
  core::WriteTextAtomically(out.string() + ".loss.csv", csv);
  // The epoch whose weights the model keeps: the lowest validation loss (the last without one).
  model::EpochLoss kept = history.empty() ? model::EpochLoss{} : history.back();
  for (const model::EpochLoss& e : history) {
    if (e.validation < kept.validation) kept = e;
  }
  eval::WriteLinePlot(
      epochs, {{"train", train_loss}, {"validation", validation_loss}},
      fmt::format("{} loss on normalised outputs, {} samples", config.loss, samples.size()),
      "epoch", out.string() + ".loss.png");
  std::printf(
      "%s: %zu samples, %d epochs in %.1f s; kept epoch %d: loss train %.4f, validation %.4f; "
      "translation noise sigma %.2f mm (target), %.2f mm (others)\n",
      out.c_str(), samples.size(), config.epochs, seconds, kept.epoch, kept.train, kept.validation,
      1e3 * trained->target_sigma_m(), 1e3 * trained->others_sigma_m());
  return 0;
}

namespace {

template <typename State>
int RunPomdpBench(const pomdp::Problem<State>& problem, const std::string& name,
                  const PomdpBenchOptions& options) {
  pomdp::PomcpConfig config;
  if (options.exploration >= 0.0) config.exploration = options.exploration;
  const pomdp::Budget budget{options.simulations, options.seconds};  // PomdpBench checked it
  std::vector<double> discounted, undiscounted;
  long simulations = 0, moves = 0;
  double seconds = 0.0;
  for (int run = 0; run < options.runs; ++run) {
    config.seed = options.seed + static_cast<uint64_t>(run);
    const pomdp::EpisodeResult e =
        pomdp::RunEpisode(problem, config, budget, options.threads,
                          core::Rng(options.seed ^ 0x9e3779b97f4a7c15ULL).Fork(run).NextU64(), 100);
    discounted.push_back(e.discounted_return);
    undiscounted.push_back(e.undiscounted_return);
    simulations += e.simulations;
    seconds += e.search_seconds;
    moves += e.steps;
  }
  const pomdp::Summary d = pomdp::Summarise(discounted);
  const pomdp::Summary u = pomdp::Summarise(undiscounted);
  ordered_json j;
  j["problem"] = name;
  j["runs"] = options.runs;
  j["threads"] = options.threads;
  j["exploration"] = config.exploration ? *config.exploration : problem.RewardRange();
  j["mean_discounted_return"] = Round(d.mean, 3);
  j["stderr"] = Round(d.standard_error, 3);
  j["mean_undiscounted_return"] = Round(u.mean, 3);
  j["sims_per_move"] = Round(static_cast<double>(simulations) / std::max(1L, moves), 1);
  j["seconds_per_move"] = Round(seconds / std::max(1L, moves), 6);
  j["sims_per_second"] = Round(simulations / std::max(seconds, 1e-9), 0);
  if (options.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf(
        "%s: %d runs, discounted return %.2f +- %.2f (undiscounted %.2f), %.0f "
        "simulations per move, %.4f s per move, %.0f simulations/s on %d thread(s)\n",
        name.c_str(), options.runs, d.mean, d.standard_error, u.mean,
        j["sims_per_move"].get<double>(), j["seconds_per_move"].get<double>(),
        j["sims_per_second"].get<double>(), options.threads);
  }
  return 0;
}

}  // namespace

int PomdpBench(const PomdpBenchOptions& options) {
  if (options.simulations <= 0 && options.seconds <= 0.0) {
    throw core::InputError("--sims/--seconds", "",
                           "give a budget per move: --sims N or --seconds S");
  }
  if (options.problem == "tiger") return RunPomdpBench(pomdp::Tiger(), "tiger", options);
  const pomdp::RockSample problem(options.size, options.rocks);
  return RunPomdpBench(problem, fmt::format("rocksample({},{})", options.size, options.rocks),
                       options);
}

int ModelEval(const ModelEvalOptions& options) {
  const world::WorldConfig world;  // the world the samples were simulated in
  const model::MlpModel mlp = model::MlpModel::Load(options.model, world.cell);
  const model::Dataset data = model::LoadDataset(options.data);
  auto errors_json = [](const model::ModelErrors& e) {
    ordered_json j;
    j["pos_mae_mm"] = Round(e.pos_mae_mm, 3);
    j["others_pos_mae_mm"] = Round(e.others_pos_mae_mm, 3);
    j["target_pos_mae_mm"] = Round(e.target_pos_mae_mm, 3);
    j["yaw_mae_deg"] = Round(e.yaw_mae_deg, 3);
    j["others_pos_median_mm"] = Round(e.others_pos_median_mm, 3);
    j["others_far_share"] = Round(e.others_far_share, 4);
    j["held_pos_mae_mm"] = Round(e.held_pos_mae_mm, 3);
    j["held_boxes"] = e.held_boxes;
    return j;
  };
  // The others' error of a model over the static model's on the same samples, with its 95%
  // bootstrap interval over samples.
  auto ratio_json = [&](const model::ModelErrors& e, const model::ModelErrors& baseline) {
    const model::RatioInterval r = model::BootstrapRatio(
        e.others_error_sums_mm, baseline.others_error_sums_mm, 0.95, 2000, options.seed);
    ordered_json j;
    j["ratio"] = Round(r.ratio, 4);
    j["ci95"] = {Round(r.low, 4), Round(r.high, 4)};
    return j;
  };
  const model::ModelErrors mlp_errors = model::EvaluateModel(mlp, data.samples);
  const model::ModelErrors static_errors = model::EvaluateModel(model::StaticModel(), data.samples);
  ordered_json document;
  document["samples"] = data.samples.size();
  document["mlp"] = errors_json(mlp_errors);
  document["static"] = errors_json(static_errors);
  document["others_to_static"]["mlp"] = ratio_json(mlp_errors, static_errors);
  if (options.physics) {
    const std::vector<model::Sample> subset(
        data.samples.begin(),
        data.samples.begin() +
            std::min<long>(options.physics_samples, static_cast<long>(data.samples.size())));
    const model::ModelErrors physics =
        model::EvaluateModel(physics::PhysicsModel(world), subset, 16);
    // The learned and static models on the same subset, for a like-for-like comparison (the
    // whole set's figures when the subset is all of it).
    const bool whole = subset.size() == data.samples.size();
    const model::ModelErrors static_subset =
        whole ? static_errors : model::EvaluateModel(model::StaticModel(), subset);
    const model::ModelErrors mlp_subset = whole ? mlp_errors : model::EvaluateModel(mlp, subset);
    document["physics"] = errors_json(physics);
    document["physics"]["samples"] = subset.size();
    document["mlp_on_physics_samples"] = errors_json(mlp_subset);
    document["others_to_static"]["physics"] = ratio_json(physics, static_subset);
    document["others_to_static"]["mlp_on_physics_samples"] = ratio_json(mlp_subset, static_subset);
  }
  if (options.json) {
    std::cout << document.dump(2) << "\n";
  } else {
    for (const auto& [name, e] : document.items()) {
      if (!e.is_object() || name == "others_to_static") continue;
      std::printf("%-24s pos %.2f mm, others %.2f mm, target %.2f mm, yaw %.2f deg\n", name.c_str(),
                  e["pos_mae_mm"].get<double>(), e["others_pos_mae_mm"].get<double>(),
                  e["target_pos_mae_mm"].get<double>(), e["yaw_mae_deg"].get<double>());
    }
    for (const auto& [name, r] : document["others_to_static"].items()) {
      if (!r["ratio"].is_number()) {  // the static model has no error on the others
        std::printf("%-24s others' error: no ratio (the static model's is 0)\n", name.c_str());
        continue;
      }
      std::printf("%-24s others' error %.3f x static's (95%% interval %.3f-%.3f)\n", name.c_str(),
                  r["ratio"].get<double>(), r["ci95"][0].get<double>(), r["ci95"][1].get<double>());
    }
  }
  return 0;
}

}  // namespace clutterpick::app

namespace clutterpick::app {

namespace {

// The planner's transition model: a model file, or the static baseline, or the physics oracle.
std::unique_ptr<model::TransitionModel> LoadPlannerModel(const std::string& spec) {
  // The shipped network's place is looked up only when it is the one asked for.
  // A network is checked against the hands of the world episodes run in (eval's default).
  return physics::LoadTransitionModel(spec, spec.empty() ? DefaultModelPath() : fs::path(),
                                      world::WorldConfig{});
}

struct SceneInput {
  fs::path file;
  std::string set_name;  // the folder it came from, else its file's name: the table it is in
};

// The name a folder goes by ("my-piles" for "data/my-piles/").
std::string FolderName(const fs::path& dir) {
  const fs::path absolute = fs::weakly_canonical(fs::absolute(dir));
  return absolute.filename().string();
}

// Scene files: each directory's *.json (sorted), each file as given.
std::vector<SceneInput> CollectScenes(const std::vector<std::string>& inputs) {
  std::vector<SceneInput> files;
  for (const std::string& input : inputs) {
    if (fs::is_directory(input)) {
      const std::vector<fs::path> found = SceneFiles(input, "");
      if (found.empty()) throw core::InputError(input, "", "no *.json scenes in this directory");
      for (const fs::path& file : found) files.push_back({file, FolderName(input)});
    } else if (fs::exists(input)) {
      files.push_back({input, fs::path(input).stem().string()});
    } else {
      throw core::InputError(input, "", "no such scene file or directory");
    }
  }
  return files;
}

std::vector<std::string> SplitMethods(const std::string& text) {
  std::vector<std::string> methods;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string name = text.substr(start, comma - start);
    planner::ParseMethod(name, "--methods");  // throws on a bad name
    methods.push_back(name);
    start = comma + 1;
  }
  return methods;
}

}  // namespace

int Plan(const PlanOptions& options) {
  const core::Scene scene = core::LoadScene(options.scene);
  const std::unique_ptr<model::TransitionModel> model = LoadPlannerModel(options.planning.model);
  eval::EpisodeConfig config = EpisodeConfigFor(options.method, options.planning, "--method");
  config.max_actions = 1;
  config.grasp_on_last_action = false;
  config.decide_only = true;  // the agent's first decision, not carried out
  const eval::EpisodeResult episode = eval::RunSceneEpisode(options.scene, scene, *model, config);
  ordered_json out;
  out["scene"] = scene.name;
  out["method"] = planner::MethodName(config.agent.method);
  out["model"] = model->name();
  out["stable"] = episode.stable;
  if (!episode.stable) out["instability"] = episode.instability;
  if (episode.steps.empty()) {
    out["action"] = nullptr;
    out["failure"] = episode.failure;  // nothing to act on, e.g. target_not_seen
  } else {
    const eval::EpisodeStep& step = episode.steps.front();
    out["action"] = step.action;
    out["do"] = step.replay;
    out["value"] = Round(step.value, 3);
    out["simulations"] = step.simulations;
    out["model_calls"] = step.model_calls;
    out["plan_ms"] = Round(step.plan_ms, 1);
    out["belief_particles"] = step.belief_particles;
    out["occlusion"] = Round(step.occlusion, 3);
    out["graspability"] = Round(step.graspability, 3);
    ordered_json root = ordered_json::array();
    for (const planner::RootAction& a : step.root) {
      root.push_back({{"action", core::FormatAction(a.action, episode.ids)},
                      {"visits", a.visits},
                      {"value", Round(a.value, 3)}});
    }
    out["root"] = root;
  }
  if (options.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    if (!episode.stable) {
      std::cout << fmt::format("{}: allowed to plan unstable: {}\n", scene.name,
                               episode.instability);
    }
    if (episode.steps.empty()) {
      std::cout << fmt::format("{}: no action ({})\n", scene.name, episode.failure);
    } else {
      std::cout << fmt::format("{}: {} (value {})\n", scene.name, out["action"].dump(),
                               out.value("value", 0.0));
    }
  }
  return 0;
}

int Run(const RunOptions& options) {
  if (!options.report_dir.empty()) CheckOutputDirectory(options.report_dir, "--report");
  const core::Scene scene = core::LoadScene(options.scene);
  const std::unique_ptr<model::TransitionModel> model = LoadPlannerModel(options.planning.model);
  eval::EpisodeConfig config = EpisodeConfigFor(options.method, options.planning, "--method");
  config.keep_images = !options.report_dir.empty();
  eval::EpisodeResult episode = eval::RunSceneEpisode(options.scene, scene, *model, config);
  episode.suite = eval::SuiteOf(scene.name, fs::path(options.scene).stem().string());
  if (!options.report_dir.empty()) {
    eval::WriteResults({episode}, options.report_dir, "clutterpick run: " + scene.name,
                       model->name());
  }
  const ordered_json out = eval::EpisodeJson(episode, true);
  if (options.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    if (!episode.stable) {
      std::cout << fmt::format("{}: allowed to run unstable: {}\n", scene.name,
                               episode.instability);
    }
    for (const eval::EpisodeStep& s : episode.steps) {
      std::cout << fmt::format("{:<22} moved {:6.1f} mm  plan {:7.1f} ms{}\n", s.action,
                               s.moving_amount_mm, s.plan_ms, s.ok ? "" : "  (" + s.reason + ")");
    }
    std::cout << fmt::format("{} {}: {} in {} actions, moving amount {:.1f} mm\n", scene.name,
                             episode.method, episode.success ? "success" : episode.failure,
                             episode.action_steps, episode.moving_amount_mm);
  }
  return 0;
}

int Evaluate(const EvaluateOptions& options) {
  CheckOutputDirectory(options.out_dir, "--out");
  const std::vector<std::string> methods = SplitMethods(options.methods);
  std::vector<std::string> files, set_names;
  std::vector<core::Scene> scenes;
  for (const SceneInput& input : CollectScenes(options.scenes)) {
    files.push_back(input.file.string());
    set_names.push_back(input.set_name);
    scenes.push_back(core::LoadScene(input.file));
  }
  const std::unique_ptr<model::TransitionModel> model = LoadPlannerModel(options.planning.model);
  const std::vector<eval::EpisodeResult> episodes =
      StudyEpisodes(files, scenes, set_names, methods, options.repeats, options.planning, *model,
                    options.threads, options.pictures, options.quiet, options.out_dir);
  if (!Ranks::Get().root()) return 0;
  eval::WriteResults(episodes, options.out_dir, "clutterpick evaluation", model->name());
  FinishStudy(options.out_dir);
  std::cout << eval::TablesMarkdown(eval::Summarise(episodes));
  std::cout << fmt::format("\nwrote {}\n", (fs::path(options.out_dir) / "report.html").string());
  return 0;
}

int Demo(const DemoOptions& options) {
  CheckOutputDirectory(options.out_dir, "--out");
  const fs::path scenes_dir =
      options.scenes_dir.empty() ? DataDirectory() / "scenes" : fs::path(options.scenes_dir);
  std::vector<std::string> files;
  std::vector<core::Scene> scenes;
  for (const std::string prefix : {"pattern", "sceneA", "sceneB", "slide"}) {
    for (const fs::path& file : SceneFiles(scenes_dir, prefix)) {
      files.push_back(file.string());
      scenes.push_back(core::LoadScene(file));
    }
  }
  if (scenes.empty()) {
    throw core::InputError(scenes_dir.string(), "",
                           "no pattern*, sceneA*, sceneB* or slide* scenes found");
  }
  const std::unique_ptr<model::TransitionModel> model = LoadPlannerModel(options.planning.model);
  const Ranks& ranks = Ranks::Get();
  if (ranks.root()) {
    std::printf(
        "The proposed planner and the baselines on the ten patterns, Scenes A and B and the "
        "slide\nsuite (%zu scenes, model %s, %ld simulations per decision, %d threads%s).\n",
        scenes.size(), model->name().c_str(), options.planning.simulations, options.threads,
        ranks.size() > 1 ? fmt::format(" on each of {} ranks", ranks.size()).c_str() : "");
    std::fflush(stdout);
  }
  Stopwatch clock;
  const std::vector<eval::EpisodeResult> episodes = StudyEpisodes(
      files, scenes, {}, {"proposed", "single-arm", "simple", "simple-target"}, 1, options.planning,
      *model, options.threads, "auto", options.quiet, options.out_dir);
  if (!ranks.root()) return 0;
  const std::vector<eval::MethodSummary> summary =
      eval::WriteResults(episodes, options.out_dir, "clutterpick demo", model->name());
  FinishStudy(options.out_dir);
  std::cout << eval::TablesMarkdown(summary);
  std::printf("\n%zu episodes in %.0f s; wrote %s\n", episodes.size(), clock.Lap() / 1e3,
              (fs::path(options.out_dir) / "report.html").c_str());
  return 0;
}

}  // namespace clutterpick::app
