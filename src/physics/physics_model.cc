#include "clutterpick/physics/physics_model.h"

#include "clutterpick/model/mlp_model.h"
#include "clutterpick/model/workspace.h"

#include <atomic>
#include <list>
#include <memory>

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

// The poses and sizes of a particle's present slots: what its settled world depends on.
std::vector<double> ParticleKey(const core::State& slots) {
  std::vector<double> key;
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    if (!o.present) continue;
    key.insert(key.end(), {static_cast<double>(k), o.pos.x(), o.pos.y(), o.pos.z(), o.yaw,
                           o.size.x(), o.size.y(), o.size.z()});
  }
  return key;
}

// A particle's world, settled once: each slide of it starts from the saved state.
struct SettledWorld {
  world::World world;
  world::WorldCheckpoint settled;
  std::vector<int> slot_of;
};

// The settled worlds of a workspace's recent particles, most recent first: a decision slides
// its root's particles again and again. Worlds belong to the model that made them (`owner`).
class SettledWorlds final : public model::ModelScratch {
 public:
  static constexpr size_t kCapacity = 32;

  // The particle's world, made and settled when it is not kept; nullptr for a particle that
  // is not a valid scene (boxes interpenetrate).
  SettledWorld* Find(unsigned long owner, const world::WorldConfig& config,
                     const core::State& slots) {
    std::vector<double> key = ParticleKey(slots);
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->owner == owner && it->key == key) {
        entries_.splice(entries_.begin(), entries_, it);
        return entries_.front().world.get();
      }
    }
    std::vector<int> slot_of;
    const core::Scene scene = ParticleScene(slots, &slot_of);
    try {
      core::ValidateSceneGeometry(scene, scene.name);
    } catch (const core::InputError&) {
      return nullptr;
    }
    world::World world(scene, world::SizedForPile(config, static_cast<int>(scene.objects.size())));
    world.Settle();
    const world::WorldCheckpoint settled = world.Save();
    entries_.push_front({owner, std::move(key),
                         std::make_unique<SettledWorld>(
                             SettledWorld{std::move(world), settled, std::move(slot_of)})});
    if (entries_.size() > kCapacity) entries_.pop_back();
    return entries_.front().world.get();
  }

 private:
  struct Entry {
    unsigned long owner;
    std::vector<double> key;
    std::unique_ptr<SettledWorld> world;
  };
  std::list<Entry> entries_;
};

}  // namespace

PhysicsModel::PhysicsModel(const world::WorldConfig& config) : config_(config) {
  static std::atomic<unsigned long> models{0};
  id_ = ++models;
}

void PhysicsModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                    const std::vector<SlideAction>& actions, core::Rng*,
                                    model::Workspace& ws, std::vector<core::State>* out) const {
  // Kept in the caller's workspace, as the model is shared by threads.
  if (!dynamic_cast<SettledWorlds*>(ws.scratch.get()))
    ws.scratch = std::make_unique<SettledWorlds>();
  SettledWorlds& worlds = static_cast<SettledWorlds&>(*ws.scratch);
  out->clear();
  out->reserve(slots.size());
  const StaticModel fallback;
  std::vector<core::State> fallen;
  for (size_t i = 0; i < slots.size(); ++i) {
    SettledWorld* settled = worlds.Find(id_, config_, slots[i]);
    if (!settled) {
      // A physically impossible particle (boxes interpenetrate): no better guess than static.
      fallback.PredictSlotsInto({slots[i]}, {actions[i]}, nullptr, ws, &fallen);
      out->push_back(fallen.front());
      continue;
    }
    settled->world.Restore(settled->settled);
    const int support = actions[i].supported ? 1 : core::kNoSupport;
    settled->world.SlideAlong(actions[i].angle_rad, actions[i].distance_m, support, 0);
    const core::State after = settled->world.TrueState();
    core::State predicted = slots[i];
    for (size_t j = 0; j < settled->slot_of.size(); ++j) {
      core::ObjectState& o = predicted.objects[settled->slot_of[j]];
      o.pos = after.objects[j].pos;
      o.yaw = after.objects[j].yaw;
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
