#include "clutterpick/cell/hands.h"

#include <algorithm>
#include <numbers>

#include "clutterpick/core/hash.h"

namespace clutterpick::cell {

double PadDepth(const GripperConfig& gripper, double box_height_m) {
  return std::min(gripper.insertion_depth_m, 0.8 * box_height_m);
}

bool FitsJaws(const core::ObjectState& box, const GripperConfig& gripper) {
  return std::min(box.size.x(), box.size.y()) < gripper.max_opening_m;
}

std::optional<GraspPose> NominalGraspPoseOf(const core::ObjectState& box, const GripperConfig& g) {
  // Close across the narrower side when it fits, else across the wider one.
  const bool x_narrower = box.size.x() <= box.size.y();
  for (const bool across_x : {x_narrower, !x_narrower}) {
    const double width = across_x ? box.size.x() : box.size.y();
    const double opening = width + 2.0 * g.clearance_m;
    if (opening <= g.max_opening_m) {
      const double yaw = box.yaw + (across_x ? 0.0 : 0.5 * std::numbers::pi);
      return GraspPose{box.pos.head<2>(), yaw, opening};
    }
  }
  return std::nullopt;
}

uint64_t Fingerprint(const HandsConfig& hands) {
  // The lengths' bit patterns, in declaration order.
  uint64_t hash = core::kFnvOffsetBasis;
  const GripperConfig& g = hands.gripper;
  for (double v : {hands.fingertip_radius_m, g.max_opening_m, g.finger_thickness_m, g.pad_width_m,
                   g.pad_height_m, g.finger_height_m, g.clearance_m, g.insertion_depth_m}) {
    hash = core::HashMix(hash, v);
  }
  return hash;
}

}  // namespace clutterpick::cell
