#include "grasp_score.h"

#include <algorithm>
#include <cmath>

namespace clutterpick::perception::grasp {

void MakeKernel(int blur_half, double cell_m, double sigma_m, std::vector<float>* kernel) {
  kernel->resize(2 * blur_half + 1);
  double total = 0.0;
  for (int k = -blur_half; k <= blur_half; ++k) {
    const double x = k * cell_m / sigma_m;
    (*kernel)[k + blur_half] = static_cast<float>(std::exp(-0.5 * x * x));
    total += (*kernel)[k + blur_half];
  }
  for (float& k : *kernel) k = static_cast<float>(k / total);
}

void BlurScored(const Window& window, int blur_half, ScoreMaps* maps) {
  // The rows' blur in the scored columns, then the columns' blur at the scored centres. Only
  // values made here are read: no clearing. A row or column window with nothing graspable
  // blurs to zero.
  const int ww = window.ww(), wh = window.wh();
  const int i0 = window.scored_i0, i1 = window.scored_i1;
  const std::vector<float>& kernel = maps->kernel;
  const std::vector<uint8_t>& row_any = maps->row_any;
  maps->row_blurred.resize(maps->graspable.size());
  const int blurred_j0 = std::max(0, window.scored_j0 - blur_half);
  const int blurred_j1 = std::min(wh - 1, window.scored_j1 + blur_half);
  for (int j = blurred_j0; j <= blurred_j1; ++j) {
    float* __restrict out = maps->row_blurred.data() + j * ww;
    std::fill(out + i0, out + i1 + 1, 0.0f);
    if (!row_any[j]) continue;
    // Tap by tap over the row, so that the loop over cells vectorises; each cell still sums
    // its taps in order.
    const float* __restrict row = maps->graspable.data() + j * ww;
    for (int d = -blur_half; d <= blur_half; ++d) {
      const float weight = kernel[d + blur_half];
      const int from = std::max(i0, -d), to = std::min(i1, ww - 1 - d);
      for (int i = from; i <= to; ++i) out[i] += weight * row[i + d];
    }
  }
  maps->blurred.resize(maps->graspable.size());
  for (int j = window.scored_j0; j <= window.scored_j1; ++j) {
    float* __restrict out = maps->blurred.data() + j * ww;
    std::fill(out + i0, out + i1 + 1, 0.0f);
    const int near0 = std::max(0, j - blur_half), near1 = std::min(wh - 1, j + blur_half);
    if (std::find(row_any.begin() + near0, row_any.begin() + near1 + 1, 1) ==
        row_any.begin() + near1 + 1) {
      continue;
    }
    for (int d = std::max(-blur_half, -j); d <= std::min(blur_half, wh - 1 - j); ++d) {
      const float weight = kernel[d + blur_half];
      const float* __restrict row = maps->row_blurred.data() + (j + d) * ww;
      for (int i = i0; i <= i1; ++i) out[i] += weight * row[i];
    }
  }
}

Centre BestCentre(const ScoreMaps& maps, const Window& window, const Layout& layout,
                  double max_offset_m) {
  // A jaw closing far from the top's centre (a pinch at a corner) scores on masks alone but
  // twists the box out of the fingers.
  const double limit_sq = max_offset_m * max_offset_m;
  const int ww = window.ww();
  Centre best;
  double best_ranked = 1e-9;
  for (int cj = window.scored_j0; cj <= window.scored_j1; ++cj) {
    for (int ci = window.scored_i0; ci <= window.scored_i1; ++ci) {
      const double du = (ci + window.wi0 - layout.half_rotated) * layout.cell_m;
      const double dv = (cj + window.wj0 - layout.half_rotated) * layout.cell_m;
      const double off_sq = du * du + dv * dv;
      if (off_sq > limit_sq) continue;
      const int c = cj * ww + ci;
      const double ranked = maps.blurred[c] - 1e-3 * off_sq / limit_sq;
      if (ranked > best_ranked) {
        best_ranked = ranked;
        best.score = maps.blurred[c];
        best.cell = c;
      }
    }
  }
  best.score = std::min(1.0, best.score);
  return best;
}

}  // namespace clutterpick::perception::grasp
