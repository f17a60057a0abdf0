#pragma once

#include <string>
#include <vector>

#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/model/transition_model.h"
#include "planning_commands.h"

// Studies as evaluate and demo run them: every scene x method x repeat, resumable in the
// output folder and shared out over the MPI ranks (docs/cluster.md).
namespace clutterpick::app {

// The episodes of the scenes (from `files`, tabled under `set_names` where not shipped) with
// every method and repeat, in that order, whatever the ranks and threads. Episodes finished by
// an interrupted run of the same study in `out_dir` are kept; each new one is kept there as
// soon as it is done. Rank 0 gets them all, the other ranks nothing. A study refused for bad
// input leaves no output behind.
std::vector<eval::EpisodeResult> StudyEpisodes(
    const std::vector<std::string>& files, const std::vector<core::Scene>& scenes,
    const std::vector<std::string>& set_names, const std::vector<std::string>& methods, int repeats,
    const PlanningOptions& planning, const model::TransitionModel& model, int threads,
    const std::string& pictures, bool quiet, const std::string& out_dir);

// Once a study's results are written, its resumption files go.
void FinishStudy(const std::string& out_dir);

}  // namespace clutterpick::app
