// The command line as a user meets it: exit codes, one-line errors, byte-identical output.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_cli.h"

namespace {

namespace fs = std::filesystem;
using clutterpick::testing_cli::Outcome;
using clutterpick::testing_cli::RunCli;
using clutterpick::testing_cli::Slurp;

fs::path WriteFile(const std::string& name, const std::string& text) {
  const fs::path path = fs::path(testing::TempDir()) / name;
  std::ofstream(path) << text;
  return path;
}

const std::string kScene = R"({"format": "clutterpick.scene/1", "name": "two_stack", "target": "t",
  "objects": [{"id": "t", "size": [0.14, 0.10, 0.03], "pos": [0, 0, 0.015]},
              {"id": "b1", "size": [0.05, 0.05, 0.04], "pos": [0, 0, 0.05]}]})";

std::string SceneWith(const std::string& from, const std::string& to) {
  std::string text = kScene;
  return text.replace(text.find(from), from.size(), to);
}

struct BadFile {
  std::string name;
  std::string text;
  std::string path;  // the JSON path the message must name
};

void PrintTo(const BadFile& bad, std::ostream* os) { *os << bad.name; }

class BadSceneCliTest : public testing::TestWithParam<BadFile> {};

TEST_P(BadSceneCliTest, ExitsTwoWithOneLineNamingFileAndPathAndPrintsNothing) {
  const BadFile& bad = GetParam();
  const fs::path file = WriteFile(bad.name + ".json", bad.text);
  const fs::path out_dir = fs::path(testing::TempDir()) / ("observe_" + bad.name);
  fs::remove_all(out_dir);
  for (const std::string command : {"validate", "simulate", "observe"}) {
    const std::string extra = command == "observe" ? " --out " + out_dir.string() : "";
    const Outcome outcome = RunCli(command + " " + file.string() + extra);
    EXPECT_EQ(outcome.exit_code, 2) << command << ": " << outcome.err;
    EXPECT_TRUE(outcome.out.empty()) << outcome.out;
    ASSERT_FALSE(outcome.err.empty());
    EXPECT_EQ(outcome.err.find('\n'), outcome.err.size() - 1)
        << "more than one line: " << outcome.err;
    EXPECT_NE(outcome.err.find(file.string()), std::string::npos) << outcome.err;
    EXPECT_NE(outcome.err.find(bad.path), std::string::npos) << outcome.err;
  }
  EXPECT_FALSE(fs::exists(out_dir)) << "observe wrote output for a bad scene";
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadSceneCliTest,
    testing::Values(
        BadFile{"bad_json", "{\"format\": \"clutterpick.scene/1\",", "invalid JSON"},
        BadFile{"negative_size", SceneWith("[0.05, 0.05, 0.04]", "[0.05, -0.05, 0.04]"),
                "objects[1].size[1]"},
        BadFile{"huge_size", SceneWith("[0.05, 0.05, 0.04]", "[0.05, 0.05, 40]"),
                "objects[1].size[2]"},
        BadFile{"unknown_key", SceneWith("\"name\"", "\"nmae\""), "nmae"},
        BadFile{"no_target", SceneWith("\"target\": \"t\",", ""), "target"},
        BadFile{"interpenetrating", SceneWith("[0, 0, 0.05]", "[0, 0, 0.03]"), "objects[1]"},
        BadFile{"off_table", SceneWith("[0, 0, 0.05]", "[0.5, 0, 0.05]"), "objects[1].pos"}),
    [](const testing::TestParamInfo<BadFile>& info) { return info.param.name; });

TEST(CliTest, MissingFileAndBadFlagsExitTwo) {
  EXPECT_EQ(RunCli("validate /nonexistent.json").exit_code, 2);
  EXPECT_EQ(RunCli("simulate").exit_code, 2);
  EXPECT_EQ(RunCli("frobnicate").exit_code, 2);
  EXPECT_EQ(RunCli("").exit_code, 2);
  const fs::path scene = WriteFile("flags.json", kScene);
  const Outcome bad_action = RunCli("simulate " + scene.string() + " --do 'slide 99 0.03'");
  EXPECT_EQ(bad_action.exit_code, 2);
  EXPECT_NE(bad_action.err.find("slide 99 0.03"), std::string::npos) << bad_action.err;
  EXPECT_TRUE(bad_action.out.empty());
  EXPECT_EQ(RunCli("simulate " + scene.string() + " --do 'remove nobody'").exit_code, 2);
  // A negative seed is refused, not wrapped round to a huge unsigned one.
  const Outcome negative_seed = RunCli("simulate " + scene.string() + " --seed -3");
  EXPECT_EQ(negative_seed.exit_code, 2);
  EXPECT_NE(negative_seed.err.find("--seed"), std::string::npos) << negative_seed.err;
  EXPECT_TRUE(negative_seed.out.empty());
  EXPECT_EQ(RunCli("simulate " + scene.string() + " --seed 18446744073709551615").exit_code, 0);
}

TEST(CliTest, EverySubcommandHasHelp) {
  for (const std::string command :
       {"", "validate ", "simulate ", "generate ", "observe ", "dataset ", "train ", "model-eval ",
        "pomdp-bench ", "plan ", "run ", "evaluate ", "demo "}) {
    const Outcome outcome = RunCli(command + "--help");
    EXPECT_EQ(outcome.exit_code, 0) << command;
    EXPECT_NE(outcome.out.find("Usage"), std::string::npos) << command << outcome.out;
  }
}

TEST(CliTest, PomdpBenchPrintsTheDocumentedJsonReproduciblyAndRejectsBadParameters) {
  const Outcome first =
      RunCli("pomdp-bench rocksample --size 5 --rocks 3 --sims 256 --runs 4 --json");
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const nlohmann::json j = nlohmann::json::parse(first.out);
  for (const char* key :
       {"problem", "runs", "mean_discounted_return", "stderr", "mean_undiscounted_return",
        "sims_per_move", "seconds_per_move", "sims_per_second"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["problem"], "rocksample(5,3)");
  EXPECT_EQ(j["sims_per_move"], 256.0);
  const Outcome again =
      RunCli("pomdp-bench rocksample --size 5 --rocks 3 --sims 256 --runs 4 --json");
  EXPECT_EQ(nlohmann::json::parse(again.out)["mean_discounted_return"],
            j["mean_discounted_return"]);
  // Zero simulations, a negative c, an impossible grid, no budget: one line each, exit 2.
  for (const std::string bad :
       {"tiger --sims 0", "tiger --sims 10 --exploration -1",
        "rocksample --size 3 --rocks 10 --sims 10", "rocksample", "tiger --sims 10 --seconds 1"}) {
    const Outcome outcome = RunCli("pomdp-bench " + bad);
    EXPECT_EQ(outcome.exit_code, 2) << bad;
    EXPECT_TRUE(outcome.out.empty()) << bad;
    EXPECT_EQ(std::count(outcome.err.begin(), outcome.err.end(), '\n'), 1) << bad << outcome.err;
  }
  EXPECT_NE(RunCli("pomdp-bench rocksample --size 3 --rocks 10 --sims 10").err.find("rocks"),
            std::string::npos);
}

TEST(CliTest, SimulatePrintsTheDocumentedJsonByteForByteTheSameEachTime) {
  const fs::path scene = WriteFile("simulate.json", kScene);
  const std::string args =
      "simulate " + scene.string() +
      " --do 'slide 0 0.03 b1' --do 'slide 4 0.03' --do 'remove b1' --do grasp --json --seed 3";
  const Outcome first = RunCli(args);
  const Outcome second = RunCli(args);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_EQ(first.out, second.out);
  const nlohmann::json document = nlohmann::json::parse(first.out);
  EXPECT_EQ(document["scene"], "two_stack");
  ASSERT_EQ(document["settled"].size(), 2u);
  EXPECT_EQ(document["settled"][0]["id"], "t");
  ASSERT_EQ(document["steps"].size(), 4u);
  const nlohmann::json& slide = document["steps"][0];
  EXPECT_EQ(slide["action"], "slide 0 0.03 b1");
  EXPECT_TRUE(slide["ok"]);
  EXPECT_TRUE(slide["fault"].is_null());
  EXPECT_FALSE(slide["collapse"]);
  // One unit in the whole document: metres and radians, named in the keys.
  EXPECT_GT(slide["translation_m"]["t"].get<double>(), 0.025);
  EXPECT_LT(slide["translation_m"]["b1"].get<double>(), 0.005);
  EXPECT_EQ(slide["moving_amount_m"], slide["translation_m"]["b1"]);
  for (const char* key : {"id", "removed", "pos_m", "yaw_rad", "tilt_rad"}) {
    EXPECT_TRUE(slide["objects"][0].contains(key)) << key;
  }
  EXPECT_FALSE(slide["objects"][0]["removed"]);
  EXPECT_NEAR(slide["objects"][0]["pos_m"][2].get<double>(), 0.015, 0.002);
  // A removed box is marked removed and has no pose.
  const nlohmann::json& removed = document["steps"][2]["objects"][1];
  EXPECT_TRUE(removed["removed"]);
  EXPECT_TRUE(removed["pos_m"].is_null());
  EXPECT_TRUE(document["steps"][3]["ok"]);
  EXPECT_TRUE(document["steps"][3]["objects"][0]["removed"]);
  const std::string text = first.out;
  EXPECT_EQ(text.find("_mm\""), std::string::npos) << "millimetres in a metre document";
}

TEST(CliTest, ValidateAcceptsTheShippedScenesStrictly) {
  const Outcome outcome =
      RunCli(std::string("validate --strict ") + CLUTTERPICK_SOURCE_DIR +
             "/scenes/pattern01.json " + CLUTTERPICK_SOURCE_DIR + "/scenes/pattern07.json");
  EXPECT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_NE(outcome.out.find("stable"), std::string::npos);
}

TEST(CliTest, AnUnstableSceneIsRefusedUnlessAllowedAndEveryFileIsChecked) {
  // A box balanced on the target's edge, mostly overhanging: it topples while settling. And the
  // same box 28 cm in the air: it falls.
  const fs::path tipping = WriteFile("unstable.json", SceneWith("[0, 0, 0.05]", "[0.12, 0, 0.05]"));
  const fs::path floating = WriteFile("floating.json", SceneWith("[0, 0, 0.05]", "[0, 0, 0.28]"));
  const fs::path good = WriteFile("good.json", kScene);
  const Outcome validate =
      RunCli("validate " + tipping.string() + " " + good.string() + " " + floating.string());
  EXPECT_EQ(validate.exit_code, 2);
  // Both bad files on a line each, the good one between them checked and reported.
  EXPECT_EQ(std::count(validate.err.begin(), validate.err.end(), '\n'), 2) << validate.err;
  EXPECT_NE(validate.err.find(tipping.string() + ": objects: unstable: \"b1\""), std::string::npos)
      << validate.err;
  EXPECT_NE(validate.err.find(floating.string() + ": objects: unstable: \"b1\" moved"),
            std::string::npos)
      << validate.err;
  EXPECT_NE(validate.out.find(good.string() + ": ok, stable"), std::string::npos) << validate.out;
  EXPECT_EQ(RunCli("validate --strict " + floating.string()).err,
            RunCli("validate " + floating.string()).err);
  const Outcome allowed = RunCli("validate --allow-unstable " + floating.string());
  EXPECT_EQ(allowed.exit_code, 0) << allowed.err;
  EXPECT_NE(allowed.out.find("ok (unstable, allowed)"), std::string::npos) << allowed.out;
  EXPECT_EQ(RunCli("validate --strict --allow-unstable " + floating.string()).exit_code, 2);

  // plan, run and evaluate refuse it with validate's message and write nothing.
  const std::string message = RunCli("validate " + floating.string()).err;
  const fs::path out = fs::path(testing::TempDir()) / "unstable_evaluate";
  fs::remove_all(out);
  for (const std::string& command :
       {"plan " + floating.string() + " --sims 10", "run " + floating.string() + " --sims 10",
        "evaluate --scenes " + floating.string() + " --sims 10 --out " + out.string()}) {
    const Outcome refused = RunCli(command);
    EXPECT_EQ(refused.exit_code, 2) << command;
    EXPECT_EQ(refused.err, message) << command;
    EXPECT_TRUE(refused.out.empty()) << refused.out;
  }
  EXPECT_FALSE(fs::exists(out));
  // Allowed, the output says so.
  const Outcome run =
      RunCli("run " + floating.string() + " --sims 10 --method simple --json --allow-unstable");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json episode = nlohmann::json::parse(run.out);
  EXPECT_FALSE(episode["stable"].get<bool>());
  EXPECT_NE(episode["instability"].get<std::string>().find("\"b1\" moved"), std::string::npos);
}

}  // namespace

TEST(CliTest, ObserveWritesTheFiveFilesOfTheDocumentedFormatsReproducibly) {
  const fs::path scene = WriteFile("observe.json", kScene);
  const fs::path first = fs::path(testing::TempDir()) / "observe_first";
  const fs::path second = fs::path(testing::TempDir()) / "observe_second";
  fs::remove_all(first);
  fs::remove_all(second);
  const Outcome a = RunCli("observe " + scene.string() + " --out " + first.string() + " --seed 4");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const Outcome b = RunCli("observe " + scene.string() + " --out " + second.string() + " --seed 4");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  for (const std::string name : {"depth.png", "depth_preview.png", "segments.png", "scene.png",
                                 "observation.json", "belief.json"}) {
    ASSERT_TRUE(fs::exists(first / name)) << name;
    EXPECT_GT(fs::file_size(first / name), 100u) << name;
    EXPECT_EQ(Slurp(first / name), Slurp(second / name)) << name << " differs between runs";
  }
  // A 16-bit PNG: the signature, then IHDR with bit depth 16 and colour type 0 (grey).
  const std::string depth = Slurp(first / "depth.png");
  ASSERT_GT(depth.size(), 26u);
  EXPECT_EQ(depth.substr(1, 3), "PNG");
  EXPECT_EQ(static_cast<int>(static_cast<unsigned char>(depth[24])), 16);
  EXPECT_EQ(static_cast<int>(static_cast<unsigned char>(depth[25])), 0);
  // The preview beside it is 8 bits a channel, for an image viewer.
  const std::string preview = Slurp(first / "depth_preview.png");
  ASSERT_GT(preview.size(), 26u);
  EXPECT_EQ(static_cast<int>(static_cast<unsigned char>(preview[24])), 8);

  const auto observation = nlohmann::json::parse(Slurp(first / "observation.json"));
  ASSERT_EQ(observation["boxes"].size(), 2u);  // the target and the small box on it
  int targets = 0;
  std::set<std::string> ids;
  for (const auto& box : observation["boxes"]) {
    for (const char* key : {"id", "is_target", "color", "center_m", "yaw_rad", "size_m", "top_z_m",
                            "visible_area_m2", "grid", "yaw_bin"}) {
      EXPECT_TRUE(box.contains(key)) << key;
    }
    targets += box["is_target"].get<bool>();
    ids.insert(box["id"].get<std::string>());
    // The scene's ids: the target "t" is the box perception calls the target.
    EXPECT_EQ(box["is_target"].get<bool>(), box["id"] == "t");
  }
  EXPECT_EQ(targets, 1);
  EXPECT_EQ(ids, (std::set<std::string>{"t", "b1"}));
  // b1's top, 4 cm tall on the 3 cm target: 7 cm up.
  for (const auto& box : observation["boxes"]) {
    if (box["id"] == "b1") {
      EXPECT_NEAR(box["top_z_m"].get<double>(), 0.07, 0.005);
    }
  }
  // b1 (5 x 5 cm) on a 14 x 10 cm target: 25 / 140 of it hidden.
  EXPECT_NEAR(observation["target"]["occlusion"].get<double>(), 25.0 / 140.0, 0.03);
  EXPECT_TRUE(observation["target"].contains("graspability"));

  const auto belief = nlohmann::json::parse(Slurp(first / "belief.json"));
  ASSERT_FALSE(belief["particles"].empty());
  EXPECT_LE(belief["particles"].size(), 256u);
  double total_weight = 0.0;
  for (const auto& particle : belief["particles"]) {
    total_weight += particle["weight"].get<double>();
    ASSERT_EQ(particle["objects"].size(), 2u);
    // The target first, with its known size.
    EXPECT_EQ(particle["objects"][0]["id"], "t");
    EXPECT_NEAR(particle["objects"][0]["size_m"][2].get<double>(), 0.03, 1e-9);
  }
  EXPECT_NEAR(total_weight, 1.0, 1e-9);
}

TEST(CliTest, DatasetTrainAndModelEvalRunEndToEndAndRejectBadFiles) {
  const fs::path dir = fs::path(testing::TempDir()) / "model_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string data = (dir / "tiny.h5").string();
  const std::string model = (dir / "tiny.pt").string();
  const Outcome made = RunCli("dataset --kind sim --samples 3 --seed 4 --out " + data);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const Outcome trained = RunCli("train --data " + data + " --epochs 3 --out " + model);
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  EXPECT_TRUE(fs::exists(model + ".loss.csv"));
  EXPECT_TRUE(fs::exists(model + ".loss.png"));
  const std::string csv = Slurp(model + ".loss.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;  // a header and 3 epochs
  const Outcome evaluated = RunCli("model-eval --model " + model + " --data " + data + " --json");
  ASSERT_EQ(evaluated.exit_code, 0) << evaluated.err;
  const auto report = nlohmann::json::parse(evaluated.out);
  EXPECT_EQ(report["samples"].get<int>(), 3);
  for (const char* name : {"mlp", "static"}) {
    for (const char* key : {"pos_mae_mm", "others_pos_mae_mm", "yaw_mae_deg"}) {
      EXPECT_TRUE(report[name].contains(key)) << name << " " << key;
    }
  }
  // The others' ratio is the two models' own others' errors (same rows), inside its interval;
  // the interval's resampling is seeded, so the document repeats byte for byte.
  const auto& ratio = report["others_to_static"]["mlp"];
  EXPECT_NEAR(ratio["ratio"].get<double>(),
              report["mlp"]["others_pos_mae_mm"].get<double>() /
                  report["static"]["others_pos_mae_mm"].get<double>(),
              2e-3 * ratio["ratio"].get<double>() + 1e-3);
  EXPECT_LE(ratio["ci95"][0].get<double>(), ratio["ratio"].get<double>());
  EXPECT_GE(ratio["ci95"][1].get<double>(), ratio["ratio"].get<double>());
  EXPECT_EQ(RunCli("model-eval --model " + model + " --data " + data + " --json").out,
            evaluated.out);

  // Bad files: one line, exit 2, naming the file.
  const fs::path not_model = WriteFile("not_a_model.pt", "hello");
  for (const std::string& args :
       {"model-eval --model " + not_model.string() + " --data " + data,
        "model-eval --model " + model + " --data " + not_model.string(),
        "train --data " + not_model.string() + " --out " + (dir / "x.pt").string()}) {
    const Outcome bad = RunCli(args);
    EXPECT_EQ(bad.exit_code, 2) << args << ": " << bad.err;
    EXPECT_EQ(bad.err.find('\n'), bad.err.size() - 1) << bad.err;
    EXPECT_NE(bad.err.find(not_model.string()), std::string::npos) << bad.err;
  }
  EXPECT_EQ(RunCli("dataset --kind bogus --samples 3 --out " + data).exit_code, 2);
}

TEST(CliTest, EvaluateWritesTheSameResultsForTheSameSeedAndRunPrintsTheDocumentedJson) {
  const fs::path scene = fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / "pattern04.json";
  const fs::path a = fs::path(testing::TempDir()) / "evaluate_a";
  const fs::path b = fs::path(testing::TempDir()) / "evaluate_b";
  for (const fs::path& out : {a, b}) {
    const Outcome outcome =
        RunCli("evaluate --scenes " + scene.string() +
               " --methods proposed,simple --sims 100 --seed 4 --out " + out.string());
    ASSERT_EQ(outcome.exit_code, 0) << outcome.err;
    for (const std::string file :
         {"results.json", "timing.json", "table.md", "table.csv", "report.html"}) {
      EXPECT_TRUE(fs::exists(out / file)) << file;
    }
  }
  // The report loads in a browser with every picture (where Debian's chromium is installed).
  if (std::system("command -v chromium > /dev/null 2>&1") == 0) {
    const std::string check = std::string(CLUTTERPICK_SOURCE_DIR) + "/scripts/check_report.sh " +
                              (a / "report.html").string() + " > /dev/null";
    EXPECT_EQ(std::system(check.c_str()), 0);
  }
  const std::string results = Slurp(a / "results.json");
  EXPECT_EQ(results, Slurp(b / "results.json"));
  const nlohmann::json doc = nlohmann::json::parse(results);
  ASSERT_EQ(doc["episodes"].size(), 2u);
  for (const auto& episode : doc["episodes"]) {
    for (const std::string key :
         {"scene", "method", "success", "failure", "steps", "action_steps", "moving_amount_mm"}) {
      EXPECT_TRUE(episode.contains(key)) << key;
    }
  }

  const Outcome run = RunCli("run " + scene.string() + " --method simple --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json episode = nlohmann::json::parse(run.out);
  ASSERT_FALSE(episode["steps"].empty());
  for (const std::string key :
       {"action", "moving_amount_mm", "plan_ms", "model_calls", "occlusion", "graspability"}) {
    EXPECT_TRUE(episode["steps"][0].contains(key)) << key;
  }

  EXPECT_EQ(RunCli("run " + scene.string() + " --method telekinesis").exit_code, 2);
  EXPECT_EQ(RunCli("evaluate --scenes " + scene.string() + " --methods proposed,magic --out " +
                   (fs::path(testing::TempDir()) / "never").string())
                .exit_code,
            2);
  EXPECT_FALSE(fs::exists(fs::path(testing::TempDir()) / "never"));
  EXPECT_EQ(RunCli("plan " + scene.string() + " --model /nonexistent.pt").exit_code, 2);
}
