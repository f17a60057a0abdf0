#pragma once

// The gripper's masks slid over the rotated map (docs/perception.md, "Graspability"): the
// contact mask (the band between the pads, which must hold the object) and the two finger
// footprints (which must be free), tested at every centre of a window through integral images;
// and the fingers against the object's own top, exactly.

#include <array>
#include <cstdint>
#include <vector>

#include "grasp_maps.h"
#include "grasp_rotation.h"

namespace clutterpick::perception::grasp {

// Mask extents in cells, measured from the gripper's centre along its closing axis (x') and
// across it (y'). A cell belongs to a mask when its centre lies inside.
struct MaskCells {
  int pad_half = 0;           // rows either side of the centre row under the pads
  int finger_pad_half = 0;    // ... under a finger grown by its margin
  int min_contact_cells = 0;  // object cells the contact mask must hold
};
MaskCells MakeMaskCells(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                        double cell_m);

// One opening's mask extents along x', in cells from the centre.
struct OpeningCells {
  double half_opening_m = 0.0;
  int contact_half = 0;  // the contact mask spans [-contact_half, contact_half]
  int finger_in = 0;     // each finger spans [finger_in, finger_out] from the centre
  int finger_out = 0;
};
OpeningCells MakeOpeningCells(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                              double opening_m, double cell_m);

// The object's cells' bounds in the rotated map (i_hi < 0: none).
struct CellBounds {
  int i_lo, i_hi, j_lo, j_hi;
};

// The window of gripper centres tested, [wi0, wi1] x [wj0, wj1] of the rotated map, and within it
// (window coordinates) the centres that can be scored.
struct Window {
  int wi0, wi1, wj0, wj1;
  int scored_i0, scored_i1, scored_j0, scored_j1;
  int ww() const { return wi1 - wi0 + 1; }
  int wh() const { return wj1 - wj0 + 1; }
  bool empty() const { return wi0 > wi1 || wj0 > wj1; }
};
// The window: the object's cells near the top's centre, and the blur around them; scored are
// the centres within max_center_offset_m of the centre (a cell more, against rounding).
Window MakeWindow(const GraspabilityConfig& config, const Layout& layout, const Reach& reach,
                  const CellBounds& object);

// The rotated map of one closing direction and what the masks read of it; buffers reused.
struct RotatedMap {
  std::vector<uint8_t> cells;                    // n x n, row-major; only the band is filled
  std::vector<int> object_sum, collision_sum;    // integral images, (n + 1)^2
  std::vector<int> band_object, band_collision;  // per row of centres: RowsDifference
  std::vector<double> own_lo, own_hi;            // per row of centres: the object's span ...
  std::vector<uint8_t> own_in_band;              // ... when it reaches between the pads
};

// Fills the band of `map` from `base` through `sample` (SampleTables::Get) and returns the
// object's cells' bounds.
CellBounds RotateBand(const std::vector<uint8_t>& base, const int32_t* sample, int n,
                      const Band& band, RotatedMap* map);

// The integral images of the band, and per row of the window's centres their differences over
// the pads' rows (the object) and the fingers' rows (collisions).
void SumMasks(int n, const Band& band, const Window& window, const MaskCells& masks,
              RotatedMap* map);

// Per row of centres, the span along x' of the object's own top between the pads' edges, with
// the gripper's frame (ax, ay) at `center`. `whole_box`: the fingers must clear the whole top
// (a jaw far off the box's sides meets it at two corners and turns it as it closes).
void OwnTopSpans(const core::OrientedRect& own_top, const Layout& layout, const core::Vec2& ax,
                 const core::Vec2& ay, double pad_width_m, bool whole_box, const Band& band,
                 RotatedMap* map);

// The binary graspable map of one opening over the window (ww x wh, 1 where the masks pass and
// the fingers clear the object's top) and per window row whether any centre passed; false when
// none did.
bool MarkGraspable(const RotatedMap& map, const Layout& layout, const Window& window,
                   const MaskCells& masks, const OpeningCells& opening,
                   std::vector<float>* graspable, std::vector<uint8_t>* row_any);

}  // namespace clutterpick::perception::grasp
