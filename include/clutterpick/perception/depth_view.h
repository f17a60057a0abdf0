#pragma once

#include <vector>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/rectangle.h"

namespace clutterpick::perception {

// What the camera says about a point of the table frame.
enum class Seen {
  kOutside,  // the point projects outside the image
  kFree,     // the ray passes through the point and hits something farther: empty space
  kSurface,  // the ray hits a surface at the point (within the depth tolerance)
  kHidden,   // the ray hits something nearer: the point is hidden from the camera
};

struct Look {
  Seen seen = Seen::kOutside;
  int pixel = -1;  // row-major pixel index of the ray, or -1 when outside
};

// An RGB-D frame with every pixel's hit point in the table frame and the one question every
// later stage asks of it: is this 3-D point empty, on a surface, or hidden? Asking the image
// (instead of an orthographic height map) keeps the perspective of a camera 1 m above a 0.6 m
// table honest: a tall box hides a band of what lies beyond it.
class DepthView {
 public:
  // `noise_sigma_at_1m_m` is the camera's depth noise; a point is on a surface when its depth
  // is within max(`surface_tolerance_m`, 3 sigma) of the measured one. The view keeps a
  // reference to `image`, which must outlive it. Throws std::invalid_argument when the image's
  // buffers do not match its size.
  DepthView(const cell::RgbdImage& image, double noise_sigma_at_1m_m,
            double surface_tolerance_m = 0.003);

  const cell::RgbdImage& image() const { return image_; }
  const cell::CameraIntrinsics& intrinsics() const { return image_.intrinsics; }
  int width() const { return image_.width(); }
  int height() const { return image_.height(); }
  int pixel_count() const { return width() * height(); }

  bool Valid(int pixel) const { return image_.depth_m[pixel] > 0.0f; }
  float Depth(int pixel) const { return image_.depth_m[pixel]; }
  // The table-frame point the ray through the pixel's centre hit (valid pixels only).
  const core::Vec3& Point(int pixel) const { return points_[pixel]; }
  core::Rgb Color(int pixel) const;
  // Depth noise standard deviation at `depth_m`.
  double Sigma(double depth_m) const;
  double Tolerance(double depth_m) const;

  // Where the ray through image point (u, v) (continuous pixel coordinates) meets the plane
  // z = a x + b y + c given as (a, b, c).
  core::Vec3 RayOnPlane(double u, double v, const core::Vec3& plane) const;

  Look LookAt(const core::Vec3& point) const;

 private:
  const cell::RgbdImage& image_;
  double noise_sigma_at_1m_m_;
  double surface_tolerance_m_;
  std::vector<core::Vec3> points_;
};

}  // namespace clutterpick::perception
