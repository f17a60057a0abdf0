#include "grasp_masks.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace clutterpick::perception::grasp {

using core::Vec2;

namespace {

// Row `j1 + 1` less row `j0` of an integral image (rows clipped to the map), into `out`: the
// sum over a box of rows [j0, j1] is then two reads of it (SpanSum).
void RowsDifference(const std::vector<int>& sum, int n, int j0, int j1, int* out) {
  j0 = std::max(j0, 0);
  j1 = std::min(j1, n - 1);
  const int stride = n + 1;
  const int* upper = sum.data() + (j1 + 1) * stride;
  const int* lower = sum.data() + j0 * stride;
  for (int c = 0; c < stride; ++c) out[c] = upper[c] - lower[c];
}

// The sum over columns [i0, i1] (clipped) of the rows `RowsDifference` took.
inline int SpanSum(const int* rows, int n, int i0, int i1) {
  i0 = std::max(i0, 0);
  i1 = std::min(i1, n - 1);
  if (i0 > i1) return 0;
  return rows[i1 + 1] - rows[i0];
}

// Integral images of two bits of `map` at once, over the band's rows (the map is empty
// elsewhere): rows up to the band's first are zero. The masks read no row past the band's, so
// those rows are left as they were. Only the band's columns hold cells, so each row's sums
// start there and stay flat past it.
void Integrate(const std::vector<uint8_t>& map, int n, const Band& band, uint8_t bit_a,
               std::vector<int>& sum_a, uint8_t bit_b, std::vector<int>& sum_b) {
  const int stride = n + 1;
  sum_a.resize(static_cast<size_t>(stride) * stride);
  sum_b.resize(static_cast<size_t>(stride) * stride);
  std::fill_n(sum_a.begin(), static_cast<size_t>(band.row_lo + 1) * stride, 0);
  std::fill_n(sum_b.begin(), static_cast<size_t>(band.row_lo + 1) * stride, 0);
  for (int j = band.row_lo; j <= band.row_hi; ++j) {
    int row_a = 0, row_b = 0;
    const uint8_t* cells = map.data() + j * n;
    const int* above_a = sum_a.data() + j * stride;
    const int* above_b = sum_b.data() + j * stride;
    int* out_a = sum_a.data() + (j + 1) * stride;
    int* out_b = sum_b.data() + (j + 1) * stride;
    std::fill_n(out_a, band.col_lo + 1, 0);
    std::fill_n(out_b, band.col_lo + 1, 0);
    for (int i = band.col_lo; i <= band.col_hi; ++i) {
      row_a += (cells[i] & bit_a) ? 1 : 0;
      row_b += (cells[i] & bit_b) ? 1 : 0;
      out_a[i + 1] = above_a[i + 1] + row_a;
      out_b[i + 1] = above_b[i + 1] + row_b;
    }
    std::fill(out_a + band.col_hi + 2, out_a + stride, out_a[band.col_hi + 1]);
    std::fill(out_b + band.col_hi + 2, out_b + stride, out_b[band.col_hi + 1]);
  }
}

// The range [*lo, *hi] of u over a convex polygon, given by its corners' (u, v), within the band
// lo_v <= v <= hi_v; false when the polygon does not reach into the band.
bool RangeInBand(const std::array<Vec2, 4>& corners, double lo_v, double hi_v, double* lo,
                 double* hi) {
  *lo = std::numeric_limits<double>::infinity();
  *hi = -std::numeric_limits<double>::infinity();
  auto take = [&](double u) {
    *lo = std::min(*lo, u);
    *hi = std::max(*hi, u);
  };
  for (size_t k = 0; k < corners.size(); ++k) {
    const Vec2& a = corners[k];
    const Vec2& b = corners[(k + 1) % corners.size()];
    if (a.y() >= lo_v && a.y() <= hi_v) take(a.x());
    for (const double v : {lo_v, hi_v}) {
      if ((a.y() - v) * (b.y() - v) < 0.0)
        take(a.x() + (b.x() - a.x()) * (v - a.y()) / (b.y() - a.y()));
    }
  }
  return *lo <= *hi;
}

// Whether the masks pass at centre i of a row of the rotated map (`cells`): an object cell,
// enough object cells between the pads, no collision cell under either finger.
// `object_rows` and `collision_rows` are the row's RowsDifference.
inline bool MasksPass(const uint8_t* cells, int n, int i, const int* object_rows,
                      const int* collision_rows, const MaskCells& masks, const OpeningCells& o) {
  if (!(cells[i] & kCellObject)) return false;
  if (SpanSum(object_rows, n, i - o.contact_half, i + o.contact_half) < masks.min_contact_cells)
    return false;
  if (SpanSum(collision_rows, n, i - o.finger_out, i - o.finger_in) > 0) return false;
  return SpanSum(collision_rows, n, i + o.finger_in, i + o.finger_out) == 0;
}

}  // namespace

MaskCells MakeMaskCells(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                        double cell_m) {
  MaskCells masks;
  masks.pad_half = static_cast<int>(std::floor(0.5 * gripper.pad_width_m / cell_m));
  masks.finger_pad_half = ReachCells(gripper, config, cell_m).finger_pad_half;
  const int pad_cells = 2 * masks.pad_half + 1;
  masks.min_contact_cells =
      pad_cells * std::max(1, static_cast<int>(std::lround(config.min_contact_m / cell_m)));
  return masks;
}

OpeningCells MakeOpeningCells(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                              double opening_m, double cell_m) {
  OpeningCells o;
  o.half_opening_m = 0.5 * opening_m;
  o.contact_half = static_cast<int>(std::floor(o.half_opening_m / cell_m));
  o.finger_in = static_cast<int>(std::floor((o.half_opening_m - config.finger_margin_m) / cell_m));
  o.finger_out = static_cast<int>(
      std::ceil((o.half_opening_m + gripper.finger_thickness_m + config.finger_margin_m) / cell_m));
  return o;
}

Window MakeWindow(const GraspabilityConfig& config, const Layout& layout, const Reach& reach,
                  const CellBounds& object) {
  const int n = layout.n();
  const int half = layout.half_rotated;
  Window w;
  w.wi0 = std::max({0, object.i_lo - reach.blur_half, half - reach.center_reach});
  w.wi1 = std::min({n - 1, object.i_hi + reach.blur_half, half + reach.center_reach});
  w.wj0 = std::max({0, object.j_lo - reach.blur_half, half - reach.center_reach});
  w.wj1 = std::min({n - 1, object.j_hi + reach.blur_half, half + reach.center_reach});
  const int scored_reach =
      static_cast<int>(std::ceil(config.max_center_offset_m / layout.cell_m)) + 1;
  w.scored_i0 = std::max(0, half - scored_reach - w.wi0);
  w.scored_i1 = std::min(w.ww() - 1, half + scored_reach - w.wi0);
  w.scored_j0 = std::max(0, half - scored_reach - w.wj0);
  w.scored_j1 = std::min(w.wh() - 1, half + scored_reach - w.wj0);
  return w;
}

CellBounds RotateBand(const std::vector<uint8_t>& base, const int32_t* sample, int n,
                      const Band& band, RotatedMap* map) {
  CellBounds object{n, -1, n, -1};
  // The band's cells outside its columns are never read.
  map->cells.resize(static_cast<size_t>(n) * n);
  const uint8_t* classes = base.data();  // (a local: the writes below are bytes, which alias)
  for (int j = band.row_lo; j <= band.row_hi; ++j) {
    const int32_t* from = sample + static_cast<size_t>(j - band.row_lo) * band.cols();
    uint8_t* row = map->cells.data() + static_cast<size_t>(j) * n;
    for (int i = band.col_lo; i <= band.col_hi; ++i) {
      const int32_t source = from[i - band.col_lo];
      const uint8_t cell = source < 0 ? 0 : classes[source];
      row[i] = cell;
      if (cell & kCellObject) {
        object.i_lo = std::min(object.i_lo, i);
        object.i_hi = std::max(object.i_hi, i);
        object.j_lo = std::min(object.j_lo, j);
        object.j_hi = std::max(object.j_hi, j);
      }
    }
  }
  return object;
}

void SumMasks(int n, const Band& band, const Window& window, const MaskCells& masks,
              RotatedMap* map) {
  Integrate(map->cells, n, band, kCellObject, map->object_sum, kCellCollision, map->collision_sum);
  const int stride = n + 1;
  map->band_object.resize(static_cast<size_t>(window.wh()) * stride);
  map->band_collision.resize(static_cast<size_t>(window.wh()) * stride);
  for (int j = window.wj0; j <= window.wj1; ++j) {
    const size_t at = static_cast<size_t>(j - window.wj0) * stride;
    RowsDifference(map->object_sum, n, j - masks.pad_half, j + masks.pad_half,
                   map->band_object.data() + at);
    RowsDifference(map->collision_sum, n, j - masks.finger_pad_half, j + masks.finger_pad_half,
                   map->band_collision.data() + at);
  }
}

void OwnTopSpans(const core::OrientedRect& own_top, const Layout& layout, const Vec2& ax,
                 const Vec2& ay, double pad_width_m, bool whole_box, const Band& band,
                 RotatedMap* map) {
  std::array<Vec2, 4> corners = own_top.Corners();
  for (Vec2& corner : corners) {
    const Vec2 rel = corner - layout.center;
    corner = Vec2(rel.dot(ax), rel.dot(ay));
  }
  const int n = layout.n();
  map->own_lo.assign(n, 0.0);
  map->own_hi.assign(n, 0.0);
  map->own_in_band.assign(n, 0);
  const double half_band = whole_box ? std::numeric_limits<double>::infinity() : 0.5 * pad_width_m;
  for (int j = band.row_lo; j <= band.row_hi; ++j) {
    const double v = (j - layout.half_rotated) * layout.cell_m;
    map->own_in_band[j] =
        RangeInBand(corners, v - half_band, v + half_band, &map->own_lo[j], &map->own_hi[j]);
  }
}

bool MarkGraspable(const RotatedMap& map, const Layout& layout, const Window& window,
                   const MaskCells& masks, const OpeningCells& opening,
                   std::vector<float>* graspable, std::vector<uint8_t>* row_any) {
  const int n = layout.n();
  const int ww = window.ww();
  const int stride = n + 1;
  graspable->assign(static_cast<size_t>(ww) * window.wh(), 0.0f);
  row_any->assign(window.wh(), 0);
  bool any = false;
  for (int j = window.wj0; j <= window.wj1; ++j) {
    const uint8_t* cells = map.cells.data() + static_cast<size_t>(j) * n;
    const size_t at = static_cast<size_t>(j - window.wj0) * stride;
    const int* object_rows = map.band_object.data() + at;
    const int* collision_rows = map.band_collision.data() + at;
    // The object itself lies between the fingers, without the margin kept from a neighbour's
    // edge (which the image places to a pixel or two).
    const bool own_in_band = map.own_in_band[j];
    const double own_lo = map.own_lo[j], own_hi = map.own_hi[j];
    float* out = graspable->data() + static_cast<size_t>(j - window.wj0) * ww - window.wi0;
    bool row_has = false;
    for (int i = window.wi0; i <= window.wi1; ++i) {
      if (!MasksPass(cells, n, i, object_rows, collision_rows, masks, opening)) continue;
      if (own_in_band) {
        const double u = (i - layout.half_rotated) * layout.cell_m;
        if (own_lo <= u - opening.half_opening_m || own_hi >= u + opening.half_opening_m) continue;
      }
      out[i] = 1.0f;
      row_has = true;
    }
    (*row_any)[j - window.wj0] = row_has;
    any |= row_has;
  }
  return any;
}

}  // namespace clutterpick::perception::grasp
