#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "clutterpick/cell/rules.h"
#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/encoding.h"

namespace clutterpick::model {

// The slide's frame: x along the commanded direction, y to its left. Physics does not care
// which way the table faces, so the network sees the pile as the pusher does and learns one
// slide instead of twelve (the absolute pose of slot 0 stays, for the table's edges).
struct SlideFrame {
  core::Vec2 along, left;
  explicit SlideFrame(double angle_rad) {
    const core::CosSin t = core::CosSinOf(angle_rad);
    along = core::Vec2(t.c, t.s);
    left = core::Vec2(-along.y(), along.x());
  }
  core::Vec2 ToFrame(const core::Vec2& v) const { return {v.dot(along), v.dot(left)}; }
  core::Vec2 ToTable(const core::Vec2& v) const { return v.x() * along + v.y() * left; }
};

// Support margins and heights are clamped here: beyond it a box is plainly stable or plainly
// falls.
inline constexpr double kMarginClampM = 0.05;

// A box's footprint gains overlap with another's by more than this (m^2, 0.1 cm^2) when one runs
// into the other: measured states touch or interpenetrate by a little anyway.
inline constexpr double kCollisionAreaM2 = 1e-5;

// The overlap areas of footprint pairs, each worked out once when first asked: the slide
// geometry and the contact relations ask for the same pairs, the "carry" passes again and again.
// RectOverlapArea(k, j) and (j, k) may differ in the last bit, so the order is kept.
class PairOverlaps {
 public:
  PairOverlaps(const std::array<core::RectFrame, kSlots>& footprints, const core::Vec2& shift)
      : footprints_(footprints) {
    for (int k = 0; k < kSlots; ++k) shifted_[k] = footprints[k].Shifted(shift);
  }
  const std::array<core::RectFrame, kSlots>& footprints() const { return footprints_; }
  // Slot k's footprint moved by the shift.
  const core::RectFrame& Shifted(int k) const { return shifted_[k]; }
  // Slot k's footprint now against slot j's.
  double Still(int k, int j) {
    double& area = still_[k][j];
    if (std::isnan(area)) area = core::RectOverlapArea(footprints_[k], footprints_[j]);
    return area;
  }
  // Slot k's footprint moved by the shift against slot j's now.
  double Moved(int k, int j) {
    double& area = moved_[k][j];
    if (std::isnan(area)) area = core::RectOverlapArea(shifted_[k], footprints_[j]);
    return area;
  }

 private:
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  using Table = std::array<std::array<double, kSlots>, kSlots>;
  static Table Unknown() {
    Table table;
    for (auto& row : table) row.fill(kUnknown);
    return table;
  }
  const std::array<core::RectFrame, kSlots>& footprints_;
  std::array<core::RectFrame, kSlots> shifted_;
  Table still_ = Unknown(), moved_ = Unknown();
};

// What the commanded slide does to the pile's geometry under two simple hypotheses, for the
// network to correct rather than to discover from raw poses:
// - "stay": slot 0 moves by the command and nothing else does;
// - "carry": a rule-of-thumb outcome. Slot 0 moves; a box resting more on moving boxes than on
//   still ones rides along, and a box beside a moving one in its way is pushed; the held box
//   stays; a box that would run into a box that does not move (the held one, say) is blocked
//   and stays.
// Under each, how well each box is then held up: its centre's margin inside its support polygon
// (physics' tipping test for a rigid box).
struct SlideGeometry {
  double over_moved = 0.0;                // share of the footprint over slot 0's moved footprint
  double supported_after = 1.0;           // "stay": share of the footprint resting on something
  double margin_after = kMarginClampM;    // "stay": support margin of the centre (clamped)
  bool carried = false;                   // "carry": the box moves with slot 0
  bool blocked = false;                   // "carry": it would, but something in its way stays
  double margin_carried = kMarginClampM;  // "carry": support margin of the centre (clamped)
};

// `overlaps` holds each slot's footprint now (present slots only) and moved by the command;
// `held`: slot 1 is held.
std::array<SlideGeometry, kSlots> GeometryAfterSlide(const core::State& slots,
                                                     PairOverlaps& overlaps, bool held,
                                                     const cell::SupportTolerances& support);

}  // namespace clutterpick::model
