#include "slide_geometry.h"

#include <algorithm>
#include <span>

#include "clutterpick/core/coverage.h"

namespace clutterpick::model {

namespace {

using Table = std::array<std::array<double, kSlots>, kSlots>;
using Boxes = std::array<core::YawBox, kSlots>;

// Boxes beside each other (not one on the other) when their heights overlap by more than the
// resting gap.
bool SideBySide(const core::YawBox& a, const core::YawBox& b, double rest_gap_m) {
  return std::min(a.Top(), b.Top()) - std::max(a.Bottom(), b.Bottom()) > rest_gap_m;
}

double Clamped(double margin) { return std::clamp(margin, -kMarginClampM, kMarginClampM); }

// resting[k][j]: the area over which box k rests on box j now (cell::RestsOn), else 0.
Table RestingAreas(const core::State& slots, PairOverlaps& overlaps,
                   const cell::SupportTolerances& support) {
  Table resting{};
  for (int k = 0; k < kSlots; ++k) {
    for (int j = 0; j < kSlots; ++j) {
      if (cell::RestsOn(slots, k, j, support)) resting[k][j] = overlaps.Still(k, j);
    }
  }
  return resting;
}

// "carry": the boxes that move, grown from slot 0 pass after pass until nothing changes; a box
// that would move but runs into one that stays is marked blocked in `out` and stays.
std::array<bool, kSlots> CarriedBoxes(const core::State& slots, const Boxes& boxes,
                                      PairOverlaps& overlaps, const Table& resting, bool held,
                                      double rest_gap_m, std::array<SlideGeometry, kSlots>& out) {
  auto runs_into = [&](int k, int j) {  // k, moved by the shift, runs into j where it is now
    if (!SideBySide(boxes[k], boxes[j], rest_gap_m)) return false;
    return overlaps.Moved(k, j) - overlaps.Still(k, j) > kCollisionAreaM2;
  };
  std::array<bool, kSlots> moving{};
  moving[0] = true;
  for (bool grew = true; grew;) {
    grew = false;
    for (int k = 1; k < kSlots; ++k) {
      if (!slots.objects[k].present || moving[k] || out[k].blocked || (k == 1 && held)) continue;
      double on_moving = 0.0, on_still = 0.0;
      for (int j = 0; j < kSlots; ++j) (moving[j] ? on_moving : on_still) += resting[k][j];
      bool pushed = false;
      for (int j = 0; j < kSlots && !pushed; ++j) pushed = moving[j] && runs_into(j, k);
      if (on_moving <= on_still && !pushed) continue;
      if (held && runs_into(k, 1)) {
        out[k].blocked = true;
        continue;
      }
      moving[k] = grew = true;
    }
  }
  // A carried box that runs into a blocked one is blocked too (any other box in its way was
  // pushed along).
  for (int k = 1; k < kSlots; ++k) {
    if (!moving[k]) continue;
    for (int j = 0; j < kSlots; ++j) {
      if (j != k && slots.objects[j].present && !moving[j] && runs_into(k, j)) {
        out[k].blocked = true;
      }
    }
  }
  for (int k = 1; k < kSlots; ++k) {
    if (out[k].blocked) moving[k] = false;
  }
  return moving;
}

// Each box's cover and support margin under "stay" and under "carry" into `out`.
void SupportAfter(const core::State& slots, const Boxes& boxes, const PairOverlaps& overlaps,
                  const Table& resting, const std::array<bool, kSlots>& moving, double rest_gap_m,
                  std::array<SlideGeometry, kSlots>& out) {
  std::array<const core::RectFrame*, kSlots> stay, carry;
  for (int k = 0; k < kSlots; ++k) {
    stay[k] = k == 0 ? &overlaps.Shifted(0) : &overlaps.footprints()[k];
    carry[k] = moving[k] ? &overlaps.Shifted(k) : &overlaps.footprints()[k];
  }
  for (int k = 0; k < kSlots; ++k) {
    if (!slots.objects[k].present) continue;
    out[k].carried = k != 0 && moving[k];
    if (k != 0) {
      out[k].over_moved = core::RectOverlapArea(*stay[k], *stay[0]) / stay[k]->Area();
    }
    if (boxes[k].Bottom() < rest_gap_m) continue;  // on the table
    // Slot 0 moves under both hypotheses and a box that does not ride along stays under both:
    // where k and all its supports are such, "carry" asks the margin "stay" has worked out.
    bool same_footprints = k == 0 || !moving[k];
    std::array<core::RectFrame, kSlots> supports_stay, supports_carry;
    std::array<core::Polygon, kSlots> covers;
    int count = 0;
    for (int j = 0; j < kSlots; ++j) {
      if (resting[k][j] <= 0.0) continue;
      supports_stay[count] = *stay[j];
      supports_carry[count] = *carry[j];
      covers[count] = core::Polygon(stay[j]->Corners());
      ++count;
      same_footprints = same_footprints && (j == 0 || !moving[j]);
    }
    const double covered =
        core::CoveredArea(stay[k]->Corners(), std::span<const core::Polygon>(covers.data(), count));
    out[k].supported_after = covered / stay[k]->Area();
    out[k].margin_after = Clamped(core::SupportMargin(
        *stay[k], std::span<const core::RectFrame>(supports_stay.data(), count), stay[k]->center));
    out[k].margin_carried =
        same_footprints
            ? out[k].margin_after
            : Clamped(core::SupportMargin(
                  *carry[k], std::span<const core::RectFrame>(supports_carry.data(), count),
                  carry[k]->center));
  }
}

}  // namespace

std::array<SlideGeometry, kSlots> GeometryAfterSlide(const core::State& slots,
                                                     PairOverlaps& overlaps, bool held,
                                                     const cell::SupportTolerances& support) {
  Boxes boxes;
  for (int k = 0; k < kSlots; ++k) {
    if (slots.objects[k].present) boxes[k] = slots.objects[k].Geometry();
  }
  const Table resting = RestingAreas(slots, overlaps, support);
  std::array<SlideGeometry, kSlots> out;
  const std::array<bool, kSlots> moving =
      CarriedBoxes(slots, boxes, overlaps, resting, held, support.rest_gap_m, out);
  SupportAfter(slots, boxes, overlaps, resting, moving, support.rest_gap_m, out);
  return out;
}

}  // namespace clutterpick::model
