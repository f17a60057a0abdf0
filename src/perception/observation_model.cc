#include "clutterpick/perception/observation_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace clutterpick::perception {

using core::Vec2;
using core::Vec3;

namespace {

// The buffers of one prediction, kept per thread so that repeated predictions do not allocate.
struct Workspace {
  std::vector<Vec2> footprint;
  std::vector<Vec2> points;
  std::vector<Vec2> clipped;
  std::vector<Vec2> scratch;
  std::vector<std::vector<Vec2>> hulls;  // the first `hull_count` are in use
  size_t hull_count = 0;
  std::vector<int> label;
  std::vector<int> stack;
  std::vector<int> piece;
};

// The silhouette of the part of `box` above `plane_z`, projected through the camera centre
// onto the horizontal plane z = plane_z, into `hull`.
void Silhouette(const core::ObjectState& box, double plane_z, double camera_z,
                std::vector<Vec2>* points, std::vector<Vec2>* hull) {
  const core::OrientedRect rect = box.Geometry().Footprint();
  const double heights[2] = {std::max(box.pos.z() - 0.5 * box.size.z(), plane_z), box.Top()};
  points->clear();
  for (double z : heights) {
    const double scale = (camera_z - plane_z) / (camera_z - z);
    for (const Vec2& corner : rect.Corners()) points->push_back(scale * corner);
  }
  core::ConvexHullInto(points, hull);
}

bool InsideAny(const std::vector<std::vector<Vec2>>& polygons, size_t count, const Vec2& p,
               size_t skip_a, size_t skip_b) {
  for (size_t i = 0; i < count; ++i) {
    if (i == skip_a || i == skip_b) continue;
    if (core::ConvexContains(polygons[i], p, 1e-9)) return true;
  }
  return false;
}

}  // namespace

std::vector<PredictedBox> PredictObservation(const core::State& state,
                                             const cell::CameraIntrinsics& camera,
                                             double min_visible_area_m2) {
  std::vector<PredictedBox> predicted;
  PredictObservationInto(state, camera, &predicted, min_visible_area_m2);
  return predicted;
}

void PredictObservationInto(const core::State& state, const cell::CameraIntrinsics& camera,
                            std::vector<PredictedBox>* predicted_out, double min_visible_area_m2) {
  thread_local Workspace w;
  std::vector<PredictedBox>& predicted = *predicted_out;
  const double camera_z = camera.camera_height_m;
  const size_t none = std::numeric_limits<size_t>::max();
  predicted.assign(state.objects.size(), PredictedBox{});
  for (int i = 0; i < state.size(); ++i) {
    const core::ObjectState& box = state.objects[i];
    if (!box.present) continue;
    const double top = box.Top();
    const core::OrientedRect rect = box.Geometry().Footprint();
    core::RectPolygonInto(rect, &w.footprint);
    const std::vector<Vec2>& footprint = w.footprint;
    std::vector<std::vector<Vec2>>& hulls = w.hulls;
    w.hull_count = 0;
    for (int j = 0; j < state.size(); ++j) {
      const core::ObjectState& other = state.objects[j];
      if (j == i || !other.present || other.Top() <= top + core::kAboveToleranceM) continue;
      if (hulls.size() <= w.hull_count) hulls.resize(w.hull_count + 1);
      std::vector<Vec2>& hull = hulls[w.hull_count];
      Silhouette(other, top, camera_z, &w.points, &hull);
      if (hull.size() < 3) continue;
      core::ClipConvexInto(footprint, hull, &w.clipped, &w.scratch);
      if (core::PolygonArea(w.clipped) > 0.0) ++w.hull_count;
    }
    PredictedBox& out = predicted[i];
    const double area = rect.Area();
    out.visible_area_m2 = std::max(0.0, area - core::CoveredArea(footprint, hulls, w.hull_count));
    out.visible_fraction = out.visible_area_m2 / area;
    out.visible = out.visible_area_m2 > min_visible_area_m2;
    out.yaw = core::WrapHalfTurn(box.yaw);
    if (!out.visible) continue;

    if (w.hull_count == 0) {
      out.center = rect.center;
      out.size = 2.0 * rect.half_extent;
      continue;
    }

    // The visible part on a grid over the top: pieces smaller than a segmented region are
    // dropped, as segmentation drops them, and the rest bounded in the box's own frame.
    const Vec2 size = 2.0 * rect.half_extent;
    double cell = 0.002;
    while ((size.x() / cell) * (size.y() / cell) > 12000.0) cell *= 1.25;
    const int nx = std::max(1, static_cast<int>(std::ceil(size.x() / cell)));
    const int ny = std::max(1, static_cast<int>(std::ceil(size.y() / cell)));
    const double cx = size.x() / nx;
    const double cy = size.y() / ny;
    const Vec2 ax = rect.AxisX();
    const Vec2 ay = rect.AxisY();
    std::vector<int>& label = w.label;
    label.assign(static_cast<size_t>(nx) * ny, -2);  // -2 hidden, -1 visible
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const Vec2 p = rect.center + (-0.5 * size.x() + (i + 0.5) * cx) * ax +
                       (-0.5 * size.y() + (j + 0.5) * cy) * ay;
        if (!InsideAny(hulls, w.hull_count, p, none, none)) label[j * nx + i] = -1;
      }
    }
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    int kept_cells = 0;
    std::vector<int>& stack = w.stack;
    std::vector<int>& piece = w.piece;
    for (int start = 0; start < nx * ny; ++start) {
      if (label[start] != -1) continue;
      piece.clear();
      stack.assign(1, start);
      label[start] = start;
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        piece.push_back(c);
        const int i = c % nx;
        const int j = c / nx;
        const int next[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
        for (const auto& [ni, nj] : next) {
          if (ni < 0 || nj < 0 || ni >= nx || nj >= ny || label[nj * nx + ni] != -1) continue;
          label[nj * nx + ni] = start;
          stack.push_back(nj * nx + ni);
        }
      }
      if (piece.size() * cx * cy < min_visible_area_m2) continue;
      kept_cells += static_cast<int>(piece.size());
      for (int c : piece) {
        const double u[2] = {-0.5 * size.x() + (c % nx) * cx, -0.5 * size.y() + (c / nx) * cy};
        lo[0] = std::min(lo[0], u[0]);
        hi[0] = std::max(hi[0], u[0] + cx);
        lo[1] = std::min(lo[1], u[1]);
        hi[1] = std::max(hi[1], u[1] + cy);
      }
    }
    out.visible_area_m2 = kept_cells * cx * cy;
    out.visible_fraction = out.visible_area_m2 / area;
    out.visible = kept_cells > 0;
    if (!out.visible) continue;
    out.center = rect.center + 0.5 * (lo[0] + hi[0]) * ax + 0.5 * (lo[1] + hi[1]) * ay;
    out.size = Vec2(hi[0] - lo[0], hi[1] - lo[1]);
  }
}

double ObservationError(const std::vector<PredictedBox>& predicted,
                        const std::vector<core::Rgb>& colors, const core::Observation& observed,
                        double marginal_area_m2) {
  double worst = 0.0;
  for (size_t i = 0; i < predicted.size() && i < colors.size(); ++i) {
    const PredictedBox& p = predicted[i];
    const core::ObservedBox* seen = observed.FindColor(colors[i]);
    if (p.visible && seen) {
      worst = std::max(worst, (p.center - seen->center).norm());
      continue;
    }
    const double area = p.visible ? p.visible_area_m2 : (seen ? seen->visible_area_m2 : 0.0);
    if ((p.visible || seen) && std::max(area, p.visible_area_m2) > marginal_area_m2) {
      return std::numeric_limits<double>::infinity();
    }
  }
  return worst;
}

}  // namespace clutterpick::perception
