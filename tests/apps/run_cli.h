#pragma once

// Running the built `clutterpick` as a user does, for the tests of tests/apps/.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace clutterpick::testing_cli {

struct Outcome {
  int exit_code;
  std::string out;
  std::string err;
};

inline std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// The program with `args` (shell words), no input; its exit status, stdout and stderr.
inline Outcome RunCli(const std::string& args) {
  static int counter = 0;
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) /
      ("cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::create_directories(dir);
  const std::string command = std::string(CLUTTERPICK_CLI) + " " + args + " > " +
                              (dir / "out").string() + " 2> " + (dir / "err").string() +
                              " < /dev/null";
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(dir / "out"), Slurp(dir / "err")};
}

}  // namespace clutterpick::testing_cli
