#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/eval/report.h"
#include "clutterpick/model/transition_model.h"

namespace clutterpick::eval {

// One episode of a study: a scene, the file it came from (for error messages) and its config.
struct StudyJob {
  std::string file;
  const core::Scene* scene = nullptr;
  EpisodeConfig config;
};

// An episode of the scene in `file`; an unstable scene is refused as `validate` refuses it
// (core::InputError naming the file).
EpisodeResult RunSceneEpisode(const std::string& file, const core::Scene& scene,
                              const model::TransitionModel& model, const EpisodeConfig& config);

// Every job on `threads` workers, the results in job order: each episode has its own seed, so
// the output does not depend on the scheduling. The first error stops the workers and is
// rethrown. `progress(done, total, job, episode)`, when set, is called after each episode with
// the index of its job and the episode, from any worker but never two at a time.
using StudyProgress =
    std::function<void(size_t done, size_t total, size_t job, const EpisodeResult& just_finished)>;
std::vector<EpisodeResult> RunStudy(const std::vector<StudyJob>& jobs,
                                    const model::TransitionModel& model, int threads,
                                    const StudyProgress& progress = {});

// The q-quantile (0..1) of `values` by linear interpolation; 0 for none.
double Percentile(std::vector<double> values, double q);

// Writes results.json (no wall-clock fields: the same seed gives the same file), timing.json,
// table.md, table.csv and report.html into `out`; returns the summary.
std::vector<MethodSummary> WriteResults(const std::vector<EpisodeResult>& episodes,
                                        const std::filesystem::path& out, const std::string& title,
                                        const std::string& model_name);

}  // namespace clutterpick::eval
