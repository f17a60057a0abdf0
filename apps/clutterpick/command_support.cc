#include "command_support.h"

#include <algorithm>
#include <cstdio>

#include "clutterpick/core/error.h"

namespace clutterpick::app {

namespace fs = std::filesystem;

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

void CheckOutputDirectory(const std::string& dir, const std::string& flag) {
  if (fs::exists(dir) && !fs::is_directory(dir)) {
    throw core::InputError(flag, dir, "a file of that name is in the way of the output directory");
  }
}

void PrepareOutputFile(const std::string& file, const std::string& flag) {
  if (fs::is_directory(file)) {
    throw core::InputError(flag, file, "is a directory; give a file name");
  }
  const fs::path parent = fs::path(file).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
}

}  // namespace clutterpick::app
