#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "clutterpick/model/transition_model.h"
#include "clutterpick/world/world.h"

namespace clutterpick::physics {

// The oracle transition model: the MuJoCo world built from the particle's state, settled, and
// the slide carried out by the fingertips. Slow (tens of ms a prediction), exact up to the
// world's own physics. It lives beside the world, so that the modules that reason about the
// pile (perception, model, planner, agent) never link the simulator; the apps hand it to them
// as a model::TransitionModel.
// The planner's transition model named by `spec` for the world in use: "static" (the
// baseline), "physics" (this oracle, simulating `world`), "" or "default" (the network in
// `default_model`), or a model file, which must have been trained for `world.cell`. Throws
// core::InputError naming a file that is not a model or not one for that cell.
std::unique_ptr<model::TransitionModel> LoadTransitionModel(
    const std::string& spec, const std::filesystem::path& default_model,
    const world::WorldConfig& world);

class PhysicsModel final : public model::TransitionModel {
 public:
  explicit PhysicsModel(const world::WorldConfig& config = {});
  std::string name() const override { return "physics"; }
  // A world per particle, settled once and kept in `ws` (the 32 most recent particles), each
  // slide starting from its settled state.
  void PredictSlotsInto(const std::vector<core::State>& slots,
                        const std::vector<model::SlideAction>& actions, core::Rng* noise,
                        model::Workspace& ws, std::vector<core::State>* out) const override;

 private:
  world::WorldConfig config_;
  unsigned long id_;  // which model's kept worlds are this model's (a copy shares them)
};

}  // namespace clutterpick::physics
