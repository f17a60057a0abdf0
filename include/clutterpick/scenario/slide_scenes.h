#pragma once

#include <string>

#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/scenario/scene_generator.h"

namespace clutterpick::scenario {

// Piles where a held slide should beat removing (the slide suite): the target on the table with
// a neighbour of its height beside it, and across the gap between them:
enum class SlideFamily {
  kBoard,  // a board too wide for the jaws either way, its centre over the neighbour
  kEdge,   // two or three boxes side by side, each with its centre over the neighbour
  kStack,  // a box with its centre over the neighbour and a second box on top of it
};
inline constexpr SlideFamily kSlideFamilies[] = {SlideFamily::kBoard, SlideFamily::kEdge,
                                                 SlideFamily::kStack};
std::string SlideFamilyName(SlideFamily family);  // board | edge | stack

// A pile of `family`, turned and placed on the table at random, with up to two loose boxes
// elsewhere on the table (the rest of the clutter). Every box over the target has its centre
// over the neighbour, so the target can be slid out from under it; together they cover at
// least 15% of its top, so the target cannot be grasped first, and boxes side by side still
// cover 12% with any one of them taken away, so one remove is not enough; at least 30% of the
// neighbour's top is in view.
// Redrawn until the pile rests as written (PileConfig's rest_shift_m and rest_tilt_deg); throws
// std::runtime_error when none is found within config.max_attempts.
core::Scene SlidePile(SlideFamily family, const PileConfig& config, core::Rng& rng,
                      const std::string& name);

}  // namespace clutterpick::scenario
