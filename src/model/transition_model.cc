#include "clutterpick/model/transition_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/core/scene.h"

namespace clutterpick::model {

using core::Vec2;
using core::Vec3;

std::vector<int> SlotOrder(const core::State& state, int moved, int support) {
  std::vector<int> order = {moved};
  if (support != core::kNoSupport) order.push_back(support);
  std::vector<int> others;
  for (int i = 0; i < state.size(); ++i) {
    if (i != moved && i != support && state.objects[i].present) others.push_back(i);
  }
  const Vec2 center = state.objects[moved].pos.head<2>();
  std::stable_sort(others.begin(), others.end(), [&](int a, int b) {
    return (state.objects[a].pos.head<2>() - center).squaredNorm() <
           (state.objects[b].pos.head<2>() - center).squaredNorm();
  });
  for (int i : others) {
    if (static_cast<int>(order.size()) >= kSlots) break;
    order.push_back(i);
  }
  return order;
}

core::State ToSlots(const core::State& state, const std::vector<int>& order) {
  core::State slots;
  slots.objects.resize(kSlots);
  for (int k = 0; k < kSlots; ++k) {
    if (k < static_cast<int>(order.size())) {
      slots.objects[k] = state.objects[order[k]];
    } else {
      slots.objects[k].present = false;
    }
  }
  return slots;
}

namespace {

// The slide's frame: x along the commanded direction, y to its left. Physics does not care
// which way the table faces, so the network sees the pile as the pusher does and learns one
// slide instead of twelve (the absolute pose of slot 0 stays, for the table's edges).
struct SlideFrame {
  Vec2 along, left;
  explicit SlideFrame(double angle_rad)
      : along(std::cos(angle_rad), std::sin(angle_rad)), left(-along.y(), along.x()) {}
  Vec2 ToFrame(const Vec2& v) const { return {v.dot(along), v.dot(left)}; }
  Vec2 ToTable(const Vec2& v) const { return v.x() * along + v.y() * left; }
};

// A box rests on another when its bottom is this close to the other's top (measured states
// carry a few millimetres of error).
constexpr double kRestingGapM = 0.006;

// What the commanded slide does to the pile's geometry if slot 0 simply moves by it: each box's
// overlap with slot 0's new footprint, and how much of it is still held up.
struct SlideGeometry {
  double over_moved = 0.0;       // share of the footprint over slot 0's moved footprint
  double supported_after = 1.0;  // share of the footprint resting on something afterwards
  bool centre_supported = true;  // its centre above what holds it up afterwards
};

// `footprints[k]`: slot k's footprint now (present slots only); `shift`: the commanded move.
std::array<SlideGeometry, kSlots> GeometryAfterSlide(
    const core::State& slots, const std::array<core::OrientedRect, kSlots>& footprints,
    const Vec2& shift) {
  std::array<SlideGeometry, kSlots> out;
  std::array<core::OrientedRect, kSlots> after = footprints;
  after[0].center += shift;
  std::vector<core::OrientedRect> supports;  // reused for every box
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    if (!o.present) continue;
    const core::OrientedRect& footprint = after[k];
    if (k != 0) out[k].over_moved = core::RectOverlapArea(footprint, after[0]) / footprint.Area();
    if (o.Geometry().Bottom() < kRestingGapM) continue;  // on the table
    supports.clear();
    for (int j = 0; j < kSlots; ++j) {
      const core::ObjectState& other = slots.objects[j];
      if (j == k || !other.present ||
          std::abs(other.Top() - o.Geometry().Bottom()) > kRestingGapM ||
          core::RectOverlapArea(footprints[k], footprints[j]) <= 0.0) {
        continue;
      }
      supports.push_back(after[j]);
    }
    out[k].supported_after = core::CoveredArea(footprint, supports) / footprint.Area();
    out[k].centre_supported =
        std::any_of(supports.begin(), supports.end(),
                    [&](const core::OrientedRect& r) { return r.Contains(footprint.center); });
  }
  return out;
}

}  // namespace

void EncodeInput(const core::State& slots, const SlideAction& action, float* input) {
  const Vec3 origin = slots.objects[0].pos;
  const SlideFrame frame(action.angle_rad);
  // Each footprint once: the contact relations and the slide geometry all clip them.
  std::array<core::OrientedRect, kSlots> footprints;
  for (int k = 0; k < kSlots; ++k) {
    if (slots.objects[k].present) footprints[k] = slots.objects[k].Geometry().Footprint();
  }
  const std::array<SlideGeometry, kSlots> after =
      GeometryAfterSlide(slots, footprints, action.distance_m * frame.along);
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    float* f = input + k * kFeaturesPerSlot;
    if (!o.present) {
      std::fill(f, f + kFeaturesPerSlot, 0.0f);
      continue;
    }
    const Vec2 xy =
        k == 0 ? Vec2(o.pos.head<2>()) : frame.ToFrame(o.pos.head<2>() - origin.head<2>());
    const double yaw = o.yaw - action.angle_rad;
    // Contact relations with the slid box (slot 0) and the held one (slot 1).
    double relation[4] = {0.0, 0.0, 0.0, 0.0};
    const core::OrientedRect& footprint = footprints[k];
    for (int r = 0; r < 2; ++r) {
      const core::ObjectState& other = slots.objects[r];
      if (r == k || !other.present || (r == 1 && !action.supported)) continue;
      relation[2 * r] = core::RectOverlapArea(footprint, footprints[r]) / footprint.Area();
      relation[2 * r + 1] = std::clamp(o.Geometry().Bottom() - other.Geometry().Top(), -0.05, 0.05);
    }
    const double values[kFeaturesPerSlot] = {xy.x(),
                                             xy.y(),
                                             o.pos.z(),
                                             std::cos(2 * yaw),
                                             std::sin(2 * yaw),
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
                                             after[k].centre_supported ? 1.0 : 0.0};
    for (int j = 0; j < kFeaturesPerSlot; ++j) f[j] = static_cast<float>(values[j]);
  }
  float* a = input + kSlots * kFeaturesPerSlot;
  a[0] = static_cast<float>(std::cos(action.angle_rad));
  a[1] = static_cast<float>(std::sin(action.angle_rad));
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

core::State ApplyOutput(const core::State& slots, const SlideAction& action, const float* output) {
  const SlideFrame frame(action.angle_rad);
  core::State after = slots;
  for (int k = 0; k < kSlots; ++k) {
    core::ObjectState& o = after.objects[k];
    const float* d = output + k * kOutputsPerSlot;
    if (!o.present || d[kMovedOutput] < 0.5f) continue;
    const Vec2 planar = frame.ToTable(Vec2(d[0], d[1]));
    o.pos += Vec3(planar.x(), planar.y(), d[2]);
    o.yaw = core::WrapHalfTurn(o.yaw + d[3]);
  }
  return after;
}

core::State TransitionModel::Predict(const core::State& state, const core::Slide& slide,
                                     core::Rng* noise) const {
  return PredictBatch({state}, {slide}, noise).front();
}

std::vector<core::State> TransitionModel::PredictBatch(const std::vector<core::State>& states,
                                                       const std::vector<core::Slide>& slides,
                                                       core::Rng* noise) const {
  std::vector<core::State> slots;
  std::vector<SlideAction> actions;
  std::vector<std::vector<int>> orders;
  slots.reserve(states.size());
  for (size_t i = 0; i < states.size(); ++i) {
    const core::Slide& slide = slides[i];
    orders.push_back(SlotOrder(states[i], 0, slide.support));
    slots.push_back(ToSlots(states[i], orders.back()));
    actions.push_back({core::SlideDirectionAngle(slide.direction), slide.distance_m,
                       slide.support != core::kNoSupport});
  }
  const std::vector<core::State> predicted = PredictSlots(slots, actions, noise);
  std::vector<core::State> out = states;
  for (size_t i = 0; i < states.size(); ++i) {
    for (size_t k = 0; k < orders[i].size(); ++k) {
      out[i].objects[orders[i][k]] = predicted[i].objects[k];
    }
  }
  return out;
}

std::vector<core::State> StaticModel::PredictSlots(const std::vector<core::State>& slots,
                                                   const std::vector<SlideAction>& actions,
                                                   core::Rng*) const {
  std::vector<core::State> out = slots;
  for (size_t i = 0; i < slots.size(); ++i) {
    const SlideAction& a = actions[i];
    out[i].objects[0].pos += a.distance_m * Vec3(std::cos(a.angle_rad), std::sin(a.angle_rad), 0.0);
  }
  return out;
}

namespace {

// A particle in slot order as a scene: the present slots, slot 0 as the target.
core::Scene ParticleScene(const core::State& slots, std::vector<int>* slot_of) {
  core::Scene scene;
  scene.name = "particle";
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    if (!o.present) continue;
    core::Box box;
    box.id = fmt::format("s{}", k);
    box.pos = o.pos;
    box.yaw = o.yaw;
    box.size = o.size;
    scene.objects.push_back(box);
    slot_of->push_back(k);
  }
  scene.target = scene.objects.empty() ? std::string() : scene.objects.front().id;
  return scene;
}

}  // namespace

std::vector<core::State> PhysicsModel::PredictSlots(const std::vector<core::State>& slots,
                                                    const std::vector<SlideAction>& actions,
                                                    core::Rng*) const {
  std::vector<core::State> out;
  out.reserve(slots.size());
  const StaticModel fallback;
  for (size_t i = 0; i < slots.size(); ++i) {
    std::vector<int> slot_of;
    const core::Scene scene = ParticleScene(slots[i], &slot_of);
    core::State predicted = slots[i];
    try {
      core::ValidateSceneGeometry(scene, scene.name);
      world::World world(scene, config_);
      world.Settle();
      const int support = actions[i].supported ? 1 : core::kNoSupport;
      world.SlideAlong(actions[i].angle_rad, actions[i].distance_m, support, 0);
      const core::State after = world.TrueState();
      for (size_t j = 0; j < slot_of.size(); ++j) {
        core::ObjectState& o = predicted.objects[slot_of[j]];
        o.pos = after.objects[j].pos;
        o.yaw = after.objects[j].yaw;
      }
    } catch (const core::InputError&) {
      // A physically impossible particle (boxes interpenetrate): no better guess than static.
      predicted = fallback.PredictSlots({slots[i]}, {actions[i]}, nullptr).front();
    }
    out.push_back(std::move(predicted));
  }
  return out;
}

}  // namespace clutterpick::model
