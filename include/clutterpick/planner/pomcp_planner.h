#pragma once

#include <memory>
#include <string>
#include <vector>

#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/planner/planner.h"
#include "clutterpick/pomdp/pomcp.h"

namespace clutterpick::planner {

// Proposed and single-arm (paper section III-D): POMCP over the belief's particles, on the
// clutter POMDP as `clutter` configures it. A refused action is chosen again from the same
// search (the search does not depend on what is refused, only the choice does); with
// reuse_tree, the next decision searches on in the subtree below the action carried out and
// the observation seen.
class PomcpPlanner final : public Planner {
 public:
  PomcpPlanner(std::string name, const model::TransitionModel& model, const ClutterConfig& clutter,
               const PlannerConfig& config, const cell::CellConfig& cell, const core::Table& table);

  std::string name() const override { return name_; }
  Decision Decide(const Belief& belief, const std::vector<core::Action>& refused,
                  uint64_t seed) override;
  void Carried(const core::Action& action) override;

 private:
  using Search = pomdp::ParallelPomcp<core::State, ClutterWorkspace>;
  // This step's search: on the last step's subtree where the belief allows (the same particles'
  // history, the action carried out and the observation seen), else on a fresh tree.
  void SearchStep(const Belief& belief, uint64_t seed);
  bool ReuseTree(const Belief& belief);
  long ModelCalls() const;

  std::string name_;
  const model::TransitionModel& model_;
  ClutterConfig clutter_;
  PlannerConfig config_;
  const cell::CellConfig& cell_;
  core::Table table_;
  std::unique_ptr<ClutterProblem> problem_;
  std::unique_ptr<Search> search_;  // refers to problem_
  Decision searched_;               // what this step's search reported
  bool searched_this_step_ = false;
  int carried_ = -1;  // the action index carried out from the last search's root, or -1
};

}  // namespace clutterpick::planner
