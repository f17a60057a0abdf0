#include "world_impl.h"

namespace clutterpick::world {

RgbdImage World::Render(core::Rng& rng) const {
  const Impl& w = *impl_;
  RgbdImage image;
  image.intrinsics = CameraIntrinsics::FromConfig(w.config.cell.camera);
  const int width = image.width();
  const int height = image.height();
  image.depth_m.assign(static_cast<size_t>(width) * height, 0.0f);
  image.rgb.assign(static_cast<size_t>(width) * height * 3, 0);

  // Colour of every geom the camera can see.
  std::vector<Rgb> geom_color(w.m->ngeom, kFloorColor);
  for (int g = 0; g < w.m->ngeom; ++g) {
    for (int c = 0; c < 3; ++c) {
      geom_color[g][c] = static_cast<uint8_t>(std::lround(255.0 * w.m->geom_rgba[4 * g + c]));
    }
  }
  const mjtByte visible_groups[mjNGROUP] = {1, 1, 0, 0, 0, 0};  // boxes, table and floor
  const mjtNum origin[3] = {0.0, 0.0, w.config.cell.camera.height_m};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Vec3 ray = image.intrinsics.RayDirection(u + 0.5, v + 0.5);
      const double length = ray.norm();
      const mjtNum direction[3] = {ray.x() / length, ray.y() / length, ray.z() / length};
      int hit = -1;
      const mjtNum distance = mj_ray(w.m, w.d, origin, direction, visible_groups, 1, -1, &hit);
      const size_t pixel = static_cast<size_t>(v) * width + u;
      if (hit < 0 || distance < 0) continue;
      double depth = distance / length;  // along the optical axis
      depth += rng.Normal(0.0, DepthNoiseSigma(w.config.cell.camera, depth));
      depth = std::round(depth / w.config.cell.camera.quantum_m) * w.config.cell.camera.quantum_m;
      image.depth_m[pixel] = static_cast<float>(depth);
      for (int c = 0; c < 3; ++c) image.rgb[3 * pixel + c] = geom_color[hit][c];
    }
  }
  return image;
}

}  // namespace clutterpick::world
