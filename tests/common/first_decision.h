#pragma once

// The agent's first decision on a pile, made as the product makes it: the world settles the
// scene and renders one camera frame, and the agent sees only that frame. Header only: a test
// program that includes it links clutterpick::world and clutterpick::agent.
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "clutterpick/agent/agent.h"
#include "clutterpick/cell/camera.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/world/world.h"

namespace clutterpick::test_piles {

struct FirstDecision {
  core::State truth;  // the settled pile, for the test's checks (the agent never sees it)
  agent::Command command;
  std::vector<core::Rgb> colors;  // per belief object, the colour the camera knows it by

  // The belief's index of the pile's object `state_index` (by its colour), or -1 when the
  // belief holds no such box.
  int BeliefIndex(int state_index) const {
    const auto it = std::find(colors.begin(), colors.end(), cell::ObjectColor(state_index));
    return it == colors.end() ? -1 : static_cast<int>(it - colors.begin());
  }
};

// Settles `scene` (it must settle stably), renders one frame with `camera_seed` and returns
// what a fresh agent with `config` decides on it.
inline FirstDecision DecideOnFirstFrame(const core::Scene& scene,
                                        const model::TransitionModel& model,
                                        const agent::AgentConfig& config,
                                        uint64_t camera_seed = 1) {
  world::World world(scene);
  if (!world.Settle().stable) throw std::runtime_error(scene.name + " does not settle stably");
  core::Rng camera(camera_seed);
  agent::Agent agent(scene.objects[scene.TargetIndex()].size, scene.table, model, config,
                     world.config().cell);
  agent.Observe(world.Render(camera));
  FirstDecision first;
  first.truth = world.TrueState();
  first.command = agent.Decide();
  first.colors = agent.colors();
  return first;
}

}  // namespace clutterpick::test_piles
