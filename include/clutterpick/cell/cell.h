#pragma once

#include "clutterpick/cell/camera.h"
#include "clutterpick/cell/contacts.h"
#include "clutterpick/cell/hands.h"
#include "clutterpick/cell/rules.h"

namespace clutterpick::cell {

// The robot cell as every module sees it: the hands, the camera and the rules of the pile. The
// world simulates it; perception, the model and the planner reason about it.
struct CellConfig {
  HandsConfig hands;
  CameraConfig camera;
  GraspRule grasp;
  SupportTolerances support;
  CollapseRule collapse;
};

}  // namespace clutterpick::cell
