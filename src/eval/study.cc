#include "clutterpick/eval/study.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "clutterpick/core/error.h"
#include "clutterpick/core/files.h"
#include "clutterpick/model/mlp_model.h"

namespace clutterpick::eval {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

EpisodeResult RunSceneEpisode(const std::string& file, const core::Scene& scene,
                              const model::TransitionModel& model, const EpisodeConfig& config) {
  try {
    return RunEpisode(scene, model, config);
  } catch (const UnstableScene& e) {
    throw core::InputError(file, "objects", e.what());
  }
}

std::vector<EpisodeResult> RunStudy(const std::vector<StudyJob>& jobs,
                                    const model::TransitionModel& model, int threads,
                                    const StudyProgress& progress) {
  std::vector<EpisodeResult> results(jobs.size());
  std::atomic<size_t> next{0}, done{0};
  std::mutex error_mutex, progress_mutex;
  std::exception_ptr error;
  std::atomic<bool> failed{false};  // the first error stops every worker
  // Episodes side by side take one LibTorch thread each, so that they do not compete.
  if (threads > 1) model::SetInferenceThreads(1);
  auto work = [&] {
    for (size_t i = next++; i < jobs.size() && !failed; i = next++) {
      try {
        results[i] = RunSceneEpisode(jobs[i].file, *jobs[i].scene, model, jobs[i].config);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
      if (progress && !failed) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, jobs.size(), i, results[i]);
      }
    }
  };
  std::vector<std::thread> workers;
  for (int t = 1; t < threads; ++t) workers.emplace_back(work);
  work();
  for (std::thread& t : workers) t.join();
  if (error) std::rethrow_exception(error);
  return results;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(position));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  return values[lo] + (position - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::vector<MethodSummary> WriteResults(const std::vector<EpisodeResult>& episodes,
                                        const fs::path& out, const std::string& title,
                                        const std::string& model_name) {
  fs::create_directories(out);
  ordered_json list = ordered_json::array();
  ordered_json timing = ordered_json::array();
  std::vector<double> plan_ms, model_calls;
  for (const EpisodeResult& e : episodes) {
    list.push_back(EpisodeJson(e, false));
    ordered_json steps = ordered_json::array();
    for (const EpisodeStep& s : e.steps) {
      steps.push_back(RoundDecimals(s.plan_ms, 1));
      if (e.method != "simple" && e.method != "simple-target") {
        plan_ms.push_back(s.plan_ms);
        model_calls.push_back(static_cast<double>(s.model_calls));
      }
    }
    timing.push_back({{"scene", e.scene}, {"method", e.method}, {"plan_ms", steps}});
  }
  const std::vector<MethodSummary> summary = Summarise(episodes);
  core::WriteTextAtomically(out / "results.json",
                            ordered_json{{"model", model_name}, {"episodes", list}}.dump(1) + "\n");
  core::WriteTextAtomically(
      out / "timing.json",
      ordered_json{{"decisions", plan_ms.size()},
                   {"plan_ms_median", RoundDecimals(Percentile(plan_ms, 0.5), 1)},
                   {"plan_ms_p90", RoundDecimals(Percentile(plan_ms, 0.9), 1)},
                   {"model_calls_median", RoundDecimals(Percentile(model_calls, 0.5), 1)},
                   {"episodes", timing}}
              .dump(1) +
          "\n");
  core::WriteTextAtomically(out / "table.md", TablesMarkdown(summary));
  core::WriteTextAtomically(out / "table.csv", TablesCsv(summary));
  core::WriteTextAtomically(out / "report.html", ReportHtml(episodes, summary, title));
  return summary;
}

}  // namespace clutterpick::eval
