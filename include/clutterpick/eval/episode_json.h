#pragma once

#include <nlohmann/json.hpp>

#include "clutterpick/eval/episode.h"

namespace clutterpick::eval {

// `x` rounded to `decimals` places, -0 as 0: the fixed decimals of every report and JSON
// document, so that they are stable and readable.
double RoundDecimals(double x, int decimals);

// One episode as `run --json` prints it (docs/output-formats.md). `with_timing` adds the
// wall-clock field plan_ms per step; without it the document depends only on the seed.
nlohmann::ordered_json EpisodeJson(const EpisodeResult& episode, bool with_timing);

}  // namespace clutterpick::eval
