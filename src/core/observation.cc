#include "clutterpick/core/observation.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

namespace clutterpick::core {

int ColorDistance(const Rgb& a, const Rgb& b) {
  int worst = 0;
  for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int{a[c]} - int{b[c]}));
  return worst;
}

std::array<int, 2> ObservationGrid::Cell(const Vec2& center) const {
  return {static_cast<int>(std::lround(center.x() / grid_m)),
          static_cast<int>(std::lround(center.y() / grid_m))};
}

int ObservationGrid::YawBin(double yaw) const {
  // Bins centred on multiples of pi / yaw_bins, so that the common axis-aligned yaw sits in the
  // middle of bin 0 instead of on a boundary where camera noise would flip it.
  const double width = std::numbers::pi / yaw_bins;
  const int bin = static_cast<int>(std::lround(WrapHalfTurn(yaw) / width));
  return ((bin % yaw_bins) + yaw_bins) % yaw_bins;
}

const ObservedBox* Observation::FindColor(const Rgb& color) const {
  for (const ObservedBox& box : boxes) {
    if (box.color == color) return &box;
  }
  return nullptr;
}

}  // namespace clutterpick::core
