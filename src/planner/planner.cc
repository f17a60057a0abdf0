#include "clutterpick/planner/planner.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/perception/observation_model.h"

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

Decision PlanWithPomcp(const std::vector<core::State>& particles,
                       const model::TransitionModel& model, const ClutterConfig& config,
                       long simulations, uint64_t seed, const std::vector<core::Action>& excluded,
                       bool removing) {
  const auto start = std::chrono::steady_clock::now();
  ClutterProblem problem(particles, model, config, removing);
  pomdp::Pomcp<core::State> pomcp(problem, SearchConfigFor(config, seed));
  pomcp.SetRootParticles(particles);
  const pomdp::SearchReport report = pomcp.Search({simulations, 0.0});
  Decision decision = ChooseAtRoot(pomcp.RootStats(), problem.actions(), excluded);
  decision.simulations = report.simulations;
  decision.model_calls = problem.model_calls();
  decision.plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return decision;
}

Decision PlanSimple(Method method, const core::State& estimate, bool target_graspable,
                    const ClutterConfig& config, const std::vector<core::Action>& excluded) {
  const auto start = std::chrono::steady_clock::now();
  Decision decision;
  decision.action = core::Grasp{};
  if (!target_graspable) {
    auto allowed = [&](int k) {
      return Grippable(estimate, k, config.cell.hands.gripper, config.removable_max_occlusion) &&
             !Contains(excluded, core::Action{core::Remove{k}});
    };
    const int highest = method == Method::kSimpleTarget ? HighestBoxOverTarget(estimate, allowed)
                                                        : HighestBox(estimate, allowed);
    if (highest > 0) decision.action = core::Remove{highest};
  }
  decision.plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return decision;
}

std::vector<core::State> UpdateBelief(const std::vector<core::State>& particles,
                                      const core::Action& action,
                                      const model::TransitionModel& model,
                                      const core::Observation& observation,
                                      const std::vector<core::Rgb>& colors,
                                      const cell::CameraIntrinsics& camera, double tolerance_m,
                                      int particles_wanted, core::Rng& rng) {
  // A box the belief does not hold has come into view (it lay hidden under one that moved or
  // went): no particle can explain it, and a belief without it would plan as if the target
  // were free of it.
  for (const core::ObservedBox& box : observation.boxes) {
    if (std::find(colors.begin(), colors.end(), box.color) == colors.end()) return {};
  }
  std::vector<core::State> moved = particles;
  if (const auto* slide = std::get_if<core::Slide>(&action)) {
    const std::vector<core::Slide> slides(particles.size(), *slide);
    moved = model.PredictBatch(particles, slides, &rng);
  } else if (const auto* remove = std::get_if<core::Remove>(&action)) {
    for (core::State& state : moved) state.objects[remove->object].present = false;
  }
  std::vector<core::State> survivors;
  for (core::State& state : moved) {
    const double error = perception::ObservationError(perception::PredictObservation(state, camera),
                                                      colors, observation);
    if (error <= tolerance_m) survivors.push_back(std::move(state));
  }
  if (survivors.empty()) return survivors;
  const size_t kept = survivors.size();
  while (static_cast<int>(survivors.size()) < particles_wanted) {
    survivors.push_back(survivors[rng.UniformInt(static_cast<int>(kept))]);
  }
  return survivors;
}

}  // namespace clutterpick::planner
