#pragma once

#include <vector>

#include "clutterpick/cell/rules.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/perception/perception.h"

namespace clutterpick::perception {

struct BeliefConfig {
  int particles = 256;  // K: the belief holds at most this many
  // A lower top supports a box when it lies more than the resting gap below the box's top and
  // their footprints overlap by more than the tolerances' area.
  cell::SupportTolerances support;
  int attempts_per_particle = 8;  // draws of inconsistent combinations before giving up
};

struct Particle {
  double weight = 0.0;
  core::State state;  // target first, then the observed boxes in belief order
};

// The prior belief (paper section III-B, docs/perception.md): per-object hypotheses of
// what the camera cannot see, combined and sampled down to K physically consistent particles.
struct Belief {
  std::vector<core::Rgb> colors;  // per state object: how the camera recognises it
  std::vector<int> observed_box;  // per state object: index into the observation, or -1
  std::vector<double> top_z;      // per state object: measured top height
  std::vector<std::vector<core::OrientedRect>> hypotheses;  // per state object
  double combinations = 0.0;  // the belief's size before sampling (product of the counts)
  std::vector<Particle> particles;
};

// Builds the prior from one frame (the hypotheses come from Perceive). The target is object 0; the
// other objects are the observed boxes in observation order. Boxes nobody can see are not in the
// belief.
Belief PriorBelief(const Perception& perception, core::Rng& rng, const BeliefConfig& config = {});

// A state from one footprint per object: heights follow from each measured top minus the
// highest lower top that supports it (or the table); false when the combination is physically
// impossible (the state is filled in all the same; boxes interpenetrate, the target would sink into
// what is under it, a box would be thinner than the smallest edge).
bool BuildParticleState(const Belief& belief, const std::vector<int>& choice,
                        const core::Vec3& target_size, const BeliefConfig& config,
                        core::State* state);

}  // namespace clutterpick::perception
