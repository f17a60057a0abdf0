#include "clutterpick/planner/planner.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/planner/pomcp_planner.h"
#include "clutterpick/planner/simple_planner.h"

namespace clutterpick::planner {

std::string MethodName(Method method) {
  switch (method) {
    case Method::kProposed:
      return "proposed";
    case Method::kSingleArm:
      return "single-arm";
    case Method::kSimple:
      return "simple";
    case Method::kSimpleTarget:
      return "simple-target";
  }
  return "?";
}

Method ParseMethod(const std::string& text, const std::string& source) {
  if (text == "proposed") return Method::kProposed;
  if (text == "single-arm") return Method::kSingleArm;
  if (text == "simple") return Method::kSimple;
  if (text == "simple-target") return Method::kSimpleTarget;
  throw core::InputError(source, text,
                         "is not a method: proposed, single-arm, simple or simple-target");
}

ClutterConfig ConfigFor(Method method, const ClutterConfig& base) {
  ClutterConfig config = base;
  if (method == Method::kSingleArm) {
    config.allow_support = false;
    config.allow_remove = false;
    config.slide_distances_m = config.single_arm_slide_distances_m;
  }
  return config;
}

namespace {

bool Contains(const std::vector<core::Action>& actions, const core::Action& action) {
  return std::find(actions.begin(), actions.end(), action) != actions.end();
}

}  // namespace

pomdp::PomcpConfig SearchConfigFor(const ClutterConfig& config, uint64_t seed) {
  pomdp::PomcpConfig search;
  search.max_depth = config.max_depth;
  search.exploration = config.exploration;
  search.start_particles = 1;  // replaced by the belief
  search.seed = seed;
  return search;
}

Decision ChooseAtRoot(const std::vector<pomdp::ActionStats>& root_stats, const ActionSpace& actions,
                      const std::vector<core::Action>& excluded) {
  Decision decision;
  // The simulations' own visits and returns: a preferred action's prior steers the search
  // towards it, but is no evidence for it.
  std::vector<pomdp::ActionStats> stats = root_stats;
  decision.legal_actions = static_cast<int>(stats.size());
  std::stable_sort(stats.begin(), stats.end(), [](const auto& a, const auto& b) {
    return a.sampled_visits > b.sampled_visits;
  });
  long most = 0;
  for (const auto& s : stats) {
    if (!Contains(excluded, actions.Decode(s.action))) most = std::max(most, s.sampled_visits);
  }
  double best = -std::numeric_limits<double>::infinity();
  bool chosen = false;
  for (const auto& s : stats) {
    const core::Action action = actions.Decode(s.action);
    decision.root.push_back({action, s.sampled_visits, s.sampled_value});
    if (Contains(excluded, action) || s.sampled_visits == 0 || 10 * s.sampled_visits < most) {
      continue;
    }
    if (s.sampled_value > best) {
      best = s.sampled_value;
      decision.action = action;
      decision.value = s.sampled_value;
      chosen = true;
    }
  }
  if (!chosen) decision.action = core::Grasp{};  // nothing else is left to try
  return decision;
}

std::unique_ptr<Planner> MakePlanner(Method method, const model::TransitionModel& model,
                                     const PlannerConfig& config, const cell::CellConfig& cell,
                                     const core::Table& table) {
  switch (method) {
    case Method::kProposed:
    case Method::kSingleArm:
      return std::make_unique<PomcpPlanner>(MethodName(method), model,
                                            ConfigFor(method, config.clutter), config, cell, table);
    case Method::kSimple:
    case Method::kSimpleTarget:
      return std::make_unique<SimplePlanner>(method, config.clutter, cell);
  }
  throw core::InputError("planner", "method", "is not a method");
}

}  // namespace clutterpick::planner
