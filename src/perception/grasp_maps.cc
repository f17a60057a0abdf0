#include "grasp_maps.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace clutterpick::perception::grasp {

using core::Vec2;

namespace {

// The cells k of a row whose centres lie inside a rectangle: |l0 + k l1| <= half on each of its
// axes. Narrowed axis by axis to those surely inside (by core::kBeyondRoundingM) and those
// maybe inside (not surely outside).
struct RowSpans {
  double sure_lo = -1e9, sure_hi = 1e9, maybe_lo = -1e9, maybe_hi = 1e9;

  void Narrow(double l0, double l1, double half, int cells) {
    if (std::abs(l1) < 1e-12) {
      const double spread = std::abs(l1) * cells;
      if (std::abs(l0) + spread > half - core::kBeyondRoundingM) sure_hi = -2e9;
      if (std::abs(l0) - spread > half + core::kBeyondRoundingM) maybe_hi = -2e9;
      return;
    }
    auto narrow = [&](double bound, double* lo, double* hi) {
      const double a = (-bound - l0) / l1, b = (bound - l0) / l1;
      *lo = std::max(*lo, std::min(a, b));
      *hi = std::min(*hi, std::max(a, b));
    };
    narrow(half - core::kBeyondRoundingM, &sure_lo, &sure_hi);
    narrow(half + core::kBeyondRoundingM, &maybe_lo, &maybe_hi);
  }
  static int Clamp(double k) { return static_cast<int>(std::clamp(k, -1e8, 1e8)); }
  int SureFirst() const { return Clamp(std::ceil(sure_lo)); }
  int SureLast() const {
    return sure_lo > sure_hi ? Clamp(std::ceil(sure_lo)) - 1 : Clamp(std::floor(sure_hi));
  }
  int MaybeFirst() const { return Clamp(std::floor(maybe_lo)); }
  int MaybeLast() const {
    return maybe_lo > maybe_hi ? Clamp(std::floor(maybe_lo)) - 1 : Clamp(std::ceil(maybe_hi));
  }
};

// Paints box `index` (its top `top`) over the cells of [lo_cell, hi_cell]^2 whose centres lie in
// its footprint.
void PaintBox(const core::ObjectState& box, int index, const Layout& layout, int lo_cell,
              int hi_cell, StateMap* map) {
  const int n_base = layout.n_base();
  const double cell = layout.cell_m;
  const Vec2 origin = layout.center - cell * Vec2::Constant(layout.half_base);
  const core::OrientedRect rect = box.Geometry().Footprint();
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  for (const Vec2& corner : rect.Corners()) {
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], corner[a]);
      hi[a] = std::max(hi[a], corner[a]);
    }
  }
  const int i0 = std::max(lo_cell, static_cast<int>(std::floor((lo[0] - origin.x()) / cell)));
  const int i1 = std::min(hi_cell, static_cast<int>(std::ceil((hi[0] - origin.x()) / cell)));
  const int j0 = std::max(lo_cell, static_cast<int>(std::floor((lo[1] - origin.y()) / cell)));
  const int j1 = std::min(hi_cell, static_cast<int>(std::ceil((hi[1] - origin.y()) / cell)));
  const float top = static_cast<float>(box.Top());
  const core::RectFrame frame(rect);
  for (int j = j0; j <= j1; ++j) {
    // Along the row a cell centre's coordinates in the box's frame are affine in k: the cells
    // surely inside are painted untested, those surely outside skipped, and only the few between
    // tested.
    RowSpans spans;
    for (int a = 0; a < 2; ++a) {
      const Vec2& axis = a == 0 ? frame.axis_x : frame.axis_y;
      spans.Narrow((origin + cell * Vec2(0.0, j) - frame.center).dot(axis), cell * axis.x(),
                   frame.half_extent[a], n_base);
    }
    const int maybe_lo = std::max(i0, spans.MaybeFirst());
    const int maybe_hi = std::min(i1, spans.MaybeLast());
    const int sure_lo = spans.SureFirst(), sure_hi = spans.SureLast();
    for (int k = maybe_lo; k <= maybe_hi; ++k) {
      if ((k >= sure_lo && k <= sure_hi) || frame.Contains(origin + cell * Vec2(k, j))) {
        map->height[j * n_base + k] = top;
        map->top_box[j * n_base + k] = index;
      }
    }
  }
}

// Cells [0, count) of a row of the base map: kCellObject where `object` is the highest box,
// kCellCollision where another box's top is above `level`.
void BinariseRow(const int* top_box, const float* height, int count, int object, float level,
                 uint8_t* out) {
  for (int c = 0; c < count; ++c) {
    // Without branches, so that the loop vectorises.
    const int own = static_cast<int>(top_box[c] == object);
    const int above = static_cast<int>(height[c] > level);
    out[c] = static_cast<uint8_t>(own * kCellObject + (1 - own) * above * kCellCollision);
  }
}

}  // namespace

Reach ReachCells(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                 double cell_m) {
  Reach reach;
  reach.blur_half = static_cast<int>(std::ceil(3.0 * config.blur_sigma_m / cell_m));
  reach.center_reach =
      static_cast<int>(std::ceil(config.max_center_offset_m / cell_m)) + reach.blur_half;
  reach.finger_pad_half =
      static_cast<int>(std::ceil((0.5 * gripper.pad_width_m + config.finger_margin_m) / cell_m));
  return reach;
}

int ColumnHalf(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
               const Layout& layout) {
  // The columns of the rotated map anything reads: the masks from the window of centres (out
  // to the fully open fingers' outer faces), and the object's cells, whose extent sets the
  // window. The rest stay empty.
  const int finger_reach = static_cast<int>(std::ceil(
      (0.5 * gripper.max_opening_m + gripper.finger_thickness_m + config.finger_margin_m) /
      layout.cell_m));
  return std::max(ReachCells(gripper, config, layout.cell_m).center_reach + finger_reach,
                  layout.object_reach);
}

Layout MakeLayout(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                  const Vec2& center, double radius_m, double cell_m) {
  // The gripper's frame must reach the outer face of a fully open finger around every point of
  // the object; the axis-aligned base map must hold that frame at every orientation.
  const double reach_m = radius_m + 0.5 * gripper.max_opening_m + gripper.finger_thickness_m +
                         config.finger_margin_m + 3.0 * config.blur_sigma_m;
  Layout layout;
  layout.center = center;
  layout.cell_m = cell_m;
  layout.half_rotated = static_cast<int>(std::ceil(reach_m / cell_m));
  layout.object_reach = layout.half_rotated;
  // The search reads only the band of rows its masks reach from the window of centres: a cell
  // of the band lies within hypot(half_rotated, band) cells of the centre at any orientation,
  // and one more for the rounding.
  const int band = ReachCells(gripper, config, cell_m).band();
  layout.half_base =
      std::min(static_cast<int>(std::ceil(reach_m * std::numbers::sqrt2 / cell_m)) + 1,
               static_cast<int>(std::ceil(std::hypot(layout.half_rotated, band))) + 1);
  return layout;
}

void ClassifyInto(const std::function<uint8_t(const Vec2&)>& classify, const Layout& layout,
                  std::vector<uint8_t>* base) {
  const int n_base = layout.n_base();
  base->assign(static_cast<size_t>(n_base) * n_base, 0);
  for (int j = 0; j < n_base; ++j) {
    for (int i = 0; i < n_base; ++i) {
      (*base)[j * n_base + i] = classify(
          layout.center + layout.cell_m * Vec2(i - layout.half_base, j - layout.half_base));
    }
  }
}

void PaintBoxes(const core::State& state, const Layout& layout, int lo_cell, int hi_cell,
                StateMap* map) {
  const int n_base = layout.n_base();
  map->height.resize(static_cast<size_t>(n_base) * n_base);
  map->top_box.resize(static_cast<size_t>(n_base) * n_base);
  for (int j = lo_cell; j <= hi_cell; ++j) {
    std::fill_n(map->height.begin() + j * n_base + lo_cell, hi_cell - lo_cell + 1, -1.0f);
    std::fill_n(map->top_box.begin() + j * n_base + lo_cell, hi_cell - lo_cell + 1, -1);
  }
  map->order.clear();
  for (int i = 0; i < state.size(); ++i) {
    if (state.objects[i].present) map->order.push_back(i);
  }
  std::sort(map->order.begin(), map->order.end(),
            [&](int a, int b) { return state.objects[a].Top() < state.objects[b].Top(); });
  for (int i : map->order) PaintBox(state.objects[i], i, layout, lo_cell, hi_cell, map);
}

void Binarise(const StateMap& map, const Layout& layout, int object, double level_m, int lo_cell,
              int hi_cell, std::vector<uint8_t>* base) {
  // A float height is above `level_m` exactly when it is above the largest float not above it:
  // the comparison stays in floats, and the loop without branches.
  float level_f = static_cast<float>(level_m);
  if (static_cast<double>(level_f) > level_m) level_f = std::nextafter(level_f, -1e30f);
  const int n_base = layout.n_base();
  base->assign(static_cast<size_t>(n_base) * n_base, 0);
  for (int j = lo_cell; j <= hi_cell; ++j) {
    const int first = j * n_base + lo_cell;
    BinariseRow(map.top_box.data() + first, map.height.data() + first, hi_cell - lo_cell + 1,
                object, level_f, base->data() + first);
  }
}

}  // namespace clutterpick::perception::grasp
