#include "clutterpick/core/action.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

#include "clutterpick/core/error.h"

namespace clutterpick::core {
namespace {

int IndexOf(const std::vector<std::string>& ids, const std::string& id, const std::string& text,
            const std::string& source) {
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == id) return static_cast<int>(i);
  }
  throw InputError(source, text, fmt::format("no object with id \"{}\"", id));
}

Vec2 ComputedDirectionVector(int direction) {
  const double angle = direction * (2.0 * std::numbers::pi / kSlideDirections);
  return {std::cos(angle), std::sin(angle)};
}

// The planner asks for these in its inner loop: the 16 directions' vectors and angles, computed
// once.
struct DirectionTable {
  Vec2 vector[kSlideDirections];
  double angle[kSlideDirections];
  DirectionTable() {
    for (int d = 0; d < kSlideDirections; ++d) {
      vector[d] = ComputedDirectionVector(d);
      angle[d] = std::atan2(vector[d].y(), vector[d].x());
    }
  }
};
const DirectionTable& Directions() {
  static const DirectionTable table;
  return table;
}

}  // namespace

Vec2 SlideDirectionVector(int direction) {
  if (direction >= 0 && direction < kSlideDirections) return Directions().vector[direction];
  return ComputedDirectionVector(direction);
}

double SlideDirectionAngle(int direction) {
  if (direction >= 0 && direction < kSlideDirections) return Directions().angle[direction];
  const Vec2 d = SlideDirectionVector(direction);
  return std::atan2(d.y(), d.x());
}

std::string FormatAction(const Action& action, const std::vector<std::string>& ids) {
  if (const auto* slide = std::get_if<Slide>(&action)) {
    std::string text = fmt::format("slide {} {:g}", slide->direction, slide->distance_m);
    if (slide->support != kNoSupport) text += " " + ids.at(slide->support);
    return text;
  }
  if (const auto* remove = std::get_if<Remove>(&action)) return "remove " + ids.at(remove->object);
  return "grasp";
}

Action ParseAction(const std::string& text, const std::vector<std::string>& ids,
                   const std::string& source) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string word; in >> word;) words.push_back(word);
  const std::string usage = "expected \"slide DIR DIST [SUPPORT_ID]\", \"remove ID\" or \"grasp\"";
  if (words.empty()) throw InputError(source, text, usage);

  if (words[0] == "grasp" && words.size() == 1) return Grasp{};
  if (words[0] == "remove" && words.size() == 2) {
    const int object = IndexOf(ids, words[1], text, source);
    if (object == 0) throw InputError(source, text, "the target cannot be removed; use grasp");
    return Remove{object};
  }
  if (words[0] == "slide" && (words.size() == 3 || words.size() == 4)) {
    Slide slide;
    size_t used = 0;
    try {
      slide.direction = std::stoi(words[1], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != words[1].size() || slide.direction < 0 || slide.direction >= kSlideDirections) {
      throw InputError(source, text,
                       fmt::format("slide direction must be an integer in [0, {}], got \"{}\"",
                                   kSlideDirections - 1, words[1]));
    }
    try {
      slide.distance_m = std::stod(words[2], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != words[2].size() || !std::isfinite(slide.distance_m) || slide.distance_m <= 0.0 ||
        slide.distance_m > 0.3) {
      throw InputError(
          source, text,
          fmt::format("slide distance must be a number in (0, 0.3] m, got \"{}\"", words[2]));
    }
    if (words.size() == 4) {
      slide.support = IndexOf(ids, words[3], text, source);
      if (slide.support == 0) throw InputError(source, text, "the target cannot support itself");
    }
    return slide;
  }
  throw InputError(source, text, usage);
}

}  // namespace clutterpick::core
