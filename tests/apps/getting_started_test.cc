// docs/getting-started.md as a new user meets it: its shell blocks run as written, in order,
// and every file the page names (`my-...`) exists afterwards.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "run_cli.h"

namespace {

namespace fs = std::filesystem;
using clutterpick::testing_cli::Outcome;
using clutterpick::testing_cli::RunCli;
using clutterpick::testing_cli::Slurp;

TEST(GettingStartedTest, ThePagesCommandsRunAsWrittenAndWriteEveryFileItNames) {
  const std::string page = Slurp(fs::path(CLUTTERPICK_SOURCE_DIR) / "docs" / "getting-started.md");
  ASSERT_FALSE(page.empty());
  // The ```sh blocks, in order (``` text blocks are shown, not run).
  std::string script = "set -eu\n";
  int blocks = 0;
  for (size_t at = page.find("```sh\n"); at != std::string::npos;
       at = page.find("```sh\n", at + 1)) {
    const size_t begin = at + 6;
    const size_t end = page.find("```\n", begin);
    ASSERT_NE(end, std::string::npos);
    script += page.substr(begin, end - begin);
    ++blocks;
  }
  EXPECT_GE(blocks, 5);

  // A fresh folder with the program where the page says it is, after `make demo`.
  const fs::path dir = fs::path(testing::TempDir()) / "getting_started";
  fs::remove_all(dir);
  fs::create_directories(dir / "build");
  fs::create_symlink(CLUTTERPICK_CLI, dir / "build" / "clutterpick");
  std::ofstream(dir / "walk.sh") << script;
  const std::string command = "cd " + dir.string() + " && sh walk.sh > walk.out 2> walk.err";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << Slurp(dir / "walk.err") << Slurp(dir / "walk.out");

  // Every file the page names.
  const std::regex named("`(my-[A-Za-z0-9_./-]+)`");
  std::set<std::string> files;
  for (std::sregex_iterator it(page.begin(), page.end(), named), end; it != end; ++it) {
    files.insert((*it)[1]);
  }
  EXPECT_GE(files.size(), 15u);
  for (const std::string& file : files) {
    EXPECT_TRUE(fs::exists(dir / file)) << file << " is named on the page but was not written";
  }
  // The report and the study are real: the planner ran and the set is tabled under its name.
  EXPECT_GT(fs::file_size(dir / "my-run" / "report.html"), 10000u);
  EXPECT_NE(Slurp(dir / "my-study" / "table.md").find("Scene set: my-scenes"), std::string::npos);
  EXPECT_NE(Slurp(dir / "my-run" / "table.md").find("Scene set: my-pile"), std::string::npos);
  EXPECT_EQ(Slurp(dir / "my-run" / "table.md").find("random piles"), std::string::npos);
}

}  // namespace
