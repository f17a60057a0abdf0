#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "clutterpick/core/observation.h"
#include "clutterpick/core/rectangle.h"

namespace clutterpick::cell {

// A top-down RGB-D camera like the RealSense SR305 (docs/architecture.md).
struct CameraConfig {
  int width = 640;
  int height = 480;
  double fov_x_deg = 69.0;
  double fov_y_deg = 54.0;
  double height_m = 1.0;               // optical centre above the table centre, looking down
  double noise_sigma_at_1m_m = 0.001;  // depth noise grows with depth squared, as in stereo
  double quantum_m = 1e-4;             // depth quantisation
};

using core::Rgb;

// Every box is printed cardboard of one flat colour; the target's colour is known to the robot.
inline constexpr Rgb kTargetColor{220, 30, 30};
inline constexpr Rgb kTableColor{150, 150, 150};
inline constexpr Rgb kFloorColor{60, 60, 60};
// Colour of object `state_index` (0 is the target).
Rgb ObjectColor(int state_index);

// Pinhole intrinsics of the camera; the image's +u axis is the table's +x and its +v axis
// (rows going down) is the table's -y.
struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  double camera_height_m = 0;

  static CameraIntrinsics FromConfig(const CameraConfig& config);
  // Unnormalised ray direction through pixel (u, v) with a z component of -1.
  core::Vec3 RayDirection(double u, double v) const;
  // The point at optical depth `depth_m` through pixel (u, v), in the table frame.
  core::Vec3 Unproject(double u, double v, double depth_m) const;
  // Pixel coordinates of a table-frame point.
  core::Vec2 Project(const core::Vec3& point) const;
};

// One RGB-D frame. Depth is the distance along the optical axis (m); 0 where nothing was hit.
struct RgbdImage {
  CameraIntrinsics intrinsics;
  std::vector<float> depth_m;  // height x width, row-major
  std::vector<uint8_t> rgb;    // height x width x 3, row-major

  int width() const { return intrinsics.width; }
  int height() const { return intrinsics.height; }
  float Depth(int u, int v) const { return depth_m[static_cast<size_t>(v) * width() + u]; }
  Rgb Color(int u, int v) const;
};

// Standard deviation of the depth noise at `depth_m`.
double DepthNoiseSigma(const CameraConfig& config, double depth_m);

}  // namespace clutterpick::cell
