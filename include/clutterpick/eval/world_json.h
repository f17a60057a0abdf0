#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clutterpick/world/world.h"

// The world as `simulate --json` (and the Python module's World) reports it: metres and
// radians, with the units in the keys (docs/output-formats.md).
namespace clutterpick::eval {

// One box's pose; a box taken out of the workspace is marked removed and has no pose.
// `with_tilt` adds tilt_rad (the settled poses leave it out).
nlohmann::ordered_json ObjectPoseJson(const std::string& id, const world::ObjectReport& object,
                                      bool with_tilt);
// What one action did: ok, rejected, reason, fault, collapse, the boxes' translations and
// every box's pose after it. `ids` in State order.
nlohmann::ordered_json ActionResultJson(const std::string& action,
                                        const world::ActionResult& result,
                                        const std::vector<std::string>& ids);

}  // namespace clutterpick::eval
