#include "clutterpick/perception/graspability.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "clutterpick/core/cpu.h"

namespace clutterpick::perception {

using core::Vec2;

GraspabilityEvaluator::GraspabilityEvaluator(const GraspabilityConfig& config) : config_(config) {}

namespace {

// Scores closer than this are a tie.
constexpr double kScoreTie = 0.02;
// What a degree of slant from square costs a grasp's rank (not its score): 0.1 at 10 degrees.
constexpr double kSlantCostPerDeg = 0.01;
// Closing directions closer than this are one (half a degree).
constexpr double kSameDirectionRad = 0.5 * std::numbers::pi / 180.0;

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
// roundings (no FMA). Returns the first column not done, where a value came near a half.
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
__attribute__((always_inline)) inline int SpanSum(const int* rows, int n, int i0, int i1) {
  i0 = std::max(i0, 0);
  i1 = std::min(i1, n - 1);
  if (i0 > i1) return 0;
  return rows[i1 + 1] - rows[i0];
}

__attribute__((target("avx2"), always_inline)) inline __m256i LoadEight(const int* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// The mask test of one row of jaw centres [i, i_end], eight at a time, where no span needs
// clipping (every read lies inside the row): an object cell, `min_contact` object cells between
// the pads, none of the collision cells under either finger. Sets `pass[i - first]` to 1 or 0;
// returns the first centre not done.
__attribute__((target("avx2"))) int MaskRowAvx2(int i, int i_end, const uint8_t* cells,
                                                const int* object_rows, const int* collision_rows,
                                                int contact_half, int min_contact, int finger_in,
                                                int finger_out, uint8_t* pass) {
  const __m256i object_bit = _mm256_set1_epi32(kCellObject);
  const __m256i below = _mm256_set1_epi32(min_contact - 1);
  const __m256i zero = _mm256_setzero_si256();
  const int first = i;
  for (; i + 7 <= i_end; i += 8) {
    const __m256i bits =
        _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(cells + i)));
    const __m256i object = _mm256_cmpeq_epi32(_mm256_and_si256(bits, object_bit), object_bit);
    const __m256i contact = _mm256_sub_epi32(LoadEight(object_rows + i + contact_half + 1),
                                             LoadEight(object_rows + i - contact_half));
    const __m256i left = _mm256_sub_epi32(LoadEight(collision_rows + i - finger_in + 1),
                                          LoadEight(collision_rows + i - finger_out));
    const __m256i right = _mm256_sub_epi32(LoadEight(collision_rows + i + finger_out + 1),
                                           LoadEight(collision_rows + i + finger_in));
    const __m256i ok = _mm256_and_si256(
        _mm256_and_si256(object, _mm256_cmpgt_epi32(contact, below)),
        _mm256_and_si256(_mm256_cmpeq_epi32(left, zero), _mm256_cmpeq_epi32(right, zero)));
    const int mask = _mm256_movemask_ps(_mm256_castsi256_ps(ok));
    for (int k = 0; k < 8; ++k) pass[i - first + k] = (mask >> k) & 1;
  }
  return i;
}

// The base map's cells [c, c_end] of one row, eight at a time: the object's own where it is the
// highest box there, a collision where another box stands above `level`. Returns the first cell
// not done.
__attribute__((target("avx2"))) int ClassifyRowAvx2(int c, int c_end, const int* top_box,
                                                    const float* height, int object, float level,
                                                    uint8_t* base) {
  const __m256i own_id = _mm256_set1_epi32(object);
  const __m256 level_v = _mm256_set1_ps(level);
  const __m256i object_bit = _mm256_set1_epi32(kCellObject);
  const __m256i collision_bit = _mm256_set1_epi32(kCellCollision);
  for (; c + 7 <= c_end; c += 8) {
    const __m256i own = _mm256_cmpeq_epi32(LoadEight(top_box + c), own_id);
    const __m256i above =
        _mm256_castps_si256(_mm256_cmp_ps(_mm256_loadu_ps(height + c), level_v, _CMP_GT_OQ));
    const __m256i cells =
        _mm256_or_si256(_mm256_and_si256(own, object_bit),
                        _mm256_andnot_si256(own, _mm256_and_si256(above, collision_bit)));
    // Eight 32-bit values below 256 to eight bytes.
    const __m128i words =
        _mm_packs_epi32(_mm256_castsi256_si128(cells), _mm256_extracti128_si256(cells, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(base + c), _mm_packus_epi16(words, words));
  }
  return c;
}

// Integral images of two bits of `map` at once, over rows [row_lo, row_hi] (the map is empty
// elsewhere): rows up to the band's first are zero. The masks read no row past the band's, so
// those rows are left as they were. Only columns [col_lo, col_hi] of the band hold cells, so
// each row's sums start there and stay flat past it.
void Integrate(const std::vector<uint8_t>& map, int n, int row_lo, int row_hi, int col_lo,
               int col_hi, uint8_t bit_a, std::vector<int>& sum_a, uint8_t bit_b,
               std::vector<int>& sum_b) {
  const int stride = n + 1;
  sum_a.resize(static_cast<size_t>(stride) * stride);
  sum_b.resize(static_cast<size_t>(stride) * stride);
  std::fill_n(sum_a.begin(), static_cast<size_t>(row_lo + 1) * stride, 0);
  std::fill_n(sum_b.begin(), static_cast<size_t>(row_lo + 1) * stride, 0);
  for (int j = row_lo; j <= row_hi; ++j) {
    int row_a = 0, row_b = 0;
    const uint8_t* cells = map.data() + j * n;
    const int* above_a = sum_a.data() + j * stride;
    const int* above_b = sum_b.data() + j * stride;
    int* out_a = sum_a.data() + (j + 1) * stride;
    int* out_b = sum_b.data() + (j + 1) * stride;
    std::fill_n(out_a, col_lo + 1, 0);
    std::fill_n(out_b, col_lo + 1, 0);
    for (int i = col_lo; i <= col_hi; ++i) {
      row_a += (cells[i] & bit_a) ? 1 : 0;
      row_b += (cells[i] & bit_b) ? 1 : 0;
      out_a[i + 1] = above_a[i + 1] + row_a;
      out_b[i + 1] = above_b[i + 1] + row_b;
    }
    std::fill(out_a + col_hi + 2, out_a + stride, out_a[col_hi + 1]);
    std::fill(out_b + col_hi + 2, out_b + stride, out_b[col_hi + 1]);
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

}  // namespace

bool GraspabilityEvaluator::UseAvx2() const { return config_.avx2 && core::CpuHasAvx2(); }

GraspabilityEvaluator::Reach GraspabilityEvaluator::ReachCells(double cell_m) const {
  Reach reach;
  reach.blur_half = static_cast<int>(std::ceil(3.0 * config_.blur_sigma_m / cell_m));
  reach.center_reach =
      static_cast<int>(std::ceil(config_.max_center_offset_m / cell_m)) + reach.blur_half;
  reach.finger_pad_half = static_cast<int>(
      std::ceil((0.5 * config_.gripper.pad_width_m + config_.finger_margin_m) / cell_m));
  return reach;
}

int GraspabilityEvaluator::ColumnHalf(const Layout& layout) const {
  // The columns of the rotated map anything reads: the masks from the window of centres (out
  // to the fully open fingers' outer faces), and the object's cells, whose extent sets the
  // window. The rest stay empty.
  const cell::GripperConfig& g = config_.gripper;
  const int finger_reach = static_cast<int>(std::ceil(
      (0.5 * g.max_opening_m + g.finger_thickness_m + config_.finger_margin_m) / layout.cell_m));
  return std::max(ReachCells(layout.cell_m).center_reach + finger_reach, layout.object_reach);
}

GraspabilityEvaluator::Layout GraspabilityEvaluator::MakeLayout(const Vec2& center, double radius_m,
                                                                double cell_m) const {
  const cell::GripperConfig& g = config_.gripper;
  // The gripper's frame must reach the outer face of a fully open finger around every point of
  // the object; the axis-aligned base map must hold that frame at every orientation.
  const double reach_m = radius_m + 0.5 * g.max_opening_m + g.finger_thickness_m +
                         config_.finger_margin_m + 3.0 * config_.blur_sigma_m;
  Layout layout;
  layout.center = center;
  layout.cell_m = cell_m;
  layout.half_rotated = static_cast<int>(std::ceil(reach_m / cell_m));
  layout.object_reach = layout.half_rotated;
  // The search reads only the band of rows its masks reach from the window of centres: a cell
  // of the band lies within hypot(half_rotated, band) cells of the centre at any orientation,
  // and one more for the rounding.
  const int band = ReachCells(cell_m).band();
  layout.half_base =
      std::min(static_cast<int>(std::ceil(reach_m * std::numbers::sqrt2 / cell_m)) + 1,
               static_cast<int>(std::ceil(std::hypot(layout.half_rotated, band))) + 1);
  return layout;
}

GraspEvaluation GraspabilityEvaluator::Evaluate(const std::function<uint8_t(const Vec2&)>& classify,
                                                const core::OrientedRect& own_top,
                                                const Vec2& center, double radius_m, double cell_m,
                                                std::optional<double> object_yaw) {
  const Layout layout = MakeLayout(center, radius_m, cell_m);
  const int n_base = layout.n_base();
  base_.assign(static_cast<size_t>(n_base) * n_base, 0);
  for (int j = 0; j < n_base; ++j) {
    for (int i = 0; i < n_base; ++i) {
      base_[j * n_base + i] =
          classify(center + cell_m * Vec2(i - layout.half_base, j - layout.half_base));
    }
  }
  return Search(layout, own_top, 2.0, object_yaw);
}

const int32_t* GraspabilityEvaluator::SampleTable(const Layout& layout, double yaw, int row_lo,
                                                  int row_hi, int col_lo, int col_hi) {
  for (SampleTableEntry& entry : sample_tables_) {
    if (entry.yaw == yaw && entry.cell_m == layout.cell_m && entry.half_base == layout.half_base &&
        entry.half_rotated == layout.half_rotated && entry.row_lo == row_lo &&
        entry.row_hi == row_hi && entry.col_lo == col_lo && entry.col_hi == col_hi) {
      ++entry.uses;
      return entry.index.data();
    }
  }
  // A new direction takes the place of the least used one once the tables are full: the fixed
  // fan's directions, asked of every state, stay. Uses fade every few hundred new directions,
  // so that those of a box no longer asked about give way.
  constexpr size_t kTables = 32;
  if (sample_tables_.size() < kTables) {
    sample_tables_.emplace_back();
  } else {
    std::iter_swap(std::min_element(sample_tables_.begin(), sample_tables_.end(),
                                    [](const auto& a, const auto& b) { return a.uses < b.uses; }),
                   sample_tables_.end() - 1);
    if (++sample_table_misses_ % 512 == 0) {
      for (SampleTableEntry& entry : sample_tables_) entry.uses /= 2;
    }
  }
  SampleTableEntry& entry = sample_tables_.back();
  entry = {yaw,
           layout.cell_m,
           layout.half_base,
           layout.half_rotated,
           row_lo,
           row_hi,
           col_lo,
           col_hi,
           1,
           std::move(entry.index)};
  // The gripper's frame as Search turns it.
  const Vec2 ax(std::cos(yaw), std::sin(yaw));
  const Vec2 ay(-ax.y(), ax.x());
  const int n_base = layout.n_base();
  const int cols = col_hi - col_lo + 1;
  entry.index.resize(static_cast<size_t>(row_hi - row_lo + 1) * cols);
  const bool avx2 = UseAvx2();
  for (int j = row_lo; j <= row_hi; ++j) {
    const Vec2 row = (j - layout.half_rotated) * ay;
    int32_t* out = entry.index.data() + static_cast<size_t>(j - row_lo) * cols;
    int i = col_lo;
    if (avx2) {
      i = SampleRowAvx2(i - layout.half_rotated, col_hi - layout.half_rotated, ax, row,
                        layout.half_base, n_base, out) +
          layout.half_rotated;
    }
    for (; i <= col_hi; ++i) {
      out[i - col_lo] =
          SampleCell(i - layout.half_rotated, ax, row, layout.half_base, n_base, layout.cell_m);
    }
  }
  return entry.index.data();
}

GraspEvaluation GraspabilityEvaluator::Search(const Layout& layout,
                                              const core::OrientedRect& own_top, double stop_above,
                                              std::optional<double> object_yaw) {
  const cell::GripperConfig& g = config_.gripper;
  const Vec2& center = layout.center;
  const double cell_m = layout.cell_m;
  const int half_rotated = layout.half_rotated;
  const int n = layout.n();
  const Reach reach = ReachCells(cell_m);

  // Mask extents in cells, measured from the gripper's centre along its closing axis (x') and
  // across it (y'). A cell belongs to a mask when its centre lies inside.
  const int pad_half = static_cast<int>(std::floor(0.5 * g.pad_width_m / cell_m));
  const int finger_pad_half = reach.finger_pad_half;
  const int pad_cells = 2 * pad_half + 1;
  const int min_contact_cells =
      pad_cells * std::max(1, static_cast<int>(std::lround(config_.min_contact_m / cell_m)));

  const int blur_half = reach.blur_half;
  kernel_.resize(2 * blur_half + 1);
  double kernel_total = 0.0;
  for (int k = -blur_half; k <= blur_half; ++k) {
    const double x = k * cell_m / config_.blur_sigma_m;
    kernel_[k + blur_half] = static_cast<float>(std::exp(-0.5 * x * x));
    kernel_total += kernel_[k + blur_half];
  }
  for (float& k : kernel_) k = static_cast<float>(k / kernel_total);

  const double center_limit_sq = config_.max_center_offset_m * config_.max_center_offset_m;
  const int center_reach = reach.center_reach;
  const int col_half = ColumnHalf(layout);
  const int col_lo = std::max(0, half_rotated - col_half);
  const int col_hi = std::min(n - 1, half_rotated + col_half);
  // Closing directions over [0, pi): across the object's own sides and slightly slanted from
  // them, square first (a decision can stop there); then the fixed fan, without a direction
  // already there. Each direction's slant is its angle from the nearest of the object's sides
  // (none without an orientation).
  yaws_.clear();
  slants_deg_.clear();
  const double degree = std::numbers::pi / 180.0;
  auto slant_of = [&](double yaw) {
    if (!object_yaw) return 0.0;
    const double off = std::remainder(yaw - *object_yaw, 0.5 * std::numbers::pi);
    return std::abs(off) / degree;
  };
  auto add = [&](double yaw) {
    yaw = std::fmod(yaw, std::numbers::pi);
    if (yaw < 0.0) yaw += std::numbers::pi;
    for (const double y : yaws_) {
      const double apart = std::abs(y - yaw);
      if (std::min(apart, std::numbers::pi - apart) < kSameDirectionRad) return;
    }
    yaws_.push_back(yaw);
    slants_deg_.push_back(slant_of(yaw));
  };
  if (object_yaw && config_.slant_step_deg > 0.0) {
    const int slants = static_cast<int>(config_.max_slant_deg / config_.slant_step_deg + 1e-9);
    for (int k = 0; k <= slants; ++k) {
      for (const double sign : {1.0, -1.0}) {
        for (const double side : {0.0, 0.5 * std::numbers::pi}) {
          add(*object_yaw + side + sign * k * config_.slant_step_deg * degree);
        }
      }
    }
  }
  for (int k = 0; k < config_.orientations; ++k) add(std::numbers::pi * k / config_.orientations);

  GraspEvaluation best;
  double best_rank = -1.0;
  std::vector<float>& row_blurred = row_blurred_;
  const bool avx2 = UseAvx2();
  for (size_t d = 0; d < yaws_.size(); ++d) {
    const double yaw = yaws_[d];
    const double slant_deg = slants_deg_[d];
    const Vec2 ax(std::cos(yaw), std::sin(yaw));
    const Vec2 ay(-ax.y(), ax.x());
    int i_lo = n, i_hi = -1, j_lo = n, j_hi = -1;  // cells of the object
    // Only the band of rows the masks can reach from the window of centres is needed: only it
    // is cleared, filled and read.
    const int row_lo = std::max(0, half_rotated - reach.band());
    const int row_hi = std::min(n - 1, half_rotated + reach.band());
    // The band's cells outside [col_lo, col_hi] are never read.
    rotated_.resize(static_cast<size_t>(n) * n);
    for (int j = row_lo; j <= row_hi; ++j) {
      std::fill_n(rotated_.begin() + static_cast<size_t>(j) * n + col_lo, col_hi - col_lo + 1, 0);
    }
    const int cols = col_hi - col_lo + 1;
    const int32_t* sample = SampleTable(layout, yaw, row_lo, row_hi, col_lo, col_hi);
    for (int j = row_lo; j <= row_hi; ++j) {
      const int32_t* from = sample + static_cast<size_t>(j - row_lo) * cols;
      for (int i = col_lo; i <= col_hi; ++i) {
        const int32_t source = from[i - col_lo];
        if (source < 0) continue;
        const uint8_t cell = base_[source];
        rotated_[j * n + i] = cell;
        if (cell & kCellObject) {
          i_lo = std::min(i_lo, i);
          i_hi = std::max(i_hi, i);
          j_lo = std::min(j_lo, j);
          j_hi = std::max(j_hi, j);
        }
      }
    }
    if (i_hi < 0) return best;  // no visible top at all
    Integrate(rotated_, n, row_lo, row_hi, col_lo, col_hi, kCellObject, object_sum_, kCellCollision,
              collision_sum_);
    // The object's own top in the gripper's frame, and per row of jaw centres the span of it
    // between the pads' edges: the fingers come down outside that span, exactly (a box that
    // only just fits the open gripper has 1 to 2 mm a side, under a cell of the planner's map).
    std::array<Vec2, 4> own_corners = own_top.Corners();
    for (Vec2& corner : own_corners) {
      const Vec2 rel = corner - center;
      corner = Vec2(rel.dot(ax), rel.dot(ay));
    }
    own_lo_.assign(n, 0.0);
    own_hi_.assign(n, 0.0);
    own_in_band_.assign(n, 0);
    // Steeper than the slants searched around the box's own sides (a direction of the fixed
    // fan), the jaw meets the box at two corners and turns it as it closes; the fingers must
    // then clear the whole box, not only its span between the pads (Scene B, 9: a jaw 34
    // degrees off a 10 x 14 cm target fitted between the pads, turned it into a neighbour 1 cm
    // away, and the grasp failed).
    const double band = slant_deg > config_.max_slant_deg + 1e-9
                            ? std::numeric_limits<double>::infinity()
                            : 0.5 * g.pad_width_m;
    for (int j = row_lo; j <= row_hi; ++j) {
      const double v = (j - half_rotated) * cell_m;
      own_in_band_[j] = RangeInBand(own_corners, v - band, v + band, &own_lo_[j], &own_hi_[j]);
    }

    // The window of gripper centres: the object's cells near the top's centre, and the blur
    // around them.
    const int wi0 = std::max({0, i_lo - blur_half, half_rotated - center_reach});
    const int wi1 = std::min({n - 1, i_hi + blur_half, half_rotated + center_reach});
    const int wj0 = std::max({0, j_lo - blur_half, half_rotated - center_reach});
    const int wj1 = std::min({n - 1, j_hi + blur_half, half_rotated + center_reach});
    if (wi0 > wi1 || wj0 > wj1) continue;
    const int ww = wi1 - wi0 + 1;
    const int wh = wj1 - wj0 + 1;
    // The window's cells that can be scored: within max_center_offset_m of the centre (a cell
    // more, against rounding).
    const int scored_reach = static_cast<int>(std::ceil(config_.max_center_offset_m / cell_m)) + 1;
    const int scored_i0 = std::max(0, half_rotated - scored_reach - wi0);
    const int scored_i1 = std::min(ww - 1, half_rotated + scored_reach - wi0);
    const int scored_j0 = std::max(0, half_rotated - scored_reach - wj0);
    const int scored_j1 = std::min(wh - 1, half_rotated + scored_reach - wj0);
    // Per row of centres, the integral images' difference across the pads' rows (the object)
    // and the fingers' rows (collisions): a box sum over those rows is then two reads.
    const int stride = n + 1;
    band_object_.resize(static_cast<size_t>(wh) * stride);
    band_collision_.resize(static_cast<size_t>(wh) * stride);
    for (int j = wj0; j <= wj1; ++j) {
      RowsDifference(object_sum_, n, j - pad_half, j + pad_half,
                     band_object_.data() + static_cast<size_t>(j - wj0) * stride);
      RowsDifference(collision_sum_, n, j - finger_pad_half, j + finger_pad_half,
                     band_collision_.data() + static_cast<size_t>(j - wj0) * stride);
    }

    for (double opening = config_.opening_step_m; opening <= g.max_opening_m + 1e-9;
         opening += config_.opening_step_m) {
      const double half_opening = 0.5 * opening;
      const int contact_half = static_cast<int>(std::floor(half_opening / cell_m));
      const int finger_in =
          static_cast<int>(std::floor((half_opening - config_.finger_margin_m) / cell_m));
      const int finger_out = static_cast<int>(
          std::ceil((half_opening + g.finger_thickness_m + config_.finger_margin_m) / cell_m));

      graspable_.assign(static_cast<size_t>(ww) * wh, 0.0f);
      row_any_.assign(wh, 0);  // whether a row of graspable_ has a graspable centre
      bool any = false;
      // Where every span of the window's rows lies inside the map, the masks need no clipping
      // and are tested eight centres at a time.
      const int span = std::max({contact_half, finger_out, std::abs(finger_in)});
      const bool unclipped = avx2 && wi0 - span >= 0 && wi1 + span + 1 <= n;
      pass_.resize(static_cast<size_t>(ww) + 8);
      for (int j = wj0; j <= wj1; ++j) {
        const int* object_rows = band_object_.data() + static_cast<size_t>(j - wj0) * stride;
        const int* collision_rows = band_collision_.data() + static_cast<size_t>(j - wj0) * stride;
        const int vector_end =
            unclipped
                ? MaskRowAvx2(wi0, wi1, rotated_.data() + j * n, object_rows, collision_rows,
                              contact_half, min_contact_cells, finger_in, finger_out, pass_.data())
                : wi0;
        for (int i = wi0; i <= wi1; ++i) {
          if (i < vector_end) {
            if (!pass_[i - wi0]) continue;
          } else {
            if (!(rotated_[j * n + i] & kCellObject)) continue;
            const int contact = SpanSum(object_rows, n, i - contact_half, i + contact_half);
            if (contact < min_contact_cells) continue;
            const int left = SpanSum(collision_rows, n, i - finger_out, i - finger_in);
            if (left > 0) continue;
            const int right = SpanSum(collision_rows, n, i + finger_in, i + finger_out);
            if (right > 0) continue;
          }
          // The object itself lies between the fingers, without the margin kept from a
          // neighbour's edge (which the image places to a pixel or two).
          if (own_in_band_[j]) {
            const double u = (i - half_rotated) * cell_m;
            if (own_lo_[j] <= u - half_opening || own_hi_[j] >= u + half_opening) continue;
          }
          graspable_[(j - wj0) * ww + (i - wi0)] = 1.0f;
          row_any_[j - wj0] = 1;
          any = true;
        }
      }
      if (!any) continue;

      // Separable Gaussian blur; positions outside the window are not graspable. Only centres
      // near the top's centre are scored (below), so only their blurred values are made: the
      // rows' blur in their columns, the columns' blur at them.
      // Only values made below are read: no clearing. A row or column window with nothing
      // graspable blurs to zero.
      row_blurred.resize(graspable_.size());
      const int blurred_j0 = std::max(0, scored_j0 - blur_half);
      const int blurred_j1 = std::min(wh - 1, scored_j1 + blur_half);
      for (int j = blurred_j0; j <= blurred_j1; ++j) {
        if (!row_any_[j]) {
          std::fill_n(row_blurred.begin() + j * ww + scored_i0, scored_i1 - scored_i0 + 1, 0.0f);
          continue;
        }
        // Tap by tap over the row, so that the loop over cells vectorises; each cell still sums
        // its taps in order.
        float* __restrict out = row_blurred.data() + j * ww;
        const float* __restrict row = graspable_.data() + j * ww;
        std::fill(out + scored_i0, out + scored_i1 + 1, 0.0f);
        for (int d = -blur_half; d <= blur_half; ++d) {
          const float weight = kernel_[d + blur_half];
          const int i0 = std::max(scored_i0, -d), i1 = std::min(scored_i1, ww - 1 - d);
          for (int i = i0; i <= i1; ++i) out[i] += weight * row[i + d];
        }
      }
      blurred_.resize(graspable_.size());
      for (int j = scored_j0; j <= scored_j1; ++j) {
        const int near0 = std::max(0, j - blur_half), near1 = std::min(wh - 1, j + blur_half);
        if (std::find(row_any_.begin() + near0, row_any_.begin() + near1 + 1, 1) ==
            row_any_.begin() + near1 + 1) {
          std::fill_n(blurred_.begin() + j * ww + scored_i0, scored_i1 - scored_i0 + 1, 0.0f);
          continue;
        }
        float* __restrict out = blurred_.data() + j * ww;
        std::fill(out + scored_i0, out + scored_i1 + 1, 0.0f);
        for (int d = std::max(-blur_half, -j); d <= std::min(blur_half, wh - 1 - j); ++d) {
          const float weight = kernel_[d + blur_half];
          const float* __restrict row = row_blurred.data() + (j + d) * ww;
          for (int i = scored_i0; i <= scored_i1; ++i) out[i] += weight * row[i];
        }
      }
      // The best centre of this orientation and opening. Among nearly equal scores, the
      // smaller opening wins (the gripper then closes across the box's narrower side and
      // sweeps less of the clutter).
      double top_score = 0.0;
      double top_ranked = 1e-9;
      int top_cell = -1;
      for (int cj = scored_j0; cj <= scored_j1; ++cj) {
        for (int ci = scored_i0; ci <= scored_i1; ++ci) {
          const int c = cj * ww + ci;
          // The jaw closes near the top's centre: a pinch at a corner scores on masks alone but
          // twists the box out of the fingers.
          const double du = (ci + wi0 - half_rotated) * cell_m;
          const double dv = (cj + wj0 - half_rotated) * cell_m;
          const double off_sq = du * du + dv * dv;
          if (off_sq > center_limit_sq) continue;
          // Equal scores: the centre nearest the top's centre.
          const double ranked = blurred_[c] - 1e-3 * off_sq / center_limit_sq;
          if (ranked > top_ranked) {
            top_ranked = ranked;
            top_score = blurred_[c];
            top_cell = c;
          }
        }
      }
      top_score = std::min(1.0, top_score);
      // Grasps are ranked by score less a cost of slant: a slanted grasp wins only where the
      // square one is blocked or far less robust.
      const double rank = top_score - kSlantCostPerDeg * slant_deg;
      bool better = rank > best_rank + kScoreTie;
      if (!better && best.pose && rank > best_rank - kScoreTie) {
        const double best_opening = best.pose->opening_m;
        better = opening < best_opening - 1e-9 ||
                 (opening < best_opening + 1e-9 && rank > best_rank + 1e-9);
      }
      if (top_cell >= 0 && better) {
        best.score = top_score;
        best_rank = rank;
        const int i = top_cell % ww;
        const int j = top_cell / ww;
        const Vec2 offset =
            cell_m * ((i + wi0 - half_rotated) * ax + (j + wj0 - half_rotated) * ay);
        best.pose = cell::GraspPose{center + offset, yaw, opening};
        if (best.score > stop_above) return best;
      }
    }
  }
  return best;
}

GraspEvaluation GraspabilityEvaluator::EvaluateOnState(const core::State& state, int object,
                                                       bool decide_only,
                                                       std::optional<double> occlusion) {
  const core::ObjectState& box = state.objects[object];
  if (!box.present) return {};
  GraspEvaluation result;
  result.occlusion = occlusion ? *occlusion : core::OcclusionRatio(state, object);
  // The occlusion rule is cheap and decides most states of a pile alone.
  if (decide_only && result.occlusion >= config_.rule.max_occlusion) return result;

  const core::OrientedRect footprint = box.Geometry().Footprint();
  Layout layout = MakeLayout(footprint.center, footprint.half_extent.norm(), config_.state_cell_m);
  // A cell of the object has its centre in the footprint, and a rotated cell samples a base
  // cell within a cell of it.
  layout.object_reach = std::min(
      layout.half_rotated,
      static_cast<int>(std::ceil(footprint.half_extent.norm() / config_.state_cell_m)) + 2);
  // Pads reach the insertion depth below the top, less for a thin box (as the world's gripper).
  const double level = box.Top() - cell::PadDepth(config_.gripper, box.size.z());

  // A height map of the boxes around the object, painted lowest first, then binarised. Only
  // the square of base cells the search samples is painted: its band of rows and columns, at
  // any orientation, lies within hypot(columns, band) cells of the centre, and the rounding
  // adds one.
  const int n_base = layout.n_base();
  const double cell = layout.cell_m;
  const Vec2 origin = footprint.center - cell * Vec2::Constant(layout.half_base);
  const int painted = std::min(
      layout.half_base,
      static_cast<int>(std::ceil(std::hypot(ColumnHalf(layout), ReachCells(cell).band()))) + 1);
  const int lo_cell = layout.half_base - painted, hi_cell = layout.half_base + painted;
  height_.resize(static_cast<size_t>(n_base) * n_base);
  top_box_.resize(static_cast<size_t>(n_base) * n_base);
  for (int j = lo_cell; j <= hi_cell; ++j) {
    std::fill_n(height_.begin() + j * n_base + lo_cell, hi_cell - lo_cell + 1, -1.0f);
    std::fill_n(top_box_.begin() + j * n_base + lo_cell, hi_cell - lo_cell + 1, -1);
  }
  order_.clear();
  for (int i = 0; i < state.size(); ++i) {
    if (state.objects[i].present) order_.push_back(i);
  }
  std::sort(order_.begin(), order_.end(),
            [&](int a, int b) { return state.objects[a].Top() < state.objects[b].Top(); });
  for (int i : order_) {
    const core::ObjectState& other = state.objects[i];
    const core::OrientedRect rect = other.Geometry().Footprint();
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
    const float top = static_cast<float>(other.Top());
    const core::RectFrame frame(rect);
    for (int j = j0; j <= j1; ++j) {
      // Along the row a cell centre's coordinates in the box's frame are affine in k: the cells
      // surely inside (by core::kBeyondRoundingM) are painted untested, those surely outside
      // skipped, and only the few between tested.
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
          height_[j * n_base + k] = top;
          top_box_[j * n_base + k] = i;
        }
      }
    }
  }
  // A float height is above `level` exactly when it is above the largest float not above it:
  // the comparison stays in floats, and the loop without branches.
  float level_f = static_cast<float>(level);
  if (static_cast<double>(level_f) > level) level_f = std::nextafter(level_f, -1e30f);
  base_.assign(static_cast<size_t>(n_base) * n_base, 0);
  const bool avx2 = UseAvx2();
  for (int j = lo_cell; j <= hi_cell; ++j) {
    const int row = j * n_base;
    int c = row + lo_cell;
    if (avx2) {
      c = ClassifyRowAvx2(c, row + hi_cell, top_box_.data(), height_.data(), object, level_f,
                          base_.data());
    }
    for (; c <= row + hi_cell; ++c) {
      const bool own = top_box_[c] == object;
      base_[c] = static_cast<uint8_t>((own ? kCellObject : 0) |
                                      (!own && height_[c] > level_f ? kCellCollision : 0));
    }
  }

  const GraspEvaluation found =
      Search(layout, footprint, decide_only ? config_.rule.threshold + kScoreTie : 2.0, box.yaw);
  result.score = found.score;
  result.pose = found.pose;
  result.graspable = config_.rule.Graspable(result.score, result.occlusion);
  return result;
}

}  // namespace clutterpick::perception
