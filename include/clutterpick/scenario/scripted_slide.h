#pragma once

#include <vector>

#include "clutterpick/core/action.h"
#include "clutterpick/core/state.h"

namespace clutterpick::scenario {

// A one-step rule for a supported slide, used by the demo until the planner exists and as a
// reference in tests: support the box lying most on the target (else the nearest box), and slide
// in the direction that uncovers the target most if nothing else moved, preferring directions
// away from the supported box when several uncover it equally. All 16 directions, best first, so
// that a caller whose first choice the world refuses can take the next.
std::vector<core::Slide> ScriptedSupportedSlides(const core::State& state,
                                                 double distance_m = core::kDefaultSlideDistanceM);

}  // namespace clutterpick::scenario
