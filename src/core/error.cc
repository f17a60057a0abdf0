#include "clutterpick/core/error.h"

#include <fmt/format.h>

namespace clutterpick::core {
namespace {

std::string Compose(const std::string& source, const std::string& path,
                    const std::string& problem) {
  return path.empty() ? fmt::format("{}: {}", source, problem)
                      : fmt::format("{}: {}: {}", source, path, problem);
}

}  // namespace

InputError::InputError(std::string source, std::string path, std::string problem)
    : std::runtime_error(Compose(source, path, problem)),
      source_(std::move(source)),
      path_(std::move(path)),
      problem_(std::move(problem)) {}

}  // namespace clutterpick::core
