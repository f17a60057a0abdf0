#include "clutterpick/model/transition_model.h"

#include <algorithm>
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

void EncodeInput(const core::State& slots, const SlideAction& action, float* input) {
  const Vec3 origin = slots.objects[0].pos;
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    float* f = input + k * kFeaturesPerSlot;
    if (!o.present) {
      std::fill(f, f + kFeaturesPerSlot, 0.0f);
      continue;
    }
    const Vec2 xy = k == 0 ? o.pos.head<2>() : Vec2(o.pos.head<2>() - origin.head<2>());
    // Contact relations with the slid box (slot 0) and the held one (slot 1).
    double relation[4] = {0.0, 0.0, 0.0, 0.0};
    const core::OrientedRect footprint = o.Geometry().Footprint();
    for (int r = 0; r < 2; ++r) {
      const core::ObjectState& other = slots.objects[r];
      if (r == k || !other.present || (r == 1 && !action.supported)) continue;
      relation[2 * r] =
          core::RectOverlapArea(footprint, other.Geometry().Footprint()) / footprint.Area();
      relation[2 * r + 1] = std::clamp(o.Geometry().Bottom() - other.Geometry().Top(), -0.05, 0.05);
    }
    const double values[kFeaturesPerSlot] = {
        xy.x(),     xy.y(),     o.pos.z(), std::cos(2 * o.yaw), std::sin(2 * o.yaw), o.size.x(),
        o.size.y(), o.size.z(), 1.0,       relation[0],         relation[1],         relation[2],
        relation[3]};
    for (int j = 0; j < kFeaturesPerSlot; ++j) f[j] = static_cast<float>(values[j]);
  }
  float* a = input + kSlots * kFeaturesPerSlot;
  a[0] = static_cast<float>(std::cos(action.angle_rad));
  a[1] = static_cast<float>(std::sin(action.angle_rad));
  a[2] = static_cast<float>(action.distance_m);
  if (action.supported) {
    const Vec3& p = slots.objects[1].pos;
    a[3] = static_cast<float>(p.x() - origin.x());
    a[4] = static_cast<float>(p.y() - origin.y());
    a[5] = static_cast<float>(p.z());
  } else {
    a[3] = a[4] = a[5] = 0.0f;
  }
}

void EncodeOutput(const Sample& sample, float* output, double max_translation_m) {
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
    o[0] = static_cast<float>(d.x());
    o[1] = static_cast<float>(d.y());
    o[2] = static_cast<float>(d.z());
    o[3] = static_cast<float>(core::WrapHalfTurn(a.yaw - b.yaw));
  }
}

core::State ApplyOutput(const core::State& slots, const float* output) {
  core::State after = slots;
  for (int k = 0; k < kSlots; ++k) {
    core::ObjectState& o = after.objects[k];
    if (!o.present) continue;
    const float* d = output + k * kOutputsPerSlot;
    o.pos += Vec3(d[0], d[1], d[2]);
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
    const Vec2 d = core::SlideDirectionVector(slide.direction);
    actions.push_back(
        {std::atan2(d.y(), d.x()), slide.distance_m, slide.support != core::kNoSupport});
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
