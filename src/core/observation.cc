#include "clutterpick/core/observation.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace clutterpick::core {

std::array<int, 2> ObservationGrid::Cell(const Vec2& center) const {
  return {static_cast<int>(std::lround(center.x() / grid_m)),
          static_cast<int>(std::lround(center.y() / grid_m))};
}

int ObservationGrid::YawBin(double yaw) const {
  // [-pi/2, pi/2) onto [0, pi), then equal bins.
  const double turn = WrapHalfTurn(yaw) + 0.5 * std::numbers::pi;
  const int bin = static_cast<int>(std::floor(turn / std::numbers::pi * yaw_bins));
  return std::clamp(bin, 0, yaw_bins - 1);
}

const ObservedBox* Observation::FindColor(const Rgb& color) const {
  for (const ObservedBox& box : boxes) {
    if (box.color == color) return &box;
  }
  return nullptr;
}

}  // namespace clutterpick::core
