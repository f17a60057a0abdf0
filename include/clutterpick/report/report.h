#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "clutterpick/eval/episode.h"

namespace clutterpick::report {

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
  // Successes where nothing collapsed at any step, the grasp's included (eval::CleanSuccess).
  int clean = 0;
  int held_slide = 0;  // successes with at least one slide holding a box
};
std::vector<MethodSummary> Summarise(const std::vector<eval::EpisodeResult>& episodes);

std::string TablesMarkdown(const std::vector<MethodSummary>& summary);
std::string TablesCsv(const std::vector<MethodSummary>& summary);

// A self-contained HTML page (pictures embedded as data URIs): the tables, a success chart,
// and per episode with kept images every step's top-down picture (target red, held box blue,
// slide arrow, removed boxes listed), depth frame and the planner's choice with its value.
std::string ReportHtml(const std::vector<eval::EpisodeResult>& episodes,
                       const std::vector<MethodSummary>& summary, const std::string& title);

// The q-quantile (0..1) of `values` by linear interpolation; 0 for none.
double Percentile(std::vector<double> values, double q);

// Writes results.json (no wall-clock fields: the same seed gives the same file), timing.json,
// table.md, table.csv and report.html into `out`; returns the summary.
std::vector<MethodSummary> WriteResults(const std::vector<eval::EpisodeResult>& episodes,
                                        const std::filesystem::path& out, const std::string& title,
                                        const std::string& model_name);

}  // namespace clutterpick::report
