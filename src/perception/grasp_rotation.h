#pragma once

// The base map turned into the gripper's frame: which base cell each cell of the rotated map
// samples at a closing direction, as tables kept for the directions asked most.

#include <cstdint>
#include <vector>

#include "grasp_maps.h"

namespace clutterpick::perception::grasp {

// The rows and columns of the rotated map that the search fills and reads.
struct Band {
  int row_lo = 0, row_hi = -1, col_lo = 0, col_hi = -1;
  int cols() const { return col_hi - col_lo + 1; }
};

class SampleTables {
 public:
  // Which base cell (row-major, -1 outside the base map) each cell of `band` samples at closing
  // direction `yaw`, [row - row_lo][col - col_lo]. Valid until the next call.
  const int32_t* Get(const Layout& layout, double yaw, const Band& band);

 private:
  struct Entry {
    double yaw = 0.0;
    double cell_m = 0.0;
    int half_base = 0, half_rotated = 0;
    Band band;
    long uses = 0;
    std::vector<int32_t> index;
  };
  // The entry `Get` fills for a direction not kept.
  Entry& Replace();

  std::vector<Entry> entries_;
  long misses_ = 0;
};

}  // namespace clutterpick::perception::grasp
