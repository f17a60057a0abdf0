#include "clutterpick/perception/observation_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace clutterpick::perception {

using core::Vec2;
using core::Vec3;

namespace {

// Visible cells [i0, i1] of grid row j.
struct Run {
  int j, i0, i1;
};

// A connected visible piece: its cells and their index bounds.
struct Piece {
  long cells = 0;
  int i_lo, i_hi, j_lo, j_hi;
};

// A polygon's edges as RowInterval reads them, for rows stepping by `d`: what does not depend on
// the row is worked out once.
struct RowEdge {
  Vec2 a, edge;
  double length, beta;
};

// The buffers of one prediction, kept per thread so that repeated predictions do not allocate.
struct Workspace {
  std::vector<Vec2> footprint;
  std::vector<Vec2> points;
  std::vector<Vec2> scratch;
  std::vector<std::vector<Vec2>> hulls;  // the first `hull_count` are in use
  std::vector<std::vector<Vec2>> clips;  // the footprint clipped by each of those hulls
  size_t hull_count = 0;
  std::vector<std::vector<RowEdge>> edges;  // each hull's, for the rows of the visible grid
  std::vector<std::array<int, 2>> rows;     // each hull's rows of the grid it may reach
  std::vector<std::pair<int, int>> hidden;  // one row's hidden cell ranges
  std::vector<Run> runs;
  std::vector<int> parent;
  std::vector<Piece> pieces;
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

void RowEdgesInto(const std::vector<Vec2>& polygon, const Vec2& d, std::vector<RowEdge>* edges) {
  edges->clear();
  for (size_t e = 0; e < polygon.size(); ++e) {
    const Vec2& a = polygon[e];
    const Vec2 edge = polygon[(e + 1) % polygon.size()] - a;
    const double length = edge.norm();
    if (length == 0.0) continue;
    edges->push_back({a, edge, length, (edge.x() * d.y() - edge.y() * d.x()) / length});
  }
}

// The cells i of a row whose centres q + i d lie inside a convex polygon of three corners or
// more (its RowEdgesInto for d) by at least `margin_m` (as core::ConvexContains decides each): an
// interval, as the polygon is convex; false if none.
bool RowInterval(const std::vector<RowEdge>& edges, const Vec2& q, int nx, double margin_m, int* i0,
                 int* i1) {
  double lo = 0.0, hi = nx - 1;
  for (const RowEdge& e : edges) {
    // Signed distance of q + t d to the inner side: alpha + beta t.
    const double alpha =
        (e.edge.x() * (q.y() - e.a.y()) - e.edge.y() * (q.x() - e.a.x())) / e.length;
    if (e.beta > 0.0) {
      lo = std::max(lo, (margin_m - alpha) / e.beta);
    } else if (e.beta < 0.0) {
      hi = std::min(hi, (margin_m - alpha) / e.beta);
    } else if (alpha < margin_m) {
      return false;
    }
    if (lo > hi) return false;
  }
  *i0 = static_cast<int>(std::ceil(lo));
  *i1 = static_cast<int>(std::floor(hi));
  return *i0 <= *i1;
}

int Root(std::vector<int>& parent, int r) {
  while (parent[r] != r) r = parent[r] = parent[parent[r]];
  return r;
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
      if (w.clips.size() <= w.hull_count) {
        // Room for any clip of a rectangle by a box's silhouette (at most 4 + 8 corners, and a
        // clip's pass sizes its buffer for twice its input), so that a new state's clip does
        // not grow it.
        w.clips.emplace_back().reserve(24);
      }
      core::ClipConvexInto(footprint, hull, &w.clips[w.hull_count], &w.scratch);
      if (core::PolygonArea(w.clips[w.hull_count]) > 0.0) ++w.hull_count;
    }
    PredictedBox& out = predicted[i];
    const double area = rect.Area();
    out.visible_area_m2 =
        std::max(0.0, area - core::CoveredAreaOfClips(footprint, hulls, w.clips, w.hull_count));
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
    // Per row of cell centres, the cells no silhouette hides, as runs; then the runs joined
    // into pieces where they share a column with a run of the row before.
    const Vec2 step = cx * ax;
    w.runs.clear();
    if (w.edges.size() < w.hull_count) w.edges.resize(w.hull_count);
    w.rows.resize(w.hull_count);
    for (size_t h = 0; h < w.hull_count; ++h) {
      RowEdgesInto(hulls[h], step, &w.edges[h]);
      // A row whose centre line passes a row or more beside the hull hides none of its cells
      // (RowInterval finds nothing there): the rows within a row of the hull's extent along ay.
      double v_lo = std::numeric_limits<double>::infinity(), v_hi = -v_lo;
      for (const Vec2& p : hulls[h]) {
        const double v = (p - rect.center).dot(ay);
        v_lo = std::min(v_lo, v);
        v_hi = std::max(v_hi, v);
      }
      const double from = (v_lo + 0.5 * size.y()) / cy - 0.5,
                   to = (v_hi + 0.5 * size.y()) / cy - 0.5;
      w.rows[h] = {from > ny ? ny : std::max(0, static_cast<int>(std::floor(from)) - 1),
                   to < 0.0 ? -1 : std::min(ny - 1, static_cast<int>(std::ceil(to)) + 1)};
    }
    for (int j = 0; j < ny; ++j) {
      const Vec2 q =
          rect.center - 0.5 * size.x() * ax + (-0.5 * size.y() + (j + 0.5) * cy) * ay + 0.5 * step;
      w.hidden.clear();
      for (size_t h = 0; h < w.hull_count; ++h) {
        if (j < w.rows[h][0] || j > w.rows[h][1]) continue;
        int i0, i1;
        if (RowInterval(w.edges[h], q, nx, 1e-9, &i0, &i1)) w.hidden.emplace_back(i0, i1);
      }
      std::sort(w.hidden.begin(), w.hidden.end());
      int next = 0;  // the first cell not yet covered or passed
      for (const auto& [i0, i1] : w.hidden) {
        if (i0 > next) w.runs.push_back({j, next, i0 - 1});
        next = std::max(next, i1 + 1);
      }
      if (next < nx) w.runs.push_back({j, next, nx - 1});
    }
    std::vector<int>& parent = w.parent;
    parent.resize(w.runs.size());
    for (size_t r = 0; r < w.runs.size(); ++r) parent[r] = static_cast<int>(r);
    for (size_t r = 0, above = 0; r < w.runs.size(); ++r) {
      const Run& run = w.runs[r];
      while (above < r && w.runs[above].j < run.j - 1) ++above;
      for (size_t o = above; o < r && w.runs[o].j == run.j - 1; ++o) {
        if (w.runs[o].i0 <= run.i1 && run.i0 <= w.runs[o].i1) {
          parent[Root(parent, static_cast<int>(o))] = Root(parent, static_cast<int>(r));
        }
      }
    }
    w.pieces.assign(w.runs.size(), Piece{0, nx, -1, ny, -1});
    for (size_t r = 0; r < w.runs.size(); ++r) {
      const Run& run = w.runs[r];
      Piece& piece = w.pieces[Root(parent, static_cast<int>(r))];
      piece.cells += run.i1 - run.i0 + 1;
      piece.i_lo = std::min(piece.i_lo, run.i0);
      piece.i_hi = std::max(piece.i_hi, run.i1);
      piece.j_lo = std::min(piece.j_lo, run.j);
      piece.j_hi = std::max(piece.j_hi, run.j);
    }
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    long kept_cells = 0;
    for (const Piece& piece : w.pieces) {
      if (piece.cells == 0 || piece.cells * cx * cy < min_visible_area_m2) continue;
      kept_cells += piece.cells;
      lo[0] = std::min(lo[0], -0.5 * size.x() + piece.i_lo * cx);
      hi[0] = std::max(hi[0], -0.5 * size.x() + piece.i_hi * cx + cx);
      lo[1] = std::min(lo[1], -0.5 * size.y() + piece.j_lo * cy);
      hi[1] = std::max(hi[1], -0.5 * size.y() + piece.j_hi * cy + cy);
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
