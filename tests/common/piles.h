#pragma once

// The piles the tests share: each named for what it is, with what it is for. A scene (ids,
// masses) for tests that settle it in the world or let the agent see it; core::StateFromScene
// gives the planner's state of it (the target first). Every scene here passes
// core::ValidateSceneGeometry and, unless its comment says otherwise, settles stably.
#include <string>
#include <vector>

#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/core/state.h"

namespace clutterpick::test_piles {

// --- Building blocks ---------------------------------------------------------------------------

// A box of a scene by its centre: full edge lengths [sx, sy, sz] (m), centre [x, y, z] (m).
core::Box Box(const std::string& id, const core::Vec3& size, const core::Vec3& center,
              double yaw = 0.0);
// A box standing on `z_bottom_m` (the table: 0) at the table point `xy` (m).
core::Box BoxOn(const std::string& id, const core::Vec3& size, const core::Vec2& xy,
                double yaw = 0.0, double z_bottom_m = 0.0);
// A state's object by its centre [x, y, z] and full edge lengths [sx, sy, sz] (m).
core::ObjectState Object(double x, double y, double z, double sx, double sy, double sz,
                         double yaw = 0.0);
// A scene of `boxes` on the default 0.60 x 0.50 m table, the target's id "t", checked by
// core::ValidateSceneGeometry.
core::Scene Pile(const std::string& name, std::vector<core::Box> boxes);

// --- Named piles -------------------------------------------------------------------------------

// A lone 12 x 8 x 4 cm target at `xy`: graspable at once, nothing to move first.
core::Scene LoneTarget(const core::Vec2& xy = {0.0, 0.0}, double yaw = 0.0);

// The 12 x 8 x 4 cm target at (x, 0) with a 6 x 6 x 4 cm box on its +x half (3 cm off centre):
// 37.5% of its top covered, not graspable until the box goes; the box is small enough to
// remove. The table is 2.5 x 2 m, so that the pile may stand outside the camera's view (x beyond
// 0.69 m).
core::Scene BoxOnTarget(double x = 0.0);

// A board too wide for the jaws either way (20 x 17 x 3 cm) on the 10 x 10 x 4 cm target and a
// neighbour "n" of the same size 1 cm beside it, its centre 4 cm inside the neighbour and its
// other end 5 cm over the target (half of it covered). The board cannot be removed, the target
// cannot be grasped under it, and a slide of the target out from under it (towards -x) drags
// it along unless the other hand holds it.
core::Scene TargetUnderBoard();

// A 10 x 10 cm lid over the target's middle with a 4 x 4 cm block between them, wholly under
// the lid: the first image shows the target's two ends and the lid only; the block comes into
// view when the lid goes, and must go before the grasp.
core::Scene BlockUnderLid();

// The column of pile 197 of the random study, as generated: the target on the table, b1
// (13.8 x 11.6 cm) on it, b2 on b1, b3 (the highest) on b2 and b1. Only b3's top is clear and
// b1 stands on the target alone: taking the boxes down from the top (b3, b2, b1) frees the
// target in simple's four actions; a remove out of that order drops what stands on the box.
core::Scene Column197();

// A 20 cm board balanced on a 6 cm block by two 10 cm tall boxes on its ends, the target apart
// (20 cm away): removing either box tips the board (its load's centre 3 mm past the block's
// edge), while each box alone stands (as state: the target, the block, the board, the -x box,
// the +x box).
core::State CounterweightedBoard();

}  // namespace clutterpick::test_piles
