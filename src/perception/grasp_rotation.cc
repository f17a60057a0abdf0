#include "grasp_rotation.h"

#include <algorithm>
#include <cmath>

namespace clutterpick::perception::grasp {

using core::Vec2;

namespace {

// std::lround for the map's cell offsets (|v| far below 2^31), without the library call: the
// truncation and the fraction left are exact.
inline int RoundHalfAway(double v) {
  int t = static_cast<int>(v);
  const double fraction = v - t;
  if (fraction >= 0.5) ++t;
  if (fraction <= -0.5) --t;
  return t;
}

// The base map's cell offset of a rotated map's cell, one coordinate:
// RoundHalfAway(cell_m * (i a + row) / cell_m), the rotation's exact arithmetic. The product and
// quotient by cell_m move the value by a few ulps at most, which changes its rounding only
// within 1e-9 of a half; everywhere else the value rounds as it is, without the division.
// Without branches on the fraction, which falls either way at random.
inline int BaseCell(int i, double a, double row, double cell_m) {
  const double v = i * a + row;
  const int t = static_cast<int>(v);
  const double fraction = v - t;
  if (std::abs(std::abs(fraction) - 0.5) < 1e-9) [[unlikely]]
    return RoundHalfAway(cell_m * v / cell_m);
  return t + static_cast<int>(fraction >= 0.5) - static_cast<int>(fraction <= -0.5);
}

// The base cell a rotated cell samples (`i` columns from the centre, on the row `row`), or -1
// outside the base map.
int SampleCell(int i, const Vec2& ax, const Vec2& row, int half_base, int n_base, double cell_m) {
  const int bi = half_base + BaseCell(i, ax.x(), row.x(), cell_m);
  const int bj = half_base + BaseCell(i, ax.y(), row.y(), cell_m);
  const bool inside = bi >= 0 && bj >= 0 && bi < n_base && bj < n_base;
  return inside ? bj * n_base + bi : -1;
}

// The load-time choice is an ifunc, whose resolver runs before a sanitizer's runtime is up:
// sanitizer builds take the baseline loop alone.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define CLUTTERPICK_AVX2_CLONES
#else
#define CLUTTERPICK_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#endif

// SampleCell for the columns [i0, i1] of a row (`i` from the centre), into `out`: the roundings
// as BaseCell makes them, in a loop the compiler vectorises; where a value came within 1e-9 of
// a half (rare), the row again by SampleCell. Built also for AVX2, chosen by the processor at
// load time: without it the conversions between double and int do not vectorise, and the
// search takes a fifth more instructions (docs/perception.md).
CLUTTERPICK_AVX2_CLONES void SampleRow(int i0, int i1, const Vec2& ax, const Vec2& row,
                                       int half_base, int n_base, double cell_m, int32_t* out) {
  const double ax_x = ax.x(), ax_y = ax.y(), row_x = row.x(), row_y = row.y();
  int near_half = 0;
  for (int k = 0; k <= i1 - i0; ++k) {
    const double column = i0 + k;
    const double vx = column * ax_x + row_x, vy = column * ax_y + row_y;
    const int tx = static_cast<int>(vx), ty = static_cast<int>(vy);
    const double fx = vx - tx, fy = vy - ty;
    near_half |= static_cast<int>(std::abs(std::abs(fx) - 0.5) < 1e-9) |
                 static_cast<int>(std::abs(std::abs(fy) - 0.5) < 1e-9);
    const int bi = half_base + tx + static_cast<int>(fx >= 0.5) - static_cast<int>(fx <= -0.5);
    const int bj = half_base + ty + static_cast<int>(fy >= 0.5) - static_cast<int>(fy <= -0.5);
    const bool inside = (bi >= 0) & (bj >= 0) & (bi < n_base) & (bj < n_base);
    out[k] = inside ? bj * n_base + bi : -1;
  }
  if (!near_half) return;
  for (int k = 0; k <= i1 - i0; ++k)
    out[k] = SampleCell(i0 + k, ax, row, half_base, n_base, cell_m);
}

bool SameBand(const Band& a, const Band& b) {
  return a.row_lo == b.row_lo && a.row_hi == b.row_hi && a.col_lo == b.col_lo &&
         a.col_hi == b.col_hi;
}

}  // namespace

SampleTables::Entry& SampleTables::Replace() {
  // A new direction takes the place of the least used one once the tables are full: the fixed
  // fan's directions, asked of every state, stay. Uses fade every few hundred new directions,
  // so that those of a box no longer asked about give way.
  constexpr size_t kTables = 32;
  if (entries_.size() < kTables) return entries_.emplace_back();
  std::iter_swap(std::min_element(entries_.begin(), entries_.end(),
                                  [](const Entry& a, const Entry& b) { return a.uses < b.uses; }),
                 entries_.end() - 1);
  if (++misses_ % 512 == 0) {
    for (Entry& entry : entries_) entry.uses /= 2;
  }
  return entries_.back();
}

const int32_t* SampleTables::Get(const Layout& layout, double yaw, const Band& band) {
  for (Entry& entry : entries_) {
    if (entry.yaw == yaw && entry.cell_m == layout.cell_m && entry.half_base == layout.half_base &&
        entry.half_rotated == layout.half_rotated && SameBand(entry.band, band)) {
      ++entry.uses;
      return entry.index.data();
    }
  }
  Entry& entry = Replace();
  entry.yaw = yaw;
  entry.cell_m = layout.cell_m;
  entry.half_base = layout.half_base;
  entry.half_rotated = layout.half_rotated;
  entry.band = band;
  entry.uses = 1;
  // The gripper's frame as the search turns it.
  const Vec2 ax(std::cos(yaw), std::sin(yaw));
  const Vec2 ay(-ax.y(), ax.x());
  const int n_base = layout.n_base();
  const int half = layout.half_rotated;
  entry.index.resize(static_cast<size_t>(band.row_hi - band.row_lo + 1) * band.cols());
  for (int j = band.row_lo; j <= band.row_hi; ++j) {
    const Vec2 row = (j - half) * ay;
    int32_t* out = entry.index.data() + static_cast<size_t>(j - band.row_lo) * band.cols();
    SampleRow(band.col_lo - half, band.col_hi - half, ax, row, layout.half_base, n_base,
              layout.cell_m, out);
  }
  return entry.index.data();
}

}  // namespace clutterpick::perception::grasp
