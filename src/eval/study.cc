#include "clutterpick/eval/study.h"

#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include "clutterpick/core/error.h"
#include "clutterpick/model/mlp_model.h"

namespace clutterpick::eval {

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

std::string SuiteOf(const std::string& scene_name, const std::string& set_name) {
  if (scene_name.rfind("pattern", 0) == 0) return "patterns";
  if (scene_name.rfind("sceneA", 0) == 0) return "Scene A";
  if (scene_name.rfind("sceneB", 0) == 0) return "Scene B";
  if (scene_name.rfind("slide", 0) == 0) return "slide suite";
  if (scene_name.rfind("pile_", 0) == 0 || set_name.empty()) return "random piles";
  return set_name;
}

std::string SuiteOfEpisode(const EpisodeResult& episode) {
  return episode.suite.empty() ? SuiteOf(episode.scene) : episode.suite;
}

}  // namespace clutterpick::eval
