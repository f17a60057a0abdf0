// Studies and datasets under mpirun: the same output as one process, and a killed run resumed
// to the same output.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "clutterpick/model/dataset.h"

#include "run_cli.h"

namespace {

namespace fs = std::filesystem;
using clutterpick::testing_cli::Outcome;
using clutterpick::testing_cli::RunCli;
using clutterpick::testing_cli::Slurp;

fs::path Temp(const std::string& name) {
  return fs::path(testing::TempDir()) / ("distributed_" + std::to_string(::getpid()) + "_" + name);
}

// mpirun with `ranks` processes. Under the sanitizers Open MPI's own allocations outlive
// MPI_Finalize (in components it has unloaded, so no suppression can name them): leak checks
// are off for the ranks, the address and behaviour checks stay on.
std::string Mpirun(int ranks) {
  return "env ASAN_OPTIONS=detect_leaks=0 mpirun -np " + std::to_string(ranks) +
         " --oversubscribe ";
}

class DistributedTest : public testing::Test {
 protected:
  void SetUp() override {
    // CI runs as root, which Open MPI refuses unless told.
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  }

  // Runs the program (under mpirun with `ranks` > 0); returns the exit status, stderr in `log`.
  static int Run(const std::string& args, int ranks, const fs::path& log) {
    const std::string launcher = ranks > 0 ? Mpirun(ranks) : "";
    const std::string command = launcher + CLUTTERPICK_CLI + " " + args + " > " +
                                (log.string() + ".out") + " 2> " + log.string() + " < /dev/null";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  static std::string Scenes() {
    const std::string dir = std::string(CLUTTERPICK_SOURCE_DIR) + "/scenes/";
    return dir + "pattern04.json " + dir + "pattern05.json " + dir + "sceneA_001.json";
  }
};

TEST_F(DistributedTest, EvaluateOnTwoRanksWritesWhatOneProcessWrites) {
  const std::string args = "evaluate --scenes " + Scenes() +
                           " --methods proposed,simple --sims 60 --threads 1 --seed 2 --out ";
  ASSERT_EQ(Run(args + Temp("one").string(), 0, Temp("one.log")), 0) << Slurp(Temp("one.log"));
  ASSERT_EQ(Run(args + Temp("two").string(), 2, Temp("two.log")), 0) << Slurp(Temp("two.log"));
  for (const std::string file : {"results.json", "table.md", "table.csv"}) {
    EXPECT_EQ(Slurp(Temp("one") / file), Slurp(Temp("two") / file)) << file;
  }
  EXPECT_FALSE(fs::exists(Temp("two") / "episodes.partial"));
  // Both ranks worked: each reports its own share.
  const std::string log = Slurp(Temp("two.log"));
  EXPECT_NE(log.find("rank 0/2"), std::string::npos) << log;
  EXPECT_NE(log.find("rank 1/2"), std::string::npos) << log;
}

TEST_F(DistributedTest, ADatasetOnTwoRanksHasTheRowsOfOneProcessInOrder) {
  const std::string args = "dataset --kind sim --samples 8 --seed 5 --threads 1 --quiet --out ";
  const fs::path one = Temp("one.h5"), two = Temp("two.h5");
  ASSERT_EQ(Run(args + one.string(), 0, Temp("d1.log")), 0) << Slurp(Temp("d1.log"));
  ASSERT_EQ(Run(args + two.string(), 2, Temp("d2.log")), 0) << Slurp(Temp("d2.log"));
  const clutterpick::model::Dataset a = clutterpick::model::LoadDataset(one);
  const clutterpick::model::Dataset b = clutterpick::model::LoadDataset(two);
  ASSERT_EQ(a.samples.size(), 8u);
  ASSERT_EQ(b.samples.size(), a.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_TRUE(a.samples[i].before == b.samples[i].before) << "row " << i;
    EXPECT_TRUE(a.samples[i].after == b.samples[i].after) << "row " << i;
    EXPECT_TRUE(a.samples[i].action == b.samples[i].action) << "row " << i;
  }
}

// Kills a run once `ready` holds: every process whose command line names `unique` (mpirun and
// each rank, which mpirun puts in process groups of their own), as a scheduler ends a job.
void KillWhen(const std::string& command, const std::string& unique,
              const std::function<bool()>& ready) {
  const std::string log = Temp("killed.log").string();  // its progress lines
  ASSERT_EQ(std::system(("sh -c '" + command + " > /dev/null 2> " + log + " &'").c_str()), 0);
  const auto start = std::chrono::steady_clock::now();
  while (!ready() && std::chrono::steady_clock::now() - start < std::chrono::seconds(300)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // "[x]yz" matches "xyz" but not the command line of the shell below, which holds "[x]yz".
  const std::string pattern = "[" + unique.substr(0, 1) + "]" + unique.substr(1);
  const std::string kill = "pkill -9 -f '" + pattern + "'; while pgrep -f '" + pattern +
                           "' > /dev/null; do sleep 0.1; done";
  ASSERT_EQ(std::system(kill.c_str()), 0);
}

TEST_F(DistributedTest, AKilledStudyResumesToTheSameResultsWithoutRedoingEpisodes) {
  const std::string args = "evaluate --scenes " + Scenes() +
                           " --methods proposed,simple --sims 60 --threads 1 --seed 3 --out ";
  ASSERT_EQ(Run(args + Temp("whole").string(), 0, Temp("whole.log")), 0);
  const fs::path out = Temp("killed");
  const fs::path partial = out / "episodes.partial";
  KillWhen(std::string(CLUTTERPICK_CLI) + " " + args + out.string(), out.string(), [&] {
    int episodes = 0;
    if (fs::exists(partial)) {
      for (const auto& entry : fs::directory_iterator(partial)) {
        episodes += entry.path().extension() == ".episode";
      }
    }
    return episodes >= 2;
  });
  ASSERT_TRUE(fs::exists(partial)) << "the run was not killed mid-study";
  ASSERT_FALSE(fs::exists(out / "results.json"));
  // Resumed on two ranks: only the episodes not kept are run.
  ASSERT_EQ(Run(args + out.string(), 2, Temp("resumed.log")), 0) << Slurp(Temp("resumed.log"));
  EXPECT_EQ(Slurp(Temp("whole") / "results.json"), Slurp(out / "results.json"));
  const std::string log = Slurp(Temp("resumed.log"));
  EXPECT_EQ(log.find("episodes: 3/3"), std::string::npos) << log;
  EXPECT_EQ(log.find("/6 done"), std::string::npos) << "every episode was run again: " << log;
}

TEST_F(DistributedTest, AKilledDatasetOnTwoRanksResumesToTheRowsOfOneProcess) {
  const std::string args = "dataset --kind sim --samples 64 --seed 6 --threads 1 --out ";
  const fs::path whole = Temp("whole.h5"), killed = Temp("killed.h5");
  ASSERT_EQ(Run(args + whole.string(), 0, Temp("dw.log")), 0) << Slurp(Temp("dw.log"));
  // Killed between the first block and the last: some rows kept, not all. On a loaded machine
  // the ranks may finish before the kill lands; such a run is started again, up to three times.
  size_t kept = 0;
  for (int run = 0; run < 3 && (run == 0 || kept == 64u); ++run) {
    fs::remove(killed);
    fs::remove(Temp("killed.log"));
    KillWhen(Mpirun(2) + std::string(CLUTTERPICK_CLI) + " " + args + killed.string(),
             killed.string(), [&] {
               // Once the progress line says a block is in the file.
               return Slurp(Temp("killed.log")).find(": 8/64 samples") != std::string::npos;
             });
    // (The file's lock can outlive the killed processes for a moment.)
    for (int attempt = 0;; ++attempt) {
      try {
        kept = clutterpick::model::LoadDataset(killed).samples.size();
        break;
      } catch (const std::exception&) {
        ASSERT_LT(attempt, 100) << "the killed run's file cannot be opened";
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  }
  EXPECT_GT(kept, 0u);
  EXPECT_LT(kept, 64u);
  ASSERT_EQ(Run(args + killed.string(), 2, Temp("dk.log")), 0) << Slurp(Temp("dk.log"));
  const clutterpick::model::Dataset a = clutterpick::model::LoadDataset(whole);
  const clutterpick::model::Dataset b = clutterpick::model::LoadDataset(killed);
  ASSERT_EQ(b.samples.size(), a.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_TRUE(a.samples[i].before == b.samples[i].before) << "row " << i;
    EXPECT_TRUE(a.samples[i].after == b.samples[i].after) << "row " << i;
  }
}

TEST_F(DistributedTest, ADamagedEpisodeFileIsOneLineNamingItNotACrash) {
  const std::string args = "evaluate --scenes " + Scenes() +
                           " --methods proposed,simple --sims 60 --threads 1 --seed 3 --out ";
  const fs::path out = Temp("damaged");
  const fs::path first = out / "episodes.partial" / "000000.episode";
  KillWhen(std::string(CLUTTERPICK_CLI) + " " + args + out.string(), out.string(),
           [&] { return fs::exists(first); });
  ASSERT_TRUE(fs::exists(first));
  std::ofstream(first, std::ios::trunc) << "not an episode";
  const fs::path log = Temp("damaged.log");
  EXPECT_EQ(Run(args + out.string(), 0, log), 2);
  const std::string err = Slurp(log);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find(first.string()), std::string::npos) << err;
  EXPECT_EQ(err.find("internal error"), std::string::npos) << err;
  // The episodes kept beside it are not thrown away.
  EXPECT_TRUE(fs::exists(out / "episodes.partial" / "study.json"));
}

TEST_F(DistributedTest, AStudyOfOtherFlagsDoesNotResumeFromAnothersEpisodes) {
  const fs::path out = Temp("mixed");
  fs::create_directories(out / "episodes.partial");
  std::ofstream(out / "episodes.partial" / "study.json") << "{\"another\": \"study\"}\n";
  const fs::path log = Temp("mixed.log");
  EXPECT_EQ(Run("evaluate --scenes " + Scenes() + " --sims 10 --out " + out.string(), 0, log), 2);
  EXPECT_NE(Slurp(log).find("holds the episodes of an interrupted run"), std::string::npos)
      << Slurp(log);
  // The other study's folder is left as it was.
  EXPECT_EQ(Slurp(out / "episodes.partial" / "study.json"), "{\"another\": \"study\"}\n");
}

TEST_F(DistributedTest, CommandsThatCannotShareWorkRefuseToRunOnSeveralRanks) {
  const fs::path log = Temp("plan.log");
  EXPECT_NE(Run("plan " + std::string(CLUTTERPICK_SOURCE_DIR) + "/scenes/pattern01.json", 2, log),
            0);
  EXPECT_NE(Slurp(log).find("only evaluate, demo and dataset run on several processes"),
            std::string::npos)
      << Slurp(log);
}

}  // namespace
