#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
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

// Which table a scene belongs to, by its name: "patterns" (pattern01-10: the paper's Table I),
// "Scene A", "Scene B" (Table II), "slide suite", "random piles" (pile_*, the generator's
// names: the large study); any other scene is counted under `set_name`, the folder or name of
// the set it came in, and under "random piles" when that is empty.
std::string SuiteOf(const std::string& scene_name, const std::string& set_name = "");
// An episode's suite: its own label when set, else SuiteOf its scene's name.
std::string SuiteOfEpisode(const EpisodeResult& episode);

}  // namespace clutterpick::eval
