#include "clutterpick/cell/contacts.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace clutterpick::cell {

using core::Vec2;
using core::Vec3;

// Where the supporter rests: against the side face of box k whose outward normal is closest to
// the slide direction, clear of every other box (and of the column above it). Returns the
// fingertip centre and the face's outward normal. When two faces are about equally aligned (a
// slide along the box's diagonal) either holds the box as well, so the second is tried when
// the first is not free: otherwise a yaw differing by a hundredth of a degree would decide
// between a free face and a blocked one.
std::optional<std::pair<Vec3, Vec2>> SupportContact(const core::State& state, int k,
                                                    const Vec2& direction,
                                                    const HandsConfig& hands) {
  const core::YawBox box = state.objects[k].Geometry();
  const core::OrientedRect rect = box.Footprint();
  const Vec2 normals[4] = {rect.AxisX(), rect.AxisY(), -rect.AxisX(), -rect.AxisY()};
  const double depth[4] = {rect.half_extent.x(), rect.half_extent.y(), rect.half_extent.x(),
                           rect.half_extent.y()};
  // Faces by alignment with the direction, near-ties in face order: the insertion sort that
  // std::stable_sort runs on four elements, without the buffer it would allocate.
  auto better = [&](int a, int b) {
    return normals[a].dot(direction) > normals[b].dot(direction) + 1e-9;
  };
  int order[4] = {0, 1, 2, 3};
  for (int i = 1; i < 4; ++i) {
    const int face = order[i];
    int j = i;
    if (better(face, order[0])) {
      for (; j > 0; --j) order[j] = order[j - 1];
    } else {
      for (; better(face, order[j - 1]); --j) order[j] = order[j - 1];
    }
    order[j] = face;
  }
  constexpr double kEquallyAligned = 0.05;  // cosines: faces within about 4 degrees of a tie
  const double r = hands.fingertip_radius_m;
  const double height = std::max(box.center.z(), box.Bottom() + r + 0.002);
  for (int rank = 0; rank < 2; ++rank) {
    const int face = order[rank];
    if (rank > 0 &&
        normals[face].dot(direction) < normals[order[0]].dot(direction) - kEquallyAligned) {
      break;
    }
    const Vec2 n = normals[face];
    const Vec2 tangent(-n.y(), n.x());
    const double half_length = depth[(face + 1) % 4];
    const double reach = std::max(0.0, half_length - r);
    // Best is where the drag's line of action (through the box's centre along the slide) meets
    // the face: there the contact force has no moment about the box, which would otherwise
    // pivot around the fingertip and slip off it.
    const double aligned = std::clamp(
        depth[face] * direction.dot(tangent) / std::max(direction.dot(n), 1e-6), -reach, reach);
    for (double shift : {0.0, 0.01, -0.01, 0.02, -0.02, 0.04, -0.04}) {
      const double offset = aligned + shift;
      if (std::abs(offset) > reach + 1e-9) continue;
      const Vec2 xy = rect.center + n * (depth[face] + r + 0.002) + tangent * offset;
      const Vec3 point(xy.x(), xy.y(), height);
      bool clear = true;
      for (int j = 0; j < state.size() && clear; ++j) {
        if (j == k || !state.objects[j].present) continue;
        const core::YawBox other = state.objects[j].Geometry();
        if (core::PointBoxDistance(point, other) <= r + 0.001) clear = false;
        // The column the fingertip comes down through.
        if (other.Top() > height - r && other.Footprint().Contains(xy, r + 0.001)) clear = false;
      }
      if (clear) return std::pair{point, n};
    }
  }
  return std::nullopt;
}

// Where the pusher presses: a point of box s's top face that no higher box covers, from which
// the fingertip can sweep `distance` along `direction` without running into another box or the
// supporter. Of those, the one whose push line passes closest to the face's centre.
std::optional<Vec3> PressContact(const core::State& state, int s, const Vec2& direction,
                                 double distance, const std::optional<Vec3>& supporter,
                                 const HandsConfig& hands) {
  const core::YawBox box = state.objects[s].Geometry();
  const core::OrientedRect rect = box.Footprint();
  const double r = hands.fingertip_radius_m;
  const double top = box.Top();
  constexpr double kStep = 0.005;
  constexpr double kMargin = 0.003;
  // Only boxes higher than the top face can cover it or stand in the sweep's way.
  struct Obstacle {
    core::RectFrame footprint;
    bool in_sweep;  // its bottom is below the fingertip's height
  };
  thread_local std::vector<Obstacle> obstacles;  // reused: the planner calls this per slide
  obstacles.clear();
  for (int j = 0; j < state.size(); ++j) {
    if (j == s || !state.objects[j].present) continue;
    const core::YawBox other = state.objects[j].Geometry();
    if (other.Top() <= top + core::kAboveToleranceM) continue;
    obstacles.push_back(
        {core::RectFrame(other.Footprint()), other.Bottom() < top + 2 * r + kMargin});
  }
  const bool supporter_in_sweep =
      supporter && std::abs(supporter->z() - (top + r)) < 2 * r + kMargin;
  auto clear = [&](const Vec2& p, const Vec2& end) {
    for (const Obstacle& o : obstacles) {
      // Covered from above, so the fingertip cannot come down here.
      if (o.footprint.Contains(p, r + kMargin)) return false;
      // In the way of the sweep at the fingertip's height.
      if (o.in_sweep && o.footprint.SegmentIntersects(p, end, r + kMargin)) return false;
    }
    return !(supporter_in_sweep &&
             core::PointSegmentDistance(supporter->head<2>(), p, end) < 2 * r + kMargin);
  };
  const double ax = std::max(0.0, rect.half_extent.x() - r);
  const double ay = std::max(0.0, rect.half_extent.y() - r);
  // A grid of at most kStep spacing, edges and centre lines included (an even count of steps;
  // the tolerance keeps 0.14 / 0.005 from rounding up to 29).
  const int nx = 2 * static_cast<int>(std::ceil(ax / kStep - 1e-9));
  const int ny = 2 * static_cast<int>(std::ceil(ay / kStep - 1e-9));
  const Vec2 axis_x = rect.AxisX(), axis_y = rect.AxisY();
  // Grid point i of n along a half extent, and the point at two such offsets.
  auto grid_offset = [](int i, int n, double half) {
    return n > 0 ? -half + 2.0 * half * i / n : 0.0;
  };
  auto grid_point = [&](double a, double b) { return Vec2(rect.center + a * axis_x + b * axis_y); };
  // The centre is the only point of score 0, and most presses find it clear.
  const Vec2 centre = grid_point(grid_offset(nx / 2, nx, ax), grid_offset(ny / 2, ny, ay));
  if (clear(centre, centre + distance * direction)) return Vec3(centre.x(), centre.y(), top);
  // Where a grown obstacle surely contains the point (it is covered) or the sweep's end (its
  // way is blocked), by a margin beyond rounding: those points `clear` refuses, so they need
  // not be tested. In grid steps along a column, each such region is an interval:
  // |m0 + a dm0 + iy m1| <= bound on both of the obstacle's axes.
  struct Sure {
    double m0[2], dm0[2], m1[2], inverse[2], bound[2];
  };
  thread_local std::vector<Sure> sure;
  sure.clear();
  const double step = ny > 0 ? 2.0 * ay / ny : 0.0;
  for (const Obstacle& o : obstacles) {
    for (int end = 0; end < (o.in_sweep ? 2 : 1); ++end) {
      const Vec2 from =
          end ? Vec2(rect.center - ay * axis_y + distance * direction - o.footprint.center)
              : Vec2(rect.center - ay * axis_y - o.footprint.center);
      Sure s;
      for (int k = 0; k < 2; ++k) {
        const Vec2& axis = k == 0 ? o.footprint.axis_x : o.footprint.axis_y;
        s.m0[k] = from.dot(axis);
        s.dm0[k] = axis_x.dot(axis);
        s.m1[k] = step * axis_y.dot(axis);
        s.inverse[k] = std::abs(s.m1[k]) > 1e-12 ? 1.0 / s.m1[k] : 0.0;
        s.bound[k] = o.footprint.half_extent[k] + r + kMargin - core::kBeyondRoundingM;
      }
      sure.push_back(s);
    }
  }
  // The surely refused rows of column a: bit iy of `refused` (rows 0..ny, 64 to a word).
  const int words = ny / 64 + 1;
  thread_local std::vector<uint64_t> refused;
  refused.resize(words);
  auto refuse_rows = [&](int first, int last) {
    for (int w = first / 64; w <= last / 64; ++w) {
      const int lo = std::max(first - 64 * w, 0), hi = std::min(last - 64 * w, 63);
      refused[w] |= (hi == 63 ? ~0ull : (1ull << (hi + 1)) - 1) & ~((1ull << lo) - 1);
    }
  };
  auto refused_rows = [&](double a) {
    std::fill(refused.begin(), refused.end(), 0ull);
    for (const Sure& s : sure) {
      double lo = 0.0, hi = ny;
      for (int k = 0; k < 2; ++k) {
        const double m0 = s.m0[k] + a * s.dm0[k];
        if (s.inverse[k] == 0.0) {
          if (std::abs(m0) + std::abs(s.m1[k]) * ny > s.bound[k]) hi = -1.0;
          continue;
        }
        const double t0 = (-s.bound[k] - m0) * s.inverse[k], t1 = (s.bound[k] - m0) * s.inverse[k];
        lo = std::max(lo, std::min(t0, t1));
        hi = std::min(hi, std::max(t0, t1));
      }
      if (lo > hi) continue;
      // 0 <= lo <= hi <= ny here, so truncation is the floor, and the ceiling one more where
      // it fell short.
      const int last = static_cast<int>(hi);
      int first = static_cast<int>(lo);
      first += first < lo;
      if (first <= last) refuse_rows(first, last);
    }
  };
  thread_local std::vector<double> along_y;
  along_y.resize(static_cast<size_t>(ny) + 1);
  for (int iy = 0; iy <= ny; ++iy) along_y[iy] = grid_offset(iy, ny, ay);
  // The score, |cross(offset, direction)| + |offset . direction| / 4, is convex in the grid
  // offsets (a, b). Along a column it is piecewise linear in b, so its least value there is at
  // an end or a kink; and the columns' least values rise away from the centre column (a = 0,
  // score 0). Columns are taken outward from the centre, a side ending at the first column that
  // cannot beat the best score found.
  const double cross_a = axis_x.x() * direction.y() - axis_x.y() * direction.x();
  const double cross_b = axis_y.x() * direction.y() - axis_y.y() * direction.x();
  const double dot_a = axis_x.dot(direction), dot_b = axis_y.dot(direction);
  auto score_at = [&](double a, double b) {
    return std::abs(a * cross_a + b * cross_b) + 0.25 * std::abs(a * dot_a + b * dot_b);
  };
  // The column's ends and the kinks between them, in order.
  auto breakpoints = [&](double a, double* b) {
    int n = 0;
    b[n++] = -ay;
    if (cross_b != 0.0) b[n++] = std::clamp(-a * cross_a / cross_b, -ay, ay);
    if (dot_b != 0.0) b[n++] = std::clamp(-a * dot_a / dot_b, -ay, ay);
    b[n++] = ay;
    std::sort(b, b + n);
    return n;
  };
  // The least score along column a, less a margin far beyond the rounding of a score computed
  // at a grid point (offsets of a few dm).
  auto column_floor = [&](double a) {
    double b[4];
    const int n = breakpoints(a, b);
    double floor = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) floor = std::min(floor, score_at(a, b[i]));
    return floor - 1e-9;
  };
  // The scan's order decides between equal scores: the first point of the lowest score in
  // column-major order is the press point, whichever order the columns are visited in.
  std::optional<Vec3> best;
  double best_score = std::numeric_limits<double>::infinity();
  int best_ix = 0, best_iy = 0;
  auto scan_column = [&](int ix) {
    const double a = grid_offset(ix, nx, ax);
    refused_rows(a);
    // The other rows, in order.
    for (int w = 0; w < words; ++w) {
      const int top_bit = std::min(ny - 64 * w, 63);
      uint64_t open = ~refused[w] & (top_bit == 63 ? ~0ull : (1ull << (top_bit + 1)) - 1);
      for (; open != 0; open &= open - 1) {
        const int iy = 64 * w + std::countr_zero(open);
        const Vec2 p = grid_point(a, along_y[iy]);
        // The push's moment arm about the centre turns the box; distance along the push matters
        // less. So rank by the perpendicular offset first.
        const Vec2 offset = p - rect.center;
        const double score = std::abs(offset.x() * direction.y() - offset.y() * direction.x()) +
                             0.25 * std::abs(offset.dot(direction));
        const bool better =
            score < best_score ||
            (score == best_score && best && (ix < best_ix || (ix == best_ix && iy < best_iy)));
        if (!better || !clear(p, p + distance * direction)) continue;
        best = Vec3(p.x(), p.y(), top);
        best_score = score;
        best_ix = ix;
        best_iy = iy;
      }
    }
  };
  int left = nx / 2, right = nx / 2 + 1;
  double left_floor = column_floor(grid_offset(left, nx, ax));
  constexpr double kNone = std::numeric_limits<double>::infinity();
  double right_floor = right <= nx ? column_floor(grid_offset(right, nx, ax)) : kNone;
  while (true) {
    const bool left_open = left >= 0 && left_floor <= best_score;
    const bool right_open = right <= nx && right_floor <= best_score;
    if (!left_open && !right_open) break;
    if (left_open && (!right_open || left_floor <= right_floor)) {
      scan_column(left--);
      left_floor = left >= 0 ? column_floor(grid_offset(left, nx, ax)) : kNone;
    } else {
      scan_column(right++);
      right_floor = right <= nx ? column_floor(grid_offset(right, nx, ax)) : kNone;
    }
  }
  return best;
}

}  // namespace clutterpick::cell
