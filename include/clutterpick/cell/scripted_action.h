#pragma once

#include <optional>
#include <string>
#include <vector>

#include "clutterpick/cell/hands.h"
#include "clutterpick/core/action.h"

namespace clutterpick::cell {

// An action as a user or a script writes it: core::Action's text, and for remove and grasp
// optionally the gripper's pose, "remove b2 at X Y YAW OPENING" / "grasp at X Y YAW OPENING"
// (jaw centre x, y in m, closing direction in rad, opening in m). `run --json` prints every
// action taken in this form, with the pose perception chose, so that `simulate --do` replays an
// episode exactly; without a pose the world closes the gripper across the box's true pose.
struct ScriptedAction {
  core::Action action;
  std::optional<GraspPose> pose;  // remove and grasp only
};

// Throws core::InputError(source, text, problem) on a malformed action or pose.
ScriptedAction ParseScriptedAction(const std::string& text, const std::vector<std::string>& ids,
                                   const std::string& source);
// Numbers in the shortest form that reads back to the same double, so a replay is exact.
std::string FormatScriptedAction(const ScriptedAction& action, const std::vector<std::string>& ids);

}  // namespace clutterpick::cell
