#include "progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <fmt/format.h>

namespace clutterpick::app {
namespace {

std::string Duration(double seconds) {
  const long s = std::lround(seconds);
  if (s >= 3600) return fmt::format("{}:{:02d}:{:02d}", s / 3600, s / 60 % 60, s % 60);
  return fmt::format("{}:{:02d}", s / 60, s % 60);
}

}  // namespace

Progress::Progress(std::string label, std::string unit, long total, bool quiet)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      quiet_(quiet),
      terminal_(isatty(fileno(stderr)) != 0) {}

Progress::~Progress() {
  if (terminal_ && printed_) std::fprintf(stderr, "\n");
}

void Progress::Update(long done, const std::string& detail) {
  if (quiet_) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (first_done_ < 0) {
    // The first report tells what this run found done already (a resumed file): the rate
    // counts only what it does itself.
    first_done_ = done;
    start_ = std::chrono::steady_clock::now();
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const long made = done - first_done_;
  std::string line = fmt::format("{}: {}/{} {}", label_, done, total_, unit_);
  if (made > 0 && elapsed_s > 0.0) {
    const double rate = made / elapsed_s;
    line += fmt::format(", {:.3g}/s, {} left", rate, Duration((total_ - done) / rate));
  }
  if (!detail.empty()) line += "; " + detail;
  if (terminal_) {
    std::fprintf(stderr, "\r%s\x1b[K", line.c_str());  // erase what a longer line left
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
  printed_ = true;
}

}  // namespace clutterpick::app
