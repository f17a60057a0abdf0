#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clutterpick/eval/episode.h"

namespace clutterpick::eval {

// `x` rounded to `decimals` places, -0 as 0: the fixed decimals of every report and JSON
// document, so that they are stable and readable.
double RoundDecimals(double x, int decimals);

// One episode as `run --json` prints it (docs/output-formats.md). `with_timing` adds the
// wall-clock field plan_ms per step; without it the document depends only on the seed.
nlohmann::ordered_json EpisodeJson(const EpisodeResult& episode, bool with_timing);

// Which table a scene belongs to, by its name: "patterns" (pattern01-10: the paper's Table I),
// "Scene A", "Scene B" (Table II), "slide suite", "random piles" (pile_*, the generator's
// names: the large study); any other scene is counted under `set_name`, the folder or name of
// the set it came in, and under "random piles" when that is empty.
std::string SuiteOf(const std::string& scene_name, const std::string& set_name = "");
// An episode's suite: its own label when set, else SuiteOf its scene's name.
std::string SuiteOfEpisode(const EpisodeResult& episode);

// Per suite and method: episodes, successes with a 95% Wilson interval, mean action steps of
// the successful episodes and mean moving amount with 95% normal intervals, failure causes.
struct MethodSummary {
  std::string suite;
  std::string method;
  int episodes = 0;
  int successes = 0;
  double success_low = 0.0, success_high = 0.0;     // 95% interval of the success rate
  double steps_mean = 0.0, steps_ci = 0.0;          // of successful episodes
  double moving_mean_mm = 0.0, moving_ci_mm = 0.0;  // of successful episodes
  int collapse = 0, grasp_failed = 0, step_limit = 0, sim_fault = 0;
  // Successes where nothing collapsed at any step, the grasp's included (the paper's success
  // forgives a collapse at the final grasp).
  int clean = 0;
  int held_slide = 0;  // successes with at least one slide holding a box
};
// Whether an episode succeeded with nothing collapsing at any step.
bool CleanSuccess(const EpisodeResult& episode);
// Whether an episode carried out a slide that held a box.
bool HeldASlide(const EpisodeResult& episode);
std::vector<MethodSummary> Summarise(const std::vector<EpisodeResult>& episodes);

std::string TablesMarkdown(const std::vector<MethodSummary>& summary);
std::string TablesCsv(const std::vector<MethodSummary>& summary);

// A self-contained HTML page (pictures embedded as data URIs): the tables, a success chart,
// and per episode with kept images every step's top-down picture (target red, held box blue,
// slide arrow, removed boxes listed), depth frame and the planner's choice with its value.
std::string ReportHtml(const std::vector<EpisodeResult>& episodes,
                       const std::vector<MethodSummary>& summary, const std::string& title);

}  // namespace clutterpick::eval
