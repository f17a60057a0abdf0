#pragma once

#include <optional>
#include <string>

#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/world/world.h"

namespace clutterpick::scenario {

// Parameters of the random pile generator used for large studies.
struct PileConfig {
  int min_boxes = 3;
  int max_boxes = 10;
  double min_edge_m = 0.04;
  double max_edge_m = 0.14;
  double min_height_m = 0.02;
  double max_height_m = 0.06;
  double target_min_edge_m = 0.08;  // the target is large enough to be slid and grasped
  double stack_probability = 0.5;   // chance that a box is put on top of others
  double target_stacked_probability = 0.25;
  double spread_m = 0.09;  // boxes land within this distance of the target
  // At most this many boxes on top of each other, counting the bottom one (0: no limit). Taller
  // towers stand in the world but the camera 1 m above sees their sides, which perception does
  // not model (docs/decisions.md, "Random piles rest as written").
  int max_layers = 4;
  int max_attempts = 200;    // whole piles tried before giving up
  world::WorldConfig world;  // the world each pile must stand in
  // A box is kept only where the pile then rests as written: while settling, no box moves more
  // than this or tilts more than this (stricter than the world's 5 mm and 5 degrees, which a
  // box leaning on a corner of a higher neighbour passes).
  double rest_shift_m = 0.001;
  double rest_tilt_deg = 1.0;
};

// Settles `scene` in a world and reports whether it is stable (docs/scene-format.md: no box
// moves more than 5 mm nor tilts more than 5 degrees). Stops early once it is not.
world::SettleReport CheckStability(const core::Scene& scene, const world::WorldConfig& config = {});

// `validate`'s verdict on `scene`, read from `source` (named in messages): settled in a world,
// "ok, stable (largest shift 0.3 mm)", or when `allow_unstable` "ok (unstable, allowed): ...";
// without `settle` just "ok". Throws core::InputError(source, "objects", what moved) when it
// does not settle stably and that is not allowed.
std::string StabilityVerdict(const core::Scene& scene, const std::string& source, bool settle,
                             bool allow_unstable);

// Whether `scene` is valid and rests as written in config.world: while settling no box moves
// more than config.rest_shift_m nor tilts more than config.rest_tilt_deg.
bool RestsAsWritten(const core::Scene& scene, const PileConfig& config);

// A random stable pile of boxes: the target on the table (or, sometimes, on other boxes), the
// rest placed around and on top of it, one at a time, each redrawn until the pile stays stable
// with it. Throws std::runtime_error when no pile of at least min_boxes is found within the
// attempts.
core::Scene RandomPile(const PileConfig& config, core::Rng& rng, const std::string& name);

// A stable random perturbation of `base`: every box shifted by up to `shift_m` and turned by up
// to `turn_rad`, heights recomputed so that boxes rest on what is beneath them. Redraws until the
// pile is valid and stable.
core::Scene PerturbScene(const core::Scene& base, double shift_m, double turn_rad, core::Rng& rng,
                         const std::string& name, int max_attempts = 200);

// Puts each box (in the given order) down onto the table or the boxes already placed beneath it:
// z becomes the highest top under its footprint plus half its height.
void DropBoxes(core::Scene& scene, const std::vector<int>& order);

}  // namespace clutterpick::scenario
