#include "clutterpick/model/transition_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <optional>

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/core/hash.h"

namespace clutterpick::model {

using core::Vec2;
using core::Vec3;

void SlotOrderInto(const core::State& state, int moved, int support, std::vector<int>* order,
                   std::vector<int>* others) {
  order->assign(1, moved);
  if (support != core::kNoSupport) order->push_back(support);
  others->clear();
  for (int i = 0; i < state.size(); ++i) {
    if (i != moved && i != support && state.objects[i].present) others->push_back(i);
  }
  // By distance to the moved box, ties in index order: a stable insertion sort (the lists are
  // short, and std::stable_sort would allocate its buffer).
  const Vec2 center = state.objects[moved].pos.head<2>();
  auto distance = [&](int i) { return (state.objects[i].pos.head<2>() - center).squaredNorm(); };
  std::vector<int>& o = *others;
  for (size_t i = 1; i < o.size(); ++i) {
    const int value = o[i];
    const double key = distance(value);
    size_t j = i;
    for (; j > 0 && key < distance(o[j - 1]); --j) o[j] = o[j - 1];
    o[j] = value;
  }
  for (int i : o) {
    if (static_cast<int>(order->size()) >= kSlots) break;
    order->push_back(i);
  }
}

std::vector<int> SlotOrder(const core::State& state, int moved, int support) {
  std::vector<int> order, others;
  SlotOrderInto(state, moved, support, &order, &others);
  return order;
}

void ToSlotsInto(const core::State& state, const std::vector<int>& order, core::State* slots) {
  slots->objects.resize(kSlots);
  for (int k = 0; k < kSlots; ++k) {
    if (k < static_cast<int>(order.size())) {
      slots->objects[k] = state.objects[order[k]];
    } else {
      slots->objects[k] = core::ObjectState{};
      slots->objects[k].present = false;
    }
  }
}

core::State ToSlots(const core::State& state, const std::vector<int>& order) {
  core::State slots;
  ToSlotsInto(state, order, &slots);
  return slots;
}

namespace {

// The slide's frame: x along the commanded direction, y to its left. Physics does not care
// which way the table faces, so the network sees the pile as the pusher does and learns one
// slide instead of twelve (the absolute pose of slot 0 stays, for the table's edges).
struct SlideFrame {
  Vec2 along, left;
  explicit SlideFrame(double angle_rad) {
    const core::CosSin t = core::CosSinOf(angle_rad);
    along = Vec2(t.c, t.s);
    left = Vec2(-along.y(), along.x());
  }
  Vec2 ToFrame(const Vec2& v) const { return {v.dot(along), v.dot(left)}; }
  Vec2 ToTable(const Vec2& v) const { return v.x() * along + v.y() * left; }
};

// Support margins are clamped here: beyond it a box is plainly stable or plainly falls.
constexpr double kMarginClampM = 0.05;

// Boxes beside each other (not one on the other) when their heights overlap by more than the
// resting gap.
bool SideBySide(const core::YawBox& a, const core::YawBox& b, double rest_gap_m) {
  return std::min(a.Top(), b.Top()) - std::max(a.Bottom(), b.Bottom()) > rest_gap_m;
}

// A box's footprint gains overlap with another's by more than this (m^2, 0.1 cm^2) when one runs
// into the other: measured states touch or interpenetrate by a little anyway.
constexpr double kCollisionAreaM2 = 1e-5;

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

double Clamped(double margin) { return std::clamp(margin, -kMarginClampM, kMarginClampM); }

// The overlap areas of footprint pairs, each worked out once when first asked: the slide
// geometry and the contact relations ask for the same pairs, the "carry" passes again and again.
// RectOverlapArea(k, j) and (j, k) may differ in the last bit, so the order is kept.
class PairOverlaps {
 public:
  PairOverlaps(const std::array<core::RectCorners, kSlots>& footprints, const Vec2& shift)
      : footprints_(footprints) {
    for (int k = 0; k < kSlots; ++k) shifted_[k] = footprints[k].Shifted(shift);
  }
  const std::array<core::RectCorners, kSlots>& footprints() const { return footprints_; }
  // Slot k's footprint moved by the shift.
  const core::RectCorners& Shifted(int k) const { return shifted_[k]; }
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
  const std::array<core::RectCorners, kSlots>& footprints_;
  std::array<core::RectCorners, kSlots> shifted_;
  Table still_ = Unknown(), moved_ = Unknown();
};

// `overlaps` holds each slot's footprint now (present slots only) and moved by the command.
std::array<SlideGeometry, kSlots> GeometryAfterSlide(const core::State& slots,
                                                     PairOverlaps& overlaps, bool held,
                                                     double rest_gap_m) {
  const std::array<core::RectCorners, kSlots>& footprints = overlaps.footprints();
  std::array<SlideGeometry, kSlots> out;
  std::array<core::YawBox, kSlots> boxes;
  for (int k = 0; k < kSlots; ++k) {
    if (slots.objects[k].present) boxes[k] = slots.objects[k].Geometry();
  }
  // Who rests on whom now, and by how much area.
  std::array<std::array<double, kSlots>, kSlots> resting{};
  for (int k = 0; k < kSlots; ++k) {
    if (!slots.objects[k].present || boxes[k].Bottom() < rest_gap_m) continue;
    for (int j = 0; j < kSlots; ++j) {
      if (j == k || !slots.objects[j].present ||
          std::abs(boxes[j].Top() - boxes[k].Bottom()) > rest_gap_m) {
        continue;
      }
      resting[k][j] = overlaps.Still(k, j);
    }
  }
  auto runs_into = [&](int k, int j) {  // k, moved by the shift, runs into j where it is now
    if (!SideBySide(boxes[k], boxes[j], rest_gap_m)) return false;
    return overlaps.Moved(k, j) - overlaps.Still(k, j) > kCollisionAreaM2;
  };
  // "carry": grow the moving set from slot 0, pass after pass, until nothing changes.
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

  // Each slot's footprint under "stay" and under "carry".
  std::array<const core::RectCorners*, kSlots> stay, carry;
  for (int k = 0; k < kSlots; ++k) {
    stay[k] = k == 0 ? &overlaps.Shifted(0) : &footprints[k];
    carry[k] = moving[k] ? &overlaps.Shifted(k) : &footprints[k];
  }
  thread_local std::vector<core::RectCorners> supports_stay, supports_carry;  // reused
  for (int k = 0; k < kSlots; ++k) {
    if (!slots.objects[k].present) continue;
    out[k].carried = k != 0 && moving[k];
    if (k != 0) {
      out[k].over_moved = core::RectOverlapArea(*stay[k], *stay[0]) / stay[k]->rect.Area();
    }
    if (boxes[k].Bottom() < rest_gap_m) continue;  // on the table
    // Slot 0 moves under both hypotheses and a box that does not ride along stays under both:
    // where k and all its supports are such, "carry" asks the margin "stay" has worked out.
    bool same_footprints = k == 0 || !moving[k];
    supports_stay.clear();
    supports_carry.clear();
    for (int j = 0; j < kSlots; ++j) {
      if (resting[k][j] <= 0.0) continue;
      supports_stay.push_back(*stay[j]);
      supports_carry.push_back(*carry[j]);
      same_footprints = same_footprints && (j == 0 || !moving[j]);
    }
    const core::SupportCover cover = core::CoverAndMargin(*stay[k], supports_stay);
    out[k].supported_after = cover.covered_area / stay[k]->rect.Area();
    out[k].margin_after = Clamped(cover.margin);
    out[k].margin_carried = same_footprints
                                ? out[k].margin_after
                                : Clamped(core::SupportMargin(*carry[k], supports_carry));
  }
  return out;
}

}  // namespace

uint64_t Fingerprint(const FeatureConfig& features) {
  // The hands' digest, the layout and the encoding's constants.
  uint64_t hash = core::HashMix(core::kFnvOffsetBasis, cell::Fingerprint(features.hands));
  for (int size : {kSlots, kFeaturesPerSlot, kActionColumns, kContactFeatures}) {
    hash = core::HashMix(hash, static_cast<uint64_t>(size));
  }
  for (double value : {features.support.rest_gap_m, kMarginClampM, kCollisionAreaM2}) {
    hash = core::HashMix(hash, value);
  }
  return hash;
}

void EncodeInput(const core::State& slots, const SlideAction& action, float* input,
                 const FeatureConfig& features) {
  const Vec3 origin = slots.objects[0].pos;
  const SlideFrame frame(action.angle_rad);
  // Each footprint and its corners once: the contact relations and the slide geometry all clip
  // them.
  std::array<core::RectCorners, kSlots> footprints;
  for (int k = 0; k < kSlots; ++k) {
    if (slots.objects[k].present) {
      footprints[k] = core::RectCorners(slots.objects[k].Geometry().Footprint());
    }
  }
  PairOverlaps overlaps(footprints, action.distance_m * frame.along);
  const std::array<SlideGeometry, kSlots> after =
      GeometryAfterSlide(slots, overlaps, action.supported, features.support.rest_gap_m);
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    float* f = input + k * kFeaturesPerSlot;
    if (!o.present) {
      std::fill(f, f + kFeaturesPerSlot, 0.0f);
      continue;
    }
    const Vec2 xy =
        k == 0 ? Vec2(o.pos.head<2>()) : frame.ToFrame(o.pos.head<2>() - origin.head<2>());
    const core::CosSin twice_yaw = core::CosSinOf(2 * (o.yaw - action.angle_rad));
    // Contact relations with the slid box (slot 0) and the held one (slot 1).
    double relation[4] = {0.0, 0.0, 0.0, 0.0};
    const core::RectCorners& footprint = footprints[k];
    for (int r = 0; r < 2; ++r) {
      const core::ObjectState& other = slots.objects[r];
      if (r == k || !other.present || (r == 1 && !action.supported)) continue;
      relation[2 * r] = overlaps.Still(k, r) / footprint.rect.Area();
      relation[2 * r + 1] = std::clamp(o.Geometry().Bottom() - other.Geometry().Top(), -0.05, 0.05);
    }
    const double values[kFeaturesPerSlot] = {xy.x(),
                                             xy.y(),
                                             o.pos.z(),
                                             twice_yaw.c,
                                             twice_yaw.s,
                                             o.size.x(),
                                             o.size.y(),
                                             o.size.z(),
                                             1.0,
                                             relation[0],
                                             relation[1],
                                             relation[2],
                                             relation[3],
                                             after[k].over_moved,
                                             after[k].supported_after,
                                             after[k].margin_after,
                                             after[k].carried ? 1.0 : 0.0,
                                             after[k].blocked ? 1.0 : 0.0,
                                             after[k].margin_carried};
    for (int j = 0; j < kFeaturesPerSlot; ++j) f[j] = static_cast<float>(values[j]);
  }
  float* a = input + kSlots * kFeaturesPerSlot;
  a[0] = static_cast<float>(frame.along.x());
  a[1] = static_cast<float>(frame.along.y());
  a[2] = static_cast<float>(action.distance_m);
  if (action.supported) {
    const Vec3& p = slots.objects[1].pos;
    const Vec2 relative = frame.ToFrame(p.head<2>() - origin.head<2>());
    a[3] = static_cast<float>(relative.x());
    a[4] = static_cast<float>(relative.y());
    a[5] = static_cast<float>(p.z());
  } else {
    a[3] = a[4] = a[5] = 0.0f;
  }
  // Where the hands meet the pile, planned as the world plans it.
  float* c = a + kActionColumns;
  std::fill(c, c + kContactFeatures, 0.0f);
  std::optional<Vec3> supporter;
  if (action.supported) {
    const core::ObjectState& held = slots.objects[1];
    const Vec2 held_xy = held.pos.head<2>();
    if (const auto contact = cell::SupportContact(slots, 1, frame.along, features.hands)) {
      supporter = contact->first;
      const Vec2 relative = frame.ToFrame(supporter->head<2>() - held_xy);
      c[0] = static_cast<float>(relative.x());
      c[1] = static_cast<float>(relative.y());
      c[2] = static_cast<float>(supporter->z() - held.Geometry().Bottom());
    }
    if (std::abs(held.Geometry().Bottom() - slots.objects[0].Top()) < features.support.rest_gap_m) {
      thread_local std::vector<Vec2> held_polygon, moved_polygon, contact, scratch;
      core::RectPolygonInto(footprints[1], &held_polygon);
      core::RectPolygonInto(footprints[0], &moved_polygon);
      core::ClipConvexInto(held_polygon, moved_polygon, &contact, &scratch);
      if (contact.size() >= 3 && std::abs(core::PolygonArea(contact)) > kCollisionAreaM2) {
        const Vec2 relative = frame.ToFrame(core::PolygonCentroid(contact) - held_xy);
        c[3] = static_cast<float>(relative.x());
        c[4] = static_cast<float>(relative.y());
      }
    }
  }
  if (const auto press =
          cell::PressContact(slots, 0, frame.along, action.distance_m, supporter, features.hands)) {
    const Vec2 relative = frame.ToFrame(press->head<2>() - origin.head<2>());
    c[5] = static_cast<float>(relative.x());
    c[6] = static_cast<float>(relative.y());
  }
}

void EncodeOutput(const Sample& sample, float* output, double max_translation_m) {
  const SlideFrame frame(sample.action.angle_rad);
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& b = sample.before.objects[k];
    const core::ObjectState& a = sample.after.objects[k];
    float* o = output + k * kOutputsPerSlot;
    if (!b.present) {
      std::fill(o, o + kOutputsPerSlot, 0.0f);
      continue;
    }
    Vec3 d = a.pos - b.pos;
    if (d.norm() > max_translation_m) d *= max_translation_m / d.norm();
    const Vec2 planar = frame.ToFrame(d.head<2>());
    o[0] = static_cast<float>(planar.x());
    o[1] = static_cast<float>(planar.y());
    o[2] = static_cast<float>(d.z());
    o[3] = static_cast<float>(core::WrapHalfTurn(a.yaw - b.yaw));
    o[kMovedOutput] = Moved(b, a) ? 1.0f : 0.0f;
  }
}

bool Moved(const core::ObjectState& before, const core::ObjectState& after) {
  return (after.pos - before.pos).norm() > kMovedTranslationM ||
         core::YawDistance(after.yaw, before.yaw) > kMovedTurnRad;
}

void ApplyOutputInto(const core::State& slots, const SlideAction& action, const float* output,
                     core::State* after) {
  const SlideFrame frame(action.angle_rad);
  *after = slots;
  for (int k = 0; k < kSlots; ++k) {
    core::ObjectState& o = after->objects[k];
    const float* d = output + k * kOutputsPerSlot;
    if (!o.present || d[kMovedOutput] < 0.5f) continue;
    const Vec2 planar = frame.ToTable(Vec2(d[0], d[1]));
    o.pos += Vec3(planar.x(), planar.y(), d[2]);
    o.yaw = core::WrapHalfTurn(o.yaw + d[3]);
  }
}

core::State ApplyOutput(const core::State& slots, const SlideAction& action, const float* output) {
  core::State after;
  ApplyOutputInto(slots, action, output, &after);
  return after;
}

void TransitionModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                       const std::vector<SlideAction>& actions, core::Rng* noise,
                                       std::vector<core::State>* out) const {
  *out = PredictSlots(slots, actions, noise);
}

namespace {

// How many equal steps a slide of `distance_m` takes for a model covering at most `max_step_m`.
int StepsFor(double distance_m, double max_step_m) {
  if (!(distance_m > max_step_m * (1.0 + 1e-9))) return 1;
  return static_cast<int>(std::ceil(distance_m / max_step_m - 1e-9));
}

}  // namespace

void TransitionModel::PredictInto(const core::State& state, const core::Slide& slide,
                                  core::Rng* noise, core::State* out) const {
  struct Workspace {
    std::vector<int> order, others;
    std::vector<core::State> slots = std::vector<core::State>(1);
    std::vector<SlideAction> actions = std::vector<SlideAction>(1);
    std::vector<core::State> predicted;
    core::State between;
  };
  thread_local Workspace w;
  const int steps = StepsFor(slide.distance_m, max_step_m());
  *out = state;
  for (int step = 0; step < steps; ++step) {
    w.between = *out;
    SlotOrderInto(w.between, 0, slide.support, &w.order, &w.others);
    ToSlotsInto(w.between, w.order, &w.slots[0]);
    w.actions[0] = {core::SlideDirectionAngle(slide.direction), slide.distance_m / steps,
                    slide.support != core::kNoSupport};
    PredictSlotsInto(w.slots, w.actions, noise, &w.predicted);
    for (size_t k = 0; k < w.order.size(); ++k) {
      out->objects[w.order[k]] = w.predicted[0].objects[k];
    }
  }
}

core::State TransitionModel::Predict(const core::State& state, const core::Slide& slide,
                                     core::Rng* noise) const {
  core::State out;
  PredictInto(state, slide, noise, &out);
  return out;
}

std::vector<core::State> TransitionModel::PredictBatch(const std::vector<core::State>& states,
                                                       const std::vector<core::Slide>& slides,
                                                       core::Rng* noise) const {
  std::vector<core::State> out = states;
  int most_steps = 1;
  for (const core::Slide& slide : slides) {
    most_steps = std::max(most_steps, StepsFor(slide.distance_m, max_step_m()));
  }
  // Step by step, each call batching the slides that still have a step to go.
  for (int step = 0; step < most_steps; ++step) {
    std::vector<size_t> moving;
    std::vector<core::State> slots;
    std::vector<SlideAction> actions;
    std::vector<std::vector<int>> orders;
    for (size_t i = 0; i < states.size(); ++i) {
      const core::Slide& slide = slides[i];
      const int steps = StepsFor(slide.distance_m, max_step_m());
      if (step >= steps) continue;
      moving.push_back(i);
      orders.push_back(SlotOrder(out[i], 0, slide.support));
      slots.push_back(ToSlots(out[i], orders.back()));
      actions.push_back({core::SlideDirectionAngle(slide.direction), slide.distance_m / steps,
                         slide.support != core::kNoSupport});
    }
    const std::vector<core::State> predicted = PredictSlots(slots, actions, noise);
    for (size_t m = 0; m < moving.size(); ++m) {
      for (size_t k = 0; k < orders[m].size(); ++k) {
        out[moving[m]].objects[orders[m][k]] = predicted[m].objects[k];
      }
    }
  }
  return out;
}

std::vector<core::State> StaticModel::PredictSlots(const std::vector<core::State>& slots,
                                                   const std::vector<SlideAction>& actions,
                                                   core::Rng* noise) const {
  std::vector<core::State> out;
  PredictSlotsInto(slots, actions, noise, &out);
  return out;
}

void StaticModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                   const std::vector<SlideAction>& actions, core::Rng*,
                                   std::vector<core::State>* out) const {
  out->resize(slots.size());
  for (size_t i = 0; i < slots.size(); ++i) {
    const SlideAction& a = actions[i];
    (*out)[i] = slots[i];
    (*out)[i].objects[0].pos +=
        a.distance_m * Vec3(std::cos(a.angle_rad), std::sin(a.angle_rad), 0.0);
  }
}

}  // namespace clutterpick::model
