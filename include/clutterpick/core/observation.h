#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "clutterpick/core/rectangle.h"

namespace clutterpick::core {

// Flat colour of a printed box as the RGB camera sees it.
using Rgb = std::array<uint8_t, 3>;

// The largest difference of one channel between two colours, in [0, 255].
int ColorDistance(const Rgb& a, const Rgb& b);

// The discretisation the planner branches on (docs/perception.md): centres on a grid of
// `grid_m` cells centred on the table origin, yaw modulo pi in `yaw_bins` equal bins centred on
// multiples of pi / yaw_bins (bin 0 holds yaws within 7.5 degrees of the x axis).
struct ObservationGrid {
  double grid_m = 0.02;
  int yaw_bins = 12;

  std::array<int, 2> Cell(const Vec2& center) const;
  int YawBin(double yaw) const;
};

// One box top seen by the camera: the oriented bounding box of its visible part.
struct ObservedBox {
  Vec2 center = Vec2::Zero();  // table plane (m)
  double yaw = 0.0;            // rad, in [-pi/2, pi/2)
  Vec2 size = Vec2::Zero();    // visible edge lengths along the box's own x and y (m)
  double top_z = 0.0;          // height of the top face at the centre (m)
  double visible_area_m2 = 0.0;
  bool is_target = false;
  Rgb color{0, 0, 0};  // identifies the box from one image to the next
  std::array<int, 2> grid{0, 0};
  int yaw_bin = 0;
};

// What one camera frame tells the planner (the paper's O): the visible boxes, the target's
// occlusion ratio and graspability.
struct Observation {
  std::vector<ObservedBox> boxes;
  int target = -1;                // index into `boxes`; -1 when the target is not visible
  double target_occlusion = 1.0;  // 1 - visible / known top area
  double target_graspability = 0.0;

  const ObservedBox* FindColor(const Rgb& color) const;
};

}  // namespace clutterpick::core
