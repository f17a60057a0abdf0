#include "clutterpick/cell/scripted_action.h"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "clutterpick/core/error.h"

namespace clutterpick::cell {
namespace {

constexpr const char* kPoseUsage =
    "expected \"at X Y YAW OPENING\" after the action: the gripper's centre (m), closing "
    "direction (rad) and opening (m)";

double Number(const std::string& word, const std::string& text, const std::string& source) {
  size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(word, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != word.size() || !std::isfinite(value)) {
    throw core::InputError(source, text,
                           fmt::format("\"{}\" is not a number; {}", word, kPoseUsage));
  }
  return value;
}

}  // namespace

ScriptedAction ParseScriptedAction(const std::string& text, const std::vector<std::string>& ids,
                                   const std::string& source) {
  const size_t at = text.find(" at ");
  ScriptedAction scripted{core::ParseAction(text.substr(0, at), ids, source), std::nullopt};
  if (at == std::string::npos) return scripted;
  if (std::holds_alternative<core::Slide>(scripted.action)) {
    throw core::InputError(source, text, "a slide takes no gripper pose");
  }
  std::vector<std::string> words;
  std::istringstream in(text.substr(at + 4));
  for (std::string word; in >> word;) words.push_back(word);
  if (words.size() != 4) throw core::InputError(source, text, kPoseUsage);
  GraspPose pose;
  pose.center = {Number(words[0], text, source), Number(words[1], text, source)};
  pose.closing_yaw = Number(words[2], text, source);
  pose.opening_m = Number(words[3], text, source);
  if (pose.opening_m <= 0.0 || pose.opening_m > 0.3) {
    throw core::InputError(source, text,
                           fmt::format("the opening must be in (0, 0.3] m, got \"{}\"", words[3]));
  }
  scripted.pose = pose;
  return scripted;
}

std::string FormatScriptedAction(const ScriptedAction& action,
                                 const std::vector<std::string>& ids) {
  std::string text = core::FormatAction(action.action, ids);
  if (action.pose && !std::holds_alternative<core::Slide>(action.action)) {
    const GraspPose& p = *action.pose;
    text += fmt::format(" at {} {} {} {}", p.center.x(), p.center.y(), p.closing_yaw, p.opening_m);
  }
  return text;
}

}  // namespace clutterpick::cell
