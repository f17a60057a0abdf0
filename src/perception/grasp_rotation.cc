#include "grasp_rotation.h"

#include <immintrin.h>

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

// RoundHalfAway of four values, as BaseCell rounds them; false where one lies within 1e-9 of a
// half (BaseCell then divides, as the rotation's exact arithmetic does).
__attribute__((target("avx2"), always_inline)) inline bool RoundFour(__m256d v, __m128i* cells) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m128i t = _mm256_cvttpd_epi32(v);
  const __m256d fraction = _mm256_sub_pd(v, _mm256_cvtepi32_pd(t));
  const __m256d off_half =
      _mm256_andnot_pd(sign, _mm256_sub_pd(_mm256_andnot_pd(sign, fraction), _mm256_set1_pd(0.5)));
  if (_mm256_movemask_pd(_mm256_cmp_pd(off_half, _mm256_set1_pd(1e-9), _CMP_LT_OQ)) != 0) {
    return false;
  }
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d up = _mm256_and_pd(_mm256_cmp_pd(fraction, _mm256_set1_pd(0.5), _CMP_GE_OQ), one);
  const __m256d down =
      _mm256_and_pd(_mm256_cmp_pd(fraction, _mm256_set1_pd(-0.5), _CMP_LE_OQ), one);
  *cells = _mm_add_epi32(t, _mm256_cvttpd_epi32(_mm256_sub_pd(up, down)));
  return true;
}

// SampleCell for columns [i, i_end] of a row, four at a time: the same products, sums and
// roundings (no FMA). Returns the first column not done, where a value came near a half. Kept
// beside the loop of SampleCell because it saves a fifth of a state's evaluation
// (docs/perception.md).
__attribute__((target("avx2"))) int SampleRowAvx2(int i, int i_end, const Vec2& ax, const Vec2& row,
                                                  int half_base, int n_base, int32_t* out) {
  const __m256d ax_x = _mm256_set1_pd(ax.x()), ax_y = _mm256_set1_pd(ax.y());
  const __m256d row_x = _mm256_set1_pd(row.x()), row_y = _mm256_set1_pd(row.y());
  const __m128i base = _mm_set1_epi32(half_base), last = _mm_set1_epi32(n_base - 1);
  const __m128i stride = _mm_set1_epi32(n_base), outside = _mm_set1_epi32(-1);
  const __m128i zero = _mm_setzero_si128();
  const int first = i;
  for (; i + 3 <= i_end; i += 4) {
    const __m256d column = _mm256_set_pd(i + 3, i + 2, i + 1, i);
    __m128i bi, bj;
    if (!RoundFour(_mm256_add_pd(_mm256_mul_pd(column, ax_x), row_x), &bi) ||
        !RoundFour(_mm256_add_pd(_mm256_mul_pd(column, ax_y), row_y), &bj)) {
      break;
    }
    bi = _mm_add_epi32(bi, base);
    bj = _mm_add_epi32(bj, base);
    const __m128i off =
        _mm_or_si128(_mm_or_si128(_mm_cmplt_epi32(bi, zero), _mm_cmplt_epi32(bj, zero)),
                     _mm_or_si128(_mm_cmpgt_epi32(bi, last), _mm_cmpgt_epi32(bj, last)));
    const __m128i index = _mm_add_epi32(_mm_mullo_epi32(bj, stride), bi);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + (i - first)),
                     _mm_blendv_epi8(index, outside, off));
  }
  return i;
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

const int32_t* SampleTables::Get(const Layout& layout, double yaw, const Band& band, bool avx2) {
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
    int i = band.col_lo;
    if (avx2) {
      i = SampleRowAvx2(i - half, band.col_hi - half, ax, row, layout.half_base, n_base, out) +
          half;
    }
    for (; i <= band.col_hi; ++i) {
      out[i - band.col_lo] = SampleCell(i - half, ax, row, layout.half_base, n_base, layout.cell_m);
    }
  }
  return entry.index.data();
}

}  // namespace clutterpick::perception::grasp
