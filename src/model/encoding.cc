#include "clutterpick/model/encoding.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "clutterpick/core/hash.h"
#include "slide_geometry.h"

namespace clutterpick::model {

using core::Vec2;
using core::Vec3;

// --- Slots -------------------------------------------------------------------------------------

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

// --- Inputs ------------------------------------------------------------------------------------

uint64_t Fingerprint(const cell::CellConfig& cell) {
  // The hands' digest, the layout, the support tolerances and the encoding's constants.
  uint64_t hash = core::HashMix(core::kFnvOffsetBasis, cell::Fingerprint(cell.hands));
  for (int size : {kSlots, kFeaturesPerSlot, kActionColumns, kContactFeatures}) {
    hash = core::HashMix(hash, static_cast<uint64_t>(size));
  }
  for (double value :
       {cell.support.rest_gap_m, cell.support.rest_overlap_m2, kMarginClampM, kCollisionAreaM2}) {
    hash = core::HashMix(hash, value);
  }
  return hash;
}

std::vector<CellValue> EncodedCellValues(const cell::CellConfig& cell) {
  const cell::GripperConfig& g = cell.hands.gripper;
  return {{"hands.fingertip_radius_m", cell.hands.fingertip_radius_m},
          {"hands.gripper.max_opening_m", g.max_opening_m},
          {"hands.gripper.finger_thickness_m", g.finger_thickness_m},
          {"hands.gripper.pad_width_m", g.pad_width_m},
          {"hands.gripper.pad_height_m", g.pad_height_m},
          {"hands.gripper.finger_height_m", g.finger_height_m},
          {"hands.gripper.clearance_m", g.clearance_m},
          {"hands.gripper.insertion_depth_m", g.insertion_depth_m},
          {"support.rest_gap_m", cell.support.rest_gap_m},
          {"support.rest_overlap_m2", cell.support.rest_overlap_m2}};
}

namespace {

// Slot k's kFeaturesPerSlot features into `f`.
void SlotFeatures(const core::State& slots, int k, const SlideAction& action,
                  const SlideFrame& frame, PairOverlaps& overlaps, const SlideGeometry& after,
                  float* f) {
  const core::ObjectState& o = slots.objects[k];
  if (!o.present) {
    std::fill(f, f + kFeaturesPerSlot, 0.0f);
    return;
  }
  const Vec2 origin = slots.objects[0].pos.head<2>();
  const Vec2 xy = k == 0 ? Vec2(o.pos.head<2>()) : frame.ToFrame(o.pos.head<2>() - origin);
  const core::CosSin twice_yaw = core::CosSinOf(2 * (o.yaw - action.angle_rad));
  // Contact relations with the slid box (slot 0) and the held one (slot 1).
  double relation[4] = {0.0, 0.0, 0.0, 0.0};
  for (int r = 0; r < 2; ++r) {
    const core::ObjectState& other = slots.objects[r];
    if (r == k || !other.present || (r == 1 && !action.supported)) continue;
    relation[2 * r] = overlaps.Still(k, r) / overlaps.footprints()[k].Area();
    relation[2 * r + 1] =
        std::clamp(o.Geometry().Bottom() - other.Geometry().Top(), -kMarginClampM, kMarginClampM);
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
                                           after.over_moved,
                                           after.supported_after,
                                           after.margin_after,
                                           after.carried ? 1.0 : 0.0,
                                           after.blocked ? 1.0 : 0.0,
                                           after.margin_carried};
  for (int j = 0; j < kFeaturesPerSlot; ++j) f[j] = static_cast<float>(values[j]);
}

// The kActionColumns action columns into `a`.
void ActionFeatures(const core::State& slots, const SlideAction& action, const SlideFrame& frame,
                    float* a) {
  a[0] = static_cast<float>(frame.along.x());
  a[1] = static_cast<float>(frame.along.y());
  a[2] = static_cast<float>(action.distance_m);
  if (action.supported) {
    const Vec3& p = slots.objects[1].pos;
    const Vec2 relative = frame.ToFrame(p.head<2>() - slots.objects[0].pos.head<2>());
    a[3] = static_cast<float>(relative.x());
    a[4] = static_cast<float>(relative.y());
    a[5] = static_cast<float>(p.z());
  } else {
    a[3] = a[4] = a[5] = 0.0f;
  }
}

// The kContactFeatures features of where the hands meet the pile into `c`, planned as the world
// plans it.
void ContactFeatures(const core::State& slots, const SlideAction& action, const SlideFrame& frame,
                     const std::array<core::RectFrame, kSlots>& footprints,
                     const cell::CellConfig& cell, float* c) {
  std::fill(c, c + kContactFeatures, 0.0f);
  std::optional<Vec3> supporter;
  if (action.supported) {
    const core::ObjectState& held = slots.objects[1];
    const Vec2 held_xy = held.pos.head<2>();
    if (const auto contact = cell::SupportContact(slots, 1, frame.along, cell.hands)) {
      supporter = contact->first;
      const Vec2 relative = frame.ToFrame(supporter->head<2>() - held_xy);
      c[0] = static_cast<float>(relative.x());
      c[1] = static_cast<float>(relative.y());
      c[2] = static_cast<float>(supporter->z() - held.Geometry().Bottom());
    }
    // Where the held box rests on slot 0, slot 0's drag acts on it at the contact's centre.
    if (cell::RestsOn(slots, 1, 0, cell.support)) {
      const core::Polygon contact =
          core::ClipConvex(footprints[1].Corners(), footprints[0].Corners());
      if (contact.size() >= 3 && std::abs(core::PolygonArea(contact)) > kCollisionAreaM2) {
        const Vec2 relative = frame.ToFrame(core::PolygonCentroid(contact) - held_xy);
        c[3] = static_cast<float>(relative.x());
        c[4] = static_cast<float>(relative.y());
      }
    }
  }
  if (const auto press =
          cell::PressContact(slots, 0, frame.along, action.distance_m, supporter, cell.hands)) {
    const Vec2 relative = frame.ToFrame(press->head<2>() - slots.objects[0].pos.head<2>());
    c[5] = static_cast<float>(relative.x());
    c[6] = static_cast<float>(relative.y());
  }
}

}  // namespace

void EncodeInput(const core::State& slots, const SlideAction& action, float* input,
                 const cell::CellConfig& cell) {
  const SlideFrame frame(action.angle_rad);
  // Each footprint and its corners once: the contact relations and the slide geometry all clip
  // them.
  std::array<core::RectFrame, kSlots> footprints;
  for (int k = 0; k < kSlots; ++k) {
    if (slots.objects[k].present) footprints[k] = slots.objects[k].Geometry().Footprint();
  }
  PairOverlaps overlaps(footprints, action.distance_m * frame.along);
  const std::array<SlideGeometry, kSlots> after =
      GeometryAfterSlide(slots, overlaps, action.supported, cell.support);
  for (int k = 0; k < kSlots; ++k) {
    SlotFeatures(slots, k, action, frame, overlaps, after[k], input + k * kFeaturesPerSlot);
  }
  float* a = input + kSlots * kFeaturesPerSlot;
  ActionFeatures(slots, action, frame, a);
  ContactFeatures(slots, action, frame, footprints, cell, a + kActionColumns);
}

// --- Outputs -----------------------------------------------------------------------------------

bool Moved(const core::ObjectState& before, const core::ObjectState& after) {
  return (after.pos - before.pos).norm() > kMovedTranslationM ||
         core::YawDistance(after.yaw, before.yaw) > kMovedTurnRad;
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

}  // namespace clutterpick::model
