#pragma once

// The score of the graspable map (docs/perception.md, "Graspability"): blurred with a Gaussian
// so that a grasp surrounded by graspable positions (robust to position error) scores near 1,
// and the best centre near the top's centre.

#include <cstdint>
#include <vector>

#include "grasp_masks.h"

namespace clutterpick::perception::grasp {

// The graspable map of one opening and its blur over a window; buffers reused.
struct ScoreMaps {
  std::vector<float> graspable;  // ww x wh: 1 where the masks pass (MarkGraspable)
  std::vector<uint8_t> row_any;  // per row of `graspable`: whether any centre passed
  std::vector<float> row_blurred;
  std::vector<float> blurred;
  std::vector<float> kernel;  // the normalised Gaussian's 2 blur_half + 1 taps
};

// The blur's taps for cells of `cell_m` and a Gaussian of `sigma_m`, into `kernel`.
void MakeKernel(int blur_half, double cell_m, double sigma_m, std::vector<float>* kernel);

// The separable blur of `graspable` at the window's scored centres, into `blurred` (positions
// outside the window are not graspable). Only the scored centres' values are made.
void BlurScored(const Window& window, int blur_half, ScoreMaps* maps);

// The best scored centre within `max_offset_m` of the top's centre: its blurred value, capped
// at 1, and its index in the window (-1 and 0 when none scores). Equal scores: the centre
// nearest the top's centre.
struct Centre {
  double score = 0.0;
  int cell = -1;
};
Centre BestCentre(const ScoreMaps& maps, const Window& window, const Layout& layout,
                  double max_offset_m);

}  // namespace clutterpick::perception::grasp
