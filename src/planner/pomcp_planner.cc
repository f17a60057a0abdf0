#include "clutterpick/planner/pomcp_planner.h"

#include <chrono>

namespace clutterpick::planner {

PomcpPlanner::PomcpPlanner(std::string name, const model::TransitionModel& model,
                           const ClutterConfig& clutter, const PlannerConfig& config,
                           const cell::CellConfig& cell, const core::Table& table)
    : name_(std::move(name)),
      model_(model),
      clutter_(clutter),
      config_(config),
      cell_(cell),
      table_(table) {}

long PomcpPlanner::ModelCalls() const {
  long calls = 0;
  for (int t = 0; t < search_->threads(); ++t)
    calls += search_->tree(t).workspace().model.predictions;
  return calls;
}

bool PomcpPlanner::ReuseTree(const Belief& belief) {
  if (!search_ || !config_.reuse_tree || belief.rebuilt() || carried_ < 0) return false;
  const uint64_t seen = problem_->ObservationKeyOf(belief.observation(), belief.colors());
  if (!search_->Update(carried_, seen)) return false;
  problem_->SetRoot(belief.particles(), belief.removing(), search_->tree(0).history().size());
  search_->ReplaceRootBelief(belief.particles());
  return true;
}

void PomcpPlanner::SearchStep(const Belief& belief, uint64_t seed) {
  if (!ReuseTree(belief)) {
    search_.reset();  // it refers to the problem
    problem_ = std::make_unique<ClutterProblem>(belief.particles(), model_, clutter_, cell_, table_,
                                                belief.removing());
    search_ = std::make_unique<Search>(*problem_, SearchConfigFor(clutter_, seed),
                                       config_.search_threads);
    search_->SetRootParticles(belief.particles());
  }
  const long calls_before = ModelCalls();
  searched_.simulations = search_->Search({config_.simulations, 0.0}).simulations;
  searched_.model_calls = ModelCalls() - calls_before;
  searched_this_step_ = true;
  carried_ = -1;
}

Decision PomcpPlanner::Decide(const Belief& belief, const std::vector<core::Action>& refused,
                              uint64_t seed) {
  const auto start = std::chrono::steady_clock::now();
  if (!searched_this_step_) SearchStep(belief, seed);
  Decision decision = ChooseAtRoot(search_->RootStats(), problem_->actions(), refused);
  decision.simulations = searched_.simulations;
  decision.model_calls = searched_.model_calls;
  decision.plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return decision;
}

void PomcpPlanner::Carried(const core::Action& action) {
  carried_ = searched_this_step_ ? problem_->actions().Encode(action) : -1;
  searched_this_step_ = false;
}

}  // namespace clutterpick::planner
