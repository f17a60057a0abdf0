#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "clutterpick/world/world.h"

// What the subcommands share: their exit codes, scene folders, output paths and a stopwatch.
namespace clutterpick::app {

// A subcommand returns the process exit code: 0 success, 2 bad input, 1 internal failure.
constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 1;

// A warning on stderr naming `source` when the scene did not settle stably.
void WarnUnstable(const std::string& source, const world::SettleReport& report,
                  const std::vector<std::string>& ids);

// The *.json files in `dir` whose names start with `prefix`, sorted. Throws InputError when
// `dir` is not a directory.
std::vector<std::filesystem::path> SceneFiles(const std::filesystem::path& dir,
                                              const std::string& prefix);

// An output directory a user named (made later, when there is something to write): refused
// at once when a file is in its way, before any work is done.
void CheckOutputDirectory(const std::string& dir, const std::string& flag);

// An output file a user named: refused when it names a directory; its folder is made.
void PrepareOutputFile(const std::string& file, const std::string& flag);

// Wall-clock milliseconds since the last lap (or since it was made).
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

}  // namespace clutterpick::app
