#pragma once

#include <string>
#include <variant>
#include <vector>

#include "clutterpick/core/rectangle.h"

namespace clutterpick::core {

inline constexpr int kSlideDirections = 16;  // direction k points k * 22.5 degrees from +x
inline constexpr int kNoSupport = -1;
inline constexpr double kDefaultSlideDistanceM = 0.03;

// Slide the target along direction `direction` by `distance_m`, while the second hand holds
// object `support` (a State index, never 0) or nothing.
struct Slide {
  int direction = 0;
  double distance_m = kDefaultSlideDistanceM;
  int support = kNoSupport;
  bool operator==(const Slide&) const = default;
};

// Pick object `object` (a State index, never 0) out of the workspace.
struct Remove {
  int object = 1;
  bool operator==(const Remove&) const = default;
};

// Grasp and lift the target; ends an episode.
struct Grasp {
  bool operator==(const Grasp&) const = default;
};

using Action = std::variant<Slide, Remove, Grasp>;

// Unit vector of slide direction k in the table plane.
Vec2 SlideDirectionVector(int direction);
// Its angle from +x in (-pi, pi] (the angle of that vector, so the two always agree).
double SlideDirectionAngle(int direction);

// Text form used by the command line and reports: "slide 3 0.03 b1", "slide 3 0.03",
// "remove b2", "grasp". `ids` are object ids in State order (target first).
std::string FormatAction(const Action& action, const std::vector<std::string>& ids);
// Parses the text form; throws InputError(source, text, problem).
Action ParseAction(const std::string& text, const std::vector<std::string>& ids,
                   const std::string& source);

}  // namespace clutterpick::core
