#include "clutterpick/perception/observation_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "clutterpick/core/rng.h"

namespace clutterpick::perception {
namespace {

using core::Vec2;
using core::Vec3;

// Whether the segment from `p` to the camera at (0, 0, camera_z) passes through the part of
// `box` above `plane_z`: a slab test in the box's frame, independent of the silhouettes.
bool RayHits(const core::ObjectState& box, const Vec3& p, double camera_z, double plane_z) {
  const Vec3 d = Vec3(0.0, 0.0, camera_z) - p;
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  const Vec3 rel = p - box.pos;
  const Vec3 o(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
  const Vec3 v(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const double lo_z = std::max(-0.5 * box.size.z(), plane_z - box.pos.z());
  const double lo[3] = {-0.5 * box.size.x(), -0.5 * box.size.y(), lo_z};
  const double hi[3] = {0.5 * box.size.x(), 0.5 * box.size.y(), 0.5 * box.size.z()};
  double t0 = 0.0, t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(v[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / v[a], tb = (hi[a] - o[a]) / v[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// The visible part of box i by casting a ray from every cell centre of the observation grid
// over its top (2 mm, coarser for a large top), pieces under `min_area` dropped.
PredictedBox CastVisible(const core::State& state, int i, double camera_z, double min_area) {
  const core::ObjectState& box = state.objects[i];
  const core::OrientedRect rect = box.Geometry().Footprint();
  const Vec2 size = 2.0 * rect.half_extent;
  double cell = 0.002;
  while ((size.x() / cell) * (size.y() / cell) > 12000.0) cell *= 1.25;
  const int nx = std::max(1, static_cast<int>(std::ceil(size.x() / cell)));
  const int ny = std::max(1, static_cast<int>(std::ceil(size.y() / cell)));
  const double cx = size.x() / nx, cy = size.y() / ny;
  std::vector<int> label(static_cast<size_t>(nx) * ny, -2);
  for (int j = 0; j < ny; ++j) {
    for (int k = 0; k < nx; ++k) {
      const Vec2 p = rect.center + (-0.5 * size.x() + (k + 0.5) * cx) * rect.AxisX() +
                     (-0.5 * size.y() + (j + 0.5) * cy) * rect.AxisY();
      bool hidden = false;
      for (int o = 0; o < state.size() && !hidden; ++o) {
        const core::ObjectState& other = state.objects[o];
        if (o == i || !other.present || other.Top() <= box.Top() + core::kAboveToleranceM) continue;
        hidden = RayHits(other, Vec3(p.x(), p.y(), box.Top()), camera_z, box.Top());
      }
      if (!hidden) label[j * nx + k] = -1;
    }
  }
  // Four-connected pieces by flood fill.
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  long kept = 0;
  for (int start = 0; start < nx * ny; ++start) {
    if (label[start] != -1) continue;
    std::vector<int> stack{start}, piece;
    label[start] = start;
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      piece.push_back(c);
      const int ci = c % nx, cj = c / nx;
      for (const auto& [ni, nj] :
           {std::pair{ci - 1, cj}, {ci + 1, cj}, {ci, cj - 1}, {ci, cj + 1}}) {
        if (ni < 0 || nj < 0 || ni >= nx || nj >= ny || label[nj * nx + ni] != -1) continue;
        label[nj * nx + ni] = start;
        stack.push_back(nj * nx + ni);
      }
    }
    if (piece.size() * cx * cy < min_area) continue;
    kept += static_cast<long>(piece.size());
    for (const int c : piece) {
      lo[0] = std::min(lo[0], -0.5 * size.x() + (c % nx) * cx);
      hi[0] = std::max(hi[0], -0.5 * size.x() + (c % nx) * cx + cx);
      lo[1] = std::min(lo[1], -0.5 * size.y() + (c / nx) * cy);
      hi[1] = std::max(hi[1], -0.5 * size.y() + (c / nx) * cy + cy);
    }
  }
  PredictedBox out;
  out.visible_area_m2 = kept * cx * cy;
  out.visible = kept > 0;
  if (out.visible) {
    out.center =
        rect.center + 0.5 * (lo[0] + hi[0]) * rect.AxisX() + 0.5 * (lo[1] + hi[1]) * rect.AxisY();
    out.size = Vec2(hi[0] - lo[0], hi[1] - lo[1]);
  }
  return out;
}

// Random overlapping boxes at random heights: tops partly hidden by one, two or more others,
// and by their perspective silhouettes.
core::State RandomHeap(core::Rng& rng) {
  core::State state;
  const int n = 2 + rng.UniformInt(7);
  for (int k = 0; k < n; ++k) {
    core::ObjectState o;
    o.size = Vec3(rng.Uniform(0.03, 0.2), rng.Uniform(0.03, 0.15), rng.Uniform(0.02, 0.08));
    o.pos = Vec3(rng.Uniform(-0.12, 0.12), rng.Uniform(-0.12, 0.12),
                 rng.Uniform(0.0, 0.15) + 0.5 * o.size.z());
    o.yaw = rng.Uniform(-3.0, 3.0);
    o.present = rng.Bernoulli(0.95);
    state.objects.push_back(o);
  }
  return state;
}

TEST(ObservationModelTest, TheVisiblePartsAreTheCellsARayFromTheCameraReaches) {
  const cell::CameraIntrinsics camera = cell::CameraIntrinsics::FromConfig({});
  const double min_area = 1.0e-4;
  core::Rng rng(11);
  int partly = 0, boxes = 0, same = 0;
  // One workspace for every heap, as a search thread keeps it: nothing of one prediction may
  // leak into the next, so a fresh workspace predicts the same.
  ObservationWorkspace workspace;
  std::vector<PredictedBox> predicted;
  for (int trial = 0; trial < 400; ++trial) {
    const core::State state = RandomHeap(rng);
    PredictObservationInto(state, camera, workspace, &predicted, min_area);
    const std::vector<PredictedBox> fresh = PredictObservation(state, camera, min_area);
    ASSERT_EQ(predicted.size(), fresh.size());
    for (int i = 0; i < state.size(); ++i) {
      EXPECT_EQ(predicted[i].visible, fresh[i].visible);
      EXPECT_EQ(predicted[i].visible_area_m2, fresh[i].visible_area_m2);
      EXPECT_EQ(predicted[i].center, fresh[i].center);
      if (!state.objects[i].present) {
        EXPECT_FALSE(predicted[i].visible);
        continue;
      }
      const PredictedBox cast = CastVisible(state, i, camera.camera_height_m, min_area);
      const core::OrientedRect rect = state.objects[i].Geometry().Footprint();
      // A cell whose centre lies on a silhouette's edge may fall either way.
      const double cell_area = rect.Area() / std::max(1.0, std::floor(rect.Area() / 4e-6));
      const double fraction = predicted[i].visible_area_m2 / rect.Area();
      partly += fraction > 0.05 && fraction < 0.95;
      ASSERT_EQ(predicted[i].visible, cast.visible) << "trial " << trial << " box " << i;
      if (!cast.visible) continue;  // (an unseen top keeps its exact polygonal area)
      if (predicted[i].visible_area_m2 < rect.Area()) {  // (a top in full view is not gridded)
        ++boxes;
        same += predicted[i].visible_area_m2 == cast.visible_area_m2;
      }
      EXPECT_NEAR(predicted[i].visible_area_m2, cast.visible_area_m2, 3.0 * cell_area)
          << "trial " << trial << " box " << i;
      EXPECT_LT((predicted[i].center - cast.center).norm(), 0.003)
          << "trial " << trial << " box " << i;
    }
  }
  EXPECT_GT(partly, 200);                                    // the heaps do hide parts of tops
  EXPECT_GT(same, 0.98 * boxes) << same << " of " << boxes;  // cell for cell, but on an edge
}

}  // namespace
}  // namespace clutterpick::perception
