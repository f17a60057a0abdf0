#pragma once

// The maps the grasp search reads (docs/perception.md, "Graspability"): their geometry, and the
// axis-aligned base map of cell classes around the object, filled by a classifier of table-plane
// points (an image) or from a height map of a state's boxes.

#include <cstdint>
#include <functional>
#include <vector>

#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/state.h"
#include "clutterpick/perception/graspability.h"

namespace clutterpick::perception::grasp {

// The maps' geometry: an axis-aligned base map of (2 half_base + 1)^2 cells around `center`,
// resampled per orientation into a rotated map of (2 half_rotated + 1)^2 cells.
struct Layout {
  core::Vec2 center = core::Vec2::Zero();
  double cell_m = 0.0;
  int half_base = 0;
  int half_rotated = 0;
  // Every cell of the object lies within this many columns of the centre (a state's boxes
  // are exact rectangles; an image's segmentation is bounded only by the map).
  int object_reach = 0;
  int n_base() const { return 2 * half_base + 1; }
  int n() const { return 2 * half_rotated + 1; }
};

// How far the search reaches, in cells: the blur's half-width, the window of gripper centres
// around the map's centre (with the blur), half a finger's width (with its margin), and so the
// band of rows above and below the centre row that the masks read.
struct Reach {
  int blur_half = 0;
  int center_reach = 0;
  int finger_pad_half = 0;
  int band() const { return center_reach + finger_pad_half; }
};

// Each takes the gripper searched for and the search's parameters.
Reach ReachCells(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                 double cell_m);
// How many columns either side of the rotated map's centre the search reads.
int ColumnHalf(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
               const Layout& layout);
// The layout around `center` for an object within `radius_m` of it, at `cell_m` cells.
Layout MakeLayout(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                  const core::Vec2& center, double radius_m, double cell_m);

// The base map (n_base^2 cells, row-major) of `classify` at every cell centre.
void ClassifyInto(const std::function<uint8_t(const core::Vec2&)>& classify, const Layout& layout,
                  std::vector<uint8_t>* base);

// A height map of a state's boxes on the base map's cells, and the buffers that paint it.
struct StateMap {
  std::vector<float> height;  // [j * n_base + i]: the highest top over the cell, -1 where none
  std::vector<int> top_box;   // the box of that top, -1 where none
  std::vector<int> order;     // the present boxes, lowest first
};

// Paints the present boxes of `state`, lowest first, into the square [lo_cell, hi_cell]^2 of
// the base map (the rest of `map` is left as it was).
void PaintBoxes(const core::State& state, const Layout& layout, int lo_cell, int hi_cell,
                StateMap* map);

// The base map (zero outside the painted square): kCellObject where `object` is the highest
// box, kCellCollision where another box's top is above `level_m`.
void Binarise(const StateMap& map, const Layout& layout, int object, double level_m, int lo_cell,
              int hi_cell, std::vector<uint8_t>* base);

}  // namespace clutterpick::perception::grasp
