#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "clutterpick/core/action.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/transition_model.h"
#include "clutterpick/planner/belief.h"
#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/pomdp/pomcp.h"

namespace clutterpick::planner {

// The three methods of the paper's Table I (docs/planner.md), and a stronger variant of
// its simple baseline.
enum class Method {
  kProposed,   // POMCP with slide, slide-support, remove and grasp
  kSingleArm,  // the same planner with support disabled and no remove
  // The paper's: remove the highest box of the whole clutter until the target is graspable,
  // then grasp.
  kSimple,
  kSimpleTarget,  // the same, taking only boxes that lie over the target
};
std::string MethodName(Method method);
// Throws core::InputError(source, text, ...) for another name.
Method ParseMethod(const std::string& text, const std::string& source);

struct PlannerConfig {
  ClutterConfig clutter;
  long simulations = 1000;
  BeliefConfig belief;
  // Root-parallel search: this many trees, each on a thread of its own with its own workspace,
  // the simulations shared between them (pomdp::ParallelPomcp). 1: one tree, on the caller's
  // thread.
  int search_threads = 1;
  // Keep the search tree from one decision to the next (the engine's Update): the subtree below
  // the action taken and the observation seen becomes the next root, searched on with the new
  // belief. Off: every decision searches a fresh tree.
  bool reuse_tree = false;
};

// The problem's configuration for a method (single-arm: no support, no remove).
ClutterConfig ConfigFor(Method method, const ClutterConfig& base);

struct RootAction {
  core::Action action;
  long visits = 0;
  double value = 0.0;
};

// One decision: the chosen action and what the search knew about it.
struct Decision {
  core::Action action = core::Grasp{};
  double value = 0.0;            // the chosen action's value at the root (0 for simple)
  std::vector<RootAction> root;  // the root's actions, most visited first
  long simulations = 0;
  long model_calls = 0;
  double plan_ms = 0.0;
  int legal_actions = 0;
};

// A planner decides the next action on the agent's belief (OMPL's Planner::solve, DESPOT's
// Solver): one required method. Decide may be called again on the same belief with more actions
// refused (the robot could not carry out the last choice): it then continues the same decision.
class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string name() const = 0;
  // The next action on `belief`, never one in `refused`. `seed` is the step's search stream.
  virtual Decision Decide(const Belief& belief, const std::vector<core::Action>& refused,
                          uint64_t seed) = 0;
  // The robot carried out `action`; the next Decide is on the belief after it. Default: nothing.
  virtual void Carried(const core::Action& action) { (void)action; }
};

// The planner of `method`: POMCP for proposed and single-arm (ConfigFor), the rule for simple
// and simple-target, for `cell`'s hands on `table`. `model` and `cell` must outlive it.
std::unique_ptr<Planner> MakePlanner(Method method, const model::TransitionModel& model,
                                     const PlannerConfig& config, const cell::CellConfig& cell,
                                     const core::Table& table);

// The engine's parameters for a clutter search.
pomdp::PomcpConfig SearchConfigFor(const ClutterConfig& config, uint64_t seed);
// The decision from a search's root statistics: the highest value among the actions with at
// least a tenth of the most visits (a lucky action tried twice does not win over one the search
// settled on), never one in `excluded` (a grasp when nothing is left).
Decision ChooseAtRoot(const std::vector<pomdp::ActionStats>& stats, const ActionSpace& actions,
                      const std::vector<core::Action>& excluded);

}  // namespace clutterpick::planner
