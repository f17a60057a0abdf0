#include "clutterpick/perception/observation_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include "clutterpick/core/coverage.h"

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

// The silhouette of the part of `box` above `plane_z`, projected through the camera centre
// onto the horizontal plane z = plane_z.
core::Polygon Silhouette(const core::ObjectState& box, double plane_z, double camera_z) {
  const core::OrientedRect rect = box.Geometry().Footprint();
  const double heights[2] = {std::max(box.pos.z() - 0.5 * box.size.z(), plane_z), box.Top()};
  std::array<Vec2, 8> points;
  int n = 0;
  for (double z : heights) {
    const double scale = (camera_z - plane_z) / (camera_z - z);
    for (const Vec2& corner : rect.Corners()) points[n++] = scale * corner;
  }
  return core::ConvexHull(points);
}

void RowEdgesInto(std::span<const Vec2> polygon, const Vec2& d, std::vector<RowEdge>* edges) {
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

// The buffers of one prediction.
struct ObservationWorkspace::Buffers {
  std::vector<core::Polygon> hulls;  // the first `hull_count` are in use
  size_t hull_count = 0;
  std::vector<std::vector<RowEdge>> edges;  // each hull's, for the rows of the visible grid
  std::vector<std::array<int, 2>> rows;     // each hull's rows of the grid it may reach
  std::vector<std::pair<int, int>> hidden;  // one row's hidden cell ranges
  std::vector<Run> runs;
  std::vector<int> parent;
  std::vector<Piece> pieces;
};

ObservationWorkspace::ObservationWorkspace() : buffers_(std::make_unique<Buffers>()) {}
ObservationWorkspace::~ObservationWorkspace() = default;
ObservationWorkspace::ObservationWorkspace(ObservationWorkspace&&) noexcept = default;
ObservationWorkspace& ObservationWorkspace::operator=(ObservationWorkspace&&) noexcept = default;

namespace {

using Buffers = ObservationWorkspace::Buffers;

// The grid of cells over a top on which its visible part is found: about 2 mm, coarser for a
// large top, in the top's own frame.
struct TopGrid {
  Vec2 size;  // the top's edge lengths
  int nx, ny;
  double cx, cy;  // a cell's edge lengths
  Vec2 ax, ay;    // the top's axes

  explicit TopGrid(const core::OrientedRect& rect)
      : size(2.0 * rect.half_extent), ax(rect.AxisX()), ay(rect.AxisY()) {
    double cell = 0.002;
    while ((size.x() / cell) * (size.y() / cell) > 12000.0) cell *= 1.25;
    nx = std::max(1, static_cast<int>(std::ceil(size.x() / cell)));
    ny = std::max(1, static_cast<int>(std::ceil(size.y() / cell)));
    cx = size.x() / nx;
    cy = size.y() / ny;
  }
};

// The silhouettes of the boxes above object i that overlap its top (`footprint`), into w.hulls
// (the first w.hull_count).
void GatherOccluders(const core::State& state, int i, std::span<const Vec2> footprint,
                     double camera_z, Buffers& w) {
  const double top = state.objects[i].Top();
  w.hull_count = 0;
  for (int j = 0; j < state.size(); ++j) {
    const core::ObjectState& other = state.objects[j];
    if (j == i || !other.present || other.Top() <= top + core::kAboveToleranceM) continue;
    const core::Polygon hull = Silhouette(other, top, camera_z);
    if (hull.size() < 3 || !(core::PolygonArea(core::ClipConvex(footprint, hull)) > 0.0)) continue;
    if (w.hulls.size() <= w.hull_count) w.hulls.resize(w.hull_count + 1);
    w.hulls[w.hull_count++] = hull;
  }
}

// Per occluder, its edges for the grid's rows and the rows it may reach: a row whose centre line
// passes a row or more beside the hull hides none of its cells (RowInterval finds nothing
// there), so only the rows within a row of the hull's extent along ay.
void PrepareOccluderRows(const core::OrientedRect& rect, const TopGrid& g, Buffers& w) {
  if (w.edges.size() < w.hull_count) w.edges.resize(w.hull_count);
  w.rows.resize(w.hull_count);
  for (size_t h = 0; h < w.hull_count; ++h) {
    RowEdgesInto(w.hulls[h], g.cx * g.ax, &w.edges[h]);
    double v_lo = std::numeric_limits<double>::infinity(), v_hi = -v_lo;
    for (const Vec2& p : w.hulls[h]) {
      const double v = (p - rect.center).dot(g.ay);
      v_lo = std::min(v_lo, v);
      v_hi = std::max(v_hi, v);
    }
    const double from = (v_lo + 0.5 * g.size.y()) / g.cy - 0.5,
                 to = (v_hi + 0.5 * g.size.y()) / g.cy - 0.5;
    w.rows[h] = {from > g.ny ? g.ny : std::max(0, static_cast<int>(std::floor(from)) - 1),
                 to < 0.0 ? -1 : std::min(g.ny - 1, static_cast<int>(std::ceil(to)) + 1)};
  }
}

// Per row of cell centres, the cells no silhouette hides, as runs into w.runs.
void VisibleRuns(const core::OrientedRect& rect, const TopGrid& g, Buffers& w) {
  PrepareOccluderRows(rect, g, w);
  const Vec2 step = g.cx * g.ax;
  w.runs.clear();
  for (int j = 0; j < g.ny; ++j) {
    const Vec2 q = rect.center - 0.5 * g.size.x() * g.ax +
                   (-0.5 * g.size.y() + (j + 0.5) * g.cy) * g.ay + 0.5 * step;
    w.hidden.clear();
    for (size_t h = 0; h < w.hull_count; ++h) {
      if (j < w.rows[h][0] || j > w.rows[h][1]) continue;
      int i0, i1;
      if (RowInterval(w.edges[h], q, g.nx, 1e-9, &i0, &i1)) w.hidden.emplace_back(i0, i1);
    }
    std::sort(w.hidden.begin(), w.hidden.end());
    int next = 0;  // the first cell not yet covered or passed
    for (const auto& [i0, i1] : w.hidden) {
      if (i0 > next) w.runs.push_back({j, next, i0 - 1});
      next = std::max(next, i1 + 1);
    }
    if (next < g.nx) w.runs.push_back({j, next, g.nx - 1});
  }
}

// The runs joined into pieces where they share a column with a run of the row before, into
// w.pieces (indexed by each piece's root run; the others are empty).
void JoinRunsIntoPieces(const TopGrid& g, Buffers& w) {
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
  w.pieces.assign(w.runs.size(), Piece{0, g.nx, -1, g.ny, -1});
  for (size_t r = 0; r < w.runs.size(); ++r) {
    const Run& run = w.runs[r];
    Piece& piece = w.pieces[Root(parent, static_cast<int>(r))];
    piece.cells += run.i1 - run.i0 + 1;
    piece.i_lo = std::min(piece.i_lo, run.i0);
    piece.i_hi = std::max(piece.i_hi, run.i1);
    piece.j_lo = std::min(piece.j_lo, run.j);
    piece.j_hi = std::max(piece.j_hi, run.j);
  }
}

// The visible part of a partly hidden top: pieces smaller than a segmented region are dropped,
// as segmentation drops them, and the rest bounded in the box's own frame.
void BoundVisiblePart(const core::OrientedRect& rect, double min_visible_area_m2, Buffers& w,
                      PredictedBox* out) {
  const TopGrid g(rect);
  VisibleRuns(rect, g, w);
  JoinRunsIntoPieces(g, w);
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  long kept_cells = 0;
  for (const Piece& piece : w.pieces) {
    if (piece.cells == 0 || piece.cells * g.cx * g.cy < min_visible_area_m2) continue;
    kept_cells += piece.cells;
    lo[0] = std::min(lo[0], -0.5 * g.size.x() + piece.i_lo * g.cx);
    hi[0] = std::max(hi[0], -0.5 * g.size.x() + piece.i_hi * g.cx + g.cx);
    lo[1] = std::min(lo[1], -0.5 * g.size.y() + piece.j_lo * g.cy);
    hi[1] = std::max(hi[1], -0.5 * g.size.y() + piece.j_hi * g.cy + g.cy);
  }
  out->visible_area_m2 = kept_cells * g.cx * g.cy;
  out->visible_fraction = out->visible_area_m2 / rect.Area();
  out->visible = kept_cells > 0;
  if (!out->visible) return;
  out->center = rect.center + 0.5 * (lo[0] + hi[0]) * g.ax + 0.5 * (lo[1] + hi[1]) * g.ay;
  out->size = Vec2(hi[0] - lo[0], hi[1] - lo[1]);
}

// What the camera shows of object i (present).
PredictedBox PredictBox(const core::State& state, int i, double camera_z,
                        double min_visible_area_m2, Buffers& w) {
  const core::ObjectState& box = state.objects[i];
  const core::OrientedRect rect = box.Geometry().Footprint();
  const std::array<Vec2, 4> footprint = rect.Corners();
  GatherOccluders(state, i, footprint, camera_z, w);
  PredictedBox out;
  const double area = rect.Area();
  const std::span<const core::Polygon> hulls(w.hulls.data(), w.hull_count);
  out.visible_area_m2 = std::max(0.0, area - core::CoveredArea(footprint, hulls));
  out.visible_fraction = out.visible_area_m2 / area;
  out.visible = out.visible_area_m2 > min_visible_area_m2;
  out.yaw = core::WrapHalfTurn(box.yaw);
  if (!out.visible) return out;
  if (w.hull_count == 0) {
    out.center = rect.center;
    out.size = 2.0 * rect.half_extent;
    return out;
  }
  BoundVisiblePart(rect, min_visible_area_m2, w, &out);
  return out;
}

}  // namespace

void PredictObservationInto(const core::State& state, const cell::CameraIntrinsics& camera,
                            ObservationWorkspace& workspace, std::vector<PredictedBox>* predicted,
                            double min_visible_area_m2) {
  predicted->assign(state.objects.size(), PredictedBox{});
  for (int i = 0; i < state.size(); ++i) {
    if (!state.objects[i].present) continue;
    (*predicted)[i] =
        PredictBox(state, i, camera.camera_height_m, min_visible_area_m2, workspace.buffers());
  }
}

std::vector<PredictedBox> PredictObservation(const core::State& state,
                                             const cell::CameraIntrinsics& camera,
                                             double min_visible_area_m2) {
  std::vector<PredictedBox> predicted;
  ObservationWorkspace workspace;
  PredictObservationInto(state, camera, workspace, &predicted, min_visible_area_m2);
  return predicted;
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
