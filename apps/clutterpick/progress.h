#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace clutterpick::app {

// Progress of a long command on stderr: "evaluate: 37/400 episodes, 0.42/s, 14:21 left; ...".
// On a terminal one line updated in place; otherwise (a script, a log file) one line per
// update. Never on stdout, so it cannot mix with --json; nothing at all when quiet.
// Update may be called from any thread.
class Progress {
 public:
  Progress(std::string label, std::string unit, long total, bool quiet);
  ~Progress();  // ends the updating line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // `done` of the total so far; `detail` is appended after the time left.
  void Update(long done, const std::string& detail = "");

 private:
  std::string label_;
  std::string unit_;
  long total_;
  bool quiet_;
  bool terminal_;
  bool printed_ = false;
  long first_done_ = -1;  // what was done before this run (a resumed dataset), not in the rate
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::mutex mutex_;
};

}  // namespace clutterpick::app
