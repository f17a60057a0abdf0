#pragma once

#include <string>

#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/world/world.h"

namespace clutterpick::scenario {

// How far the boxes of a scene left alone in the world moved from the scene's poses.
struct Drift {
  double max_shift_m = 0.0;   // largest centre displacement of any box
  double max_tilt_deg = 0.0;  // largest tilt of any box from upright
  int worst_object = -1;      // State index of the box that moved most
  bool fault = false;         // the simulation faulted (a fault counts as unstable)
};

// Builds the world for `scene`, runs it `seconds` with the hands parked and nothing touching
// the boxes, and measures every box against its pose in the file.
Drift LeaveAlone(const core::Scene& scene, double seconds, const world::WorldConfig& config = {});

// One box resting on the table at a random place and yaw, wholly over the table: edges
// 4-14 x 4-12 x 2-7 cm, 0.2 kg, friction 0.5. It is the scene's target.
core::Scene LoneBox(core::Rng& rng, const std::string& name, const core::Table& table = {});

// A board wider than the gripper opens both ways (0.18-0.22 x 0.15-0.18 x 0.02-0.03 m) resting
// across two boxes of the same height side by side, its centre over the neighbour "n" and its
// other end on the target "t".
core::Scene BoardAcrossTwo(core::Rng& rng, const std::string& name);

}  // namespace clutterpick::scenario
