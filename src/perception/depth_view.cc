#include "clutterpick/perception/depth_view.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace clutterpick::perception {

using core::Vec3;

DepthView::DepthView(const cell::RgbdImage& image, double noise_sigma_at_1m_m,
                     double surface_tolerance_m)
    : image_(image),
      noise_sigma_at_1m_m_(noise_sigma_at_1m_m),
      surface_tolerance_m_(surface_tolerance_m),
      points_(static_cast<size_t>(std::max(0, image.width())) * std::max(0, image.height()),
              Vec3::Zero()) {
  if (image.width() < 0 || image.height() < 0 || image.depth_m.size() != points_.size() ||
      image.rgb.size() != 3 * points_.size()) {
    throw std::invalid_argument(
        fmt::format("RGB-D frame of {} x {} pixels has {} depth and {} colour values",
                    image.width(), image.height(), image.depth_m.size(), image.rgb.size()));
  }
  for (int v = 0; v < height(); ++v) {
    for (int u = 0; u < width(); ++u) {
      const int pixel = v * width() + u;
      if (Valid(pixel)) points_[pixel] = intrinsics().Unproject(u + 0.5, v + 0.5, Depth(pixel));
    }
  }
}

core::Rgb DepthView::Color(int pixel) const {
  const size_t i = 3 * static_cast<size_t>(pixel);
  return {image_.rgb[i], image_.rgb[i + 1], image_.rgb[i + 2]};
}

double DepthView::Sigma(double depth_m) const { return noise_sigma_at_1m_m_ * depth_m * depth_m; }

double DepthView::Tolerance(double depth_m) const {
  return std::max(surface_tolerance_m_, 3.0 * Sigma(depth_m));
}

Vec3 DepthView::RayOnPlane(double u, double v, const Vec3& plane) const {
  // Camera centre o = (0, 0, H), ray o + t d with d_z = -1:  H - t = a (t dx) + b (t dy) + c.
  const Vec3 d = intrinsics().RayDirection(u, v);
  const double h = intrinsics().camera_height_m;
  const double t = (h - plane.z()) / (1.0 + plane.x() * d.x() + plane.y() * d.y());
  return Vec3(0.0, 0.0, h) + t * d;
}

Look DepthView::LookAt(const Vec3& point) const {
  const double depth = intrinsics().camera_height_m - point.z();
  if (depth <= 0.0) return {Seen::kOutside, -1};
  const core::Vec2 uv = intrinsics().Project(point);
  const int u = static_cast<int>(std::floor(uv.x()));
  const int v = static_cast<int>(std::floor(uv.y()));
  if (u < 0 || v < 0 || u >= width() || v >= height()) return {Seen::kOutside, -1};
  const int pixel = v * width() + u;
  if (!Valid(pixel)) return {Seen::kFree, pixel};
  const double measured = Depth(pixel);
  const double tolerance = Tolerance(depth);
  if (measured < depth - tolerance) return {Seen::kHidden, pixel};
  if (measured > depth + tolerance) return {Seen::kFree, pixel};
  return {Seen::kSurface, pixel};
}

}  // namespace clutterpick::perception
