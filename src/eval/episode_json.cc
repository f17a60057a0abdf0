#include "clutterpick/eval/episode_json.h"

#include <cmath>

#include "clutterpick/eval/study.h"

namespace clutterpick::eval {

using nlohmann::ordered_json;

double RoundDecimals(double x, int decimals) {
  const double scale = std::pow(10.0, decimals);
  const double rounded = std::round(x * scale) / scale;
  return rounded == 0.0 ? 0.0 : rounded;
}

ordered_json EpisodeJson(const EpisodeResult& episode, bool with_timing) {
  ordered_json steps = ordered_json::array();
  for (const EpisodeStep& s : episode.steps) {
    ordered_json step;
    step["action"] = s.action;
    step["do"] = s.replay;
    step["ok"] = s.ok;
    step["moving_amount_mm"] = RoundDecimals(s.moving_amount_mm, 1);
    if (with_timing) step["plan_ms"] = RoundDecimals(s.plan_ms, 1);
    step["model_calls"] = s.model_calls;
    step["simulations"] = s.simulations;
    step["value"] = RoundDecimals(s.value, 3);
    step["occlusion"] = RoundDecimals(s.occlusion, 3);
    step["graspability"] = RoundDecimals(s.graspability, 3);
    step["belief_particles"] = s.belief_particles;
    step["belief_rebuilt"] = s.belief_rebuilt;
    step["refused"] = s.refused;
    step["refusals"] = s.refusals;
    step["collapse"] = s.collapse;
    steps.push_back(step);
  }
  ordered_json out;
  out["scene"] = episode.scene;
  out["suite"] = SuiteOfEpisode(episode);
  out["method"] = episode.method;
  out["stable"] = episode.stable;
  if (!episode.stable) out["instability"] = episode.instability;
  out["success"] = episode.success;
  out["clean"] = CleanSuccess(episode);
  out["failure"] = episode.failure.empty() ? ordered_json(nullptr) : ordered_json(episode.failure);
  out["steps"] = steps;
  out["action_steps"] = episode.action_steps;
  out["moving_amount_mm"] = RoundDecimals(episode.moving_amount_mm, 1);
  return out;
}

}  // namespace clutterpick::eval
