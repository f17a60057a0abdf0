#pragma once

#include <stdexcept>
#include <string>

namespace clutterpick::core {

// Bad input met at a boundary: a file, a JSON document, a command-line flag, a model file.
// The message is one line, "SOURCE: PATH: PROBLEM", e.g.
//   "scenes/a.json: objects[3].size[1]: expected a number in [0.01, 0.4] m, got -0.1".
// `path` may be empty when the problem is the input as a whole.
class InputError : public std::runtime_error {
 public:
  InputError(std::string source, std::string path, std::string problem);

  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  std::string path_;
  std::string problem_;
};

}  // namespace clutterpick::core
