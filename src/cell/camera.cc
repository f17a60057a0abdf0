#include "clutterpick/cell/camera.h"

#include <cmath>
#include <numbers>

namespace clutterpick::cell {

Rgb ObjectColor(int state_index) {
  if (state_index == 0) return kTargetColor;
  // Distinct, saturated, far from the target's red and from the greys of the table and floor.
  static constexpr Rgb kPalette[] = {
      {40, 90, 220},  {40, 170, 60},   {230, 170, 20}, {150, 60, 200},
      {20, 180, 190}, {240, 120, 180}, {120, 80, 30},  {100, 200, 120},
      {30, 40, 120},  {200, 220, 60},  {90, 150, 250}, {180, 110, 250},
      {20, 110, 90},  {250, 200, 140}, {140, 140, 40}, {60, 230, 230}};
  return kPalette[(state_index - 1) % (sizeof(kPalette) / sizeof(kPalette[0]))];
}

CameraIntrinsics CameraIntrinsics::FromConfig(const CameraConfig& config) {
  CameraIntrinsics k;
  k.width = config.width;
  k.height = config.height;
  const double to_rad = std::numbers::pi / 180.0;
  k.fx = 0.5 * config.width / std::tan(0.5 * config.fov_x_deg * to_rad);
  k.fy = 0.5 * config.height / std::tan(0.5 * config.fov_y_deg * to_rad);
  k.cx = 0.5 * config.width;
  k.cy = 0.5 * config.height;
  k.camera_height_m = config.height_m;
  return k;
}

core::Vec3 CameraIntrinsics::RayDirection(double u, double v) const {
  return {(u - cx) / fx, -(v - cy) / fy, -1.0};
}

core::Vec3 CameraIntrinsics::Unproject(double u, double v, double depth_m) const {
  return core::Vec3(0.0, 0.0, camera_height_m) + depth_m * RayDirection(u, v);
}

core::Vec2 CameraIntrinsics::Project(const core::Vec3& point) const {
  const double depth = camera_height_m - point.z();
  return {cx + fx * point.x() / depth, cy - fy * point.y() / depth};
}

Rgb RgbdImage::Color(int u, int v) const {
  const size_t i = 3 * (static_cast<size_t>(v) * width() + u);
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

double DepthNoiseSigma(const CameraConfig& config, double depth_m) {
  return config.noise_sigma_at_1m_m * depth_m * depth_m;
}

}  // namespace clutterpick::cell
