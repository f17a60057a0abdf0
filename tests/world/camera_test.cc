#include "clutterpick/world/world.h"

#include <cmath>

#include <gtest/gtest.h>

#include "clutterpick/cell/camera.h"

namespace clutterpick::world {
namespace {

using core::Vec3;
using namespace cell;

core::Scene OneBoxScene(double height) {
  core::Scene scene;
  scene.name = "camera";
  scene.target = "t";
  core::Box box;
  box.id = "t";
  box.size = {0.12, 0.08, height};
  box.pos = {0.05, -0.03, 0.5 * height};
  scene.objects = {box};
  core::Box other = box;
  other.id = "b";
  other.pos = {-0.15, 0.1, 0.5 * height};
  scene.objects.push_back(other);
  return scene;
}

TEST(CameraTest, IntrinsicsProjectAndUnprojectConsistently) {
  const CameraIntrinsics k = CameraIntrinsics::FromConfig(CameraConfig{});
  // 69 x 54 degrees over 640 x 480 pixels.
  EXPECT_NEAR(k.fx, 320.0 / std::tan(34.5 * M_PI / 180), 1e-9);
  const Vec3 point(0.1, -0.07, 0.03);
  const core::Vec2 pixel = k.Project(point);
  EXPECT_GT(pixel.x(), k.cx);  // +x is to the right
  EXPECT_GT(pixel.y(), k.cy);  // -y is down the image
  const Vec3 back = k.Unproject(pixel.x(), pixel.y(), k.camera_height_m - point.z());
  EXPECT_NEAR((back - point).norm(), 0.0, 1e-12);
}

TEST(CameraTest, DepthAtABoxTopIsTheCameraHeightMinusTheTopWithinNoise) {
  for (double height : {0.03, 0.06}) {
    World world(OneBoxScene(height));
    ASSERT_TRUE(world.Settle().stable);
    core::Rng rng(5);
    const RgbdImage image = world.Render(rng);
    ASSERT_EQ(image.width(), 640);
    ASSERT_EQ(image.height(), 480);
    const double top = world.TrueState().objects[0].Top();
    const core::Vec2 pixel = image.intrinsics.Project(Vec3(0.05, -0.03, top));
    const int u = static_cast<int>(pixel.x());
    const int v = static_cast<int>(pixel.y());
    const double expected = image.intrinsics.camera_height_m - top;
    const double sigma = DepthNoiseSigma(world.config().cell.camera, expected);
    // 3 sigma of the noise plus half a quantum.
    EXPECT_NEAR(image.Depth(u, v), expected, 3 * sigma + 0.5e-4);
    // Averaging a 9 x 9 patch beats the noise down: within 3 sigma / 9.
    double sum = 0;
    for (int dv = -4; dv <= 4; ++dv) {
      for (int du = -4; du <= 4; ++du) sum += image.Depth(u + du, v + dv);
    }
    EXPECT_NEAR(sum / 81, expected, 3 * sigma / 9 + 0.5e-4);
    // The target shows the target's colour; the table shows the table's.
    EXPECT_EQ(image.Color(u, v), kTargetColor);
    const core::Vec2 table_pixel = image.intrinsics.Project(Vec3(0.2, -0.2, 0.0));
    const int tu = static_cast<int>(table_pixel.x());
    const int tv = static_cast<int>(table_pixel.y());
    EXPECT_EQ(image.Color(tu, tv), kTableColor);
    EXPECT_NEAR(image.Depth(tu, tv), image.intrinsics.camera_height_m,
                3 * DepthNoiseSigma(world.config().cell.camera, 1.0) + 0.5e-4);
    // Beyond the table's edge the camera sees the floor, 0.75 m further down.
    EXPECT_EQ(image.Color(2, 240), kFloorColor);
  }
}

TEST(CameraTest, IdenticalSeedsGiveIdenticalImagesAndOthersDiffer) {
  World world(OneBoxScene(0.04));
  world.Settle();
  core::Rng a(11), b(11), c(12);
  const RgbdImage ia = world.Render(a);
  const RgbdImage ib = world.Render(b);
  const RgbdImage ic = world.Render(c);
  EXPECT_EQ(ia.depth_m, ib.depth_m);
  EXPECT_EQ(ia.rgb, ib.rgb);
  EXPECT_NE(ia.depth_m, ic.depth_m);
}

TEST(CameraTest, DepthIsQuantised) {
  World world(OneBoxScene(0.04));
  world.Settle();
  core::Rng rng(1);
  const RgbdImage image = world.Render(rng);
  for (int v = 0; v < image.height(); v += 37) {
    for (int u = 0; u < image.width(); u += 41) {
      const double steps = image.Depth(u, v) / 1e-4;
      EXPECT_NEAR(steps, std::round(steps), 1e-2);
    }
  }
}

}  // namespace
}  // namespace clutterpick::world
