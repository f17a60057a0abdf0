#include "clutterpick/physics/physics_model.h"

#include "clutterpick/model/mlp_model.h"

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/world/world.h"

namespace clutterpick::physics {

using model::kSlots;
using model::SlideAction;
using model::StaticModel;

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

void PhysicsModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                    const std::vector<SlideAction>& actions, core::Rng*,
                                    model::Workspace& ws, std::vector<core::State>* out) const {
  out->clear();
  out->reserve(slots.size());
  const StaticModel fallback;
  std::vector<core::State> fallen;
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
      fallback.PredictSlotsInto({slots[i]}, {actions[i]}, nullptr, ws, &fallen);
      predicted = fallen.front();
    }
    out->push_back(std::move(predicted));
  }
}

std::unique_ptr<model::TransitionModel> LoadTransitionModel(
    const std::string& spec, const std::filesystem::path& default_model,
    const world::WorldConfig& world) {
  if (spec == "static") return std::make_unique<model::StaticModel>();
  if (spec == "physics") return std::make_unique<PhysicsModel>(world);
  return std::make_unique<model::MlpModel>(model::MlpModel::Load(
      spec.empty() || spec == "default" ? default_model : std::filesystem::path(spec), world.cell));
}

}  // namespace clutterpick::physics
