#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "clutterpick/core/error.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/pomdp/problem.h"

namespace clutterpick::pomdp {

// Partially Observable Monte-Carlo Planning (Silver & Veness, "Monte-Carlo Planning in Large
// POMDPs", NeurIPS 2010; docs/pomdp.md).

struct PomcpConfig {
  // UCT's exploration constant c in Q(h,a) + c sqrt(ln N(h) / N(h,a)); unset: the problem's
  // reward range, as the paper does.
  std::optional<double> exploration;
  // Simulations stop at this depth; 0: where discount^depth falls below 0.01.
  int max_depth = 0;
  // The initial belief: this many states drawn from the problem's start distribution.
  int start_particles = 1000;
  // Domain knowledge: a preferred action starts with these visits and this value; unset, the
  // problem's reward range (optimistic, so that it is tried early). POMCP's code starts them at
  // 1, which is pessimistic where returns are in the tens: on RockSample(7, 8) at 2^14
  // simulations that made the search ignore a good sample and score 15.7 instead of 19.8.
  int preferred_prior_visits = 10;
  std::optional<double> preferred_prior_value;
  // After a real step, a root belief with fewer particles than this is topped up to it by
  // reinvigoration (Problem::Reinvigorate), trying at most `reinvigoration_attempts` times each.
  int min_root_particles = 64;
  int reinvigoration_attempts = 20;
  uint64_t seed = 0;
};

// How long a search runs: a number of simulations, or wall time (then not reproducible).
struct Budget {
  long simulations = 0;
  double seconds = 0.0;
};

// Statistics of one action at the root.
struct ActionStats {
  int action = 0;
  long visits = 0;  // including prior visits of a preferred action
  double value = 0.0;
  // The same without a preferred action's prior: the simulations' own visits and mean return.
  long sampled_visits = 0;
  double sampled_value = 0.0;
};

struct SearchReport {
  long simulations = 0;  // run by this call
  double seconds = 0.0;
};

// Throws core::InputError for a budget with neither simulations nor seconds, or negative ones.
inline void ValidateBudget(const Budget& budget) {
  if (budget.simulations < 0 || budget.seconds < 0.0 ||
      (budget.simulations == 0 && budget.seconds <= 0.0)) {
    throw core::InputError("pomcp", "budget",
                           "needs a positive number of simulations or of seconds (got " +
                               std::to_string(budget.simulations) + " simulations, " +
                               std::to_string(budget.seconds) + " s)");
  }
}

// The search tree and its particle beliefs for one problem. Nodes live in two contiguous
// arrays addressed by index; a search reserves room for its simulations first, so that the hot
// loop allocates nothing. Search() can be called again to continue; Update() moves the root
// after a real step and keeps the subtree below it. The tree owns the problem's workspace for its
// searches: the problem is only read, so trees on several threads may share it.
template <typename State, typename Workspace = BaseWorkspace>
class Pomcp {
 public:
  using ProblemType = Problem<State, Workspace>;
  // Throws core::InputError naming the bad parameter.
  Pomcp(const ProblemType& problem, const PomcpConfig& config);

  // Runs simulations from the current root until the budget is spent.
  SearchReport Search(const Budget& budget);
  // The action of highest value at the root (ties: the most visited, then the lowest index);
  // -1 before any search.
  int BestAction() const;
  std::vector<ActionStats> RootStats() const;
  // After the real `action` gave `observation`: the matching child becomes the root, with the
  // particles that reached it, topped up by reinvigoration. False when no particle is consistent
  // with the history: the caller must supply a belief (SetRootParticles).
  bool Update(int action, uint64_t observation);
  // Replaces the tree with a fresh root whose belief is `particles` (the real history is kept).
  void SetRootParticles(std::vector<State> particles);
  // Replaces the root's belief and keeps the tree below it: for a caller that filters the
  // belief after a real step itself (and calls Update only to move the root).
  void ReplaceRootBelief(std::vector<State> particles) { root_particles_ = std::move(particles); }

  const std::vector<State>& root_particles() const { return root_particles_; }
  const History& history() const { return history_; }
  // What the searches wrote: the problem's caches and counters.
  const Workspace& workspace() const { return workspace_; }
  long tree_nodes() const { return static_cast<long>(observation_nodes_.size()); }
  static constexpr size_t kBytesPerObservationNode = 24;  // checked below
  static constexpr size_t kBytesPerActionNode = 24;

 private:
  // A history ending in an observation (a V-node).
  struct ObservationNode {
    uint64_t observation = 0;
    int32_t visits = 0;
    int32_t first_action = 0;  // its actions are action_nodes_[first_action, +num_actions)
    int32_t num_actions = 0;
    int32_t next_sibling = -1;  // the next observation node under the same action
  };
  // A history ending in an action (a Q-node).
  struct ActionNode {
    double value = 0.0;
    int32_t action = 0;
    int32_t visits = 0;
    int32_t first_child = -1;  // its observation nodes, linked by next_sibling
    int32_t prior = 0;         // of `visits`, the prior visits of a preferred action
  };
  static_assert(sizeof(ObservationNode) == kBytesPerObservationNode);
  static_assert(sizeof(ActionNode) == kBytesPerActionNode);

  int NewObservationNode(uint64_t observation, const State& state);
  int FindChild(int action_node, uint64_t observation) const;
  int SelectAction(int node);
  double Simulate(int node, State& state, int depth);
  double Rollout(State& state, int depth);
  void AddParticle(int node, const State& state);
  // Tops `particles` (those that reached the new root) up to min_root_particles by
  // reinvigoration after the real `action`.
  void Reinvigorate(int action, std::vector<State>* particles);
  // Makes the subtree below observation node `child` the whole tree, `child` its root.
  void KeepSubtree(int child);
  // Copies node `old` of the old arrays and everything below it; returns its new index.
  int CopySubtree(const std::vector<ObservationNode>& old_observations,
                  const std::vector<ActionNode>& old_actions, int old);

  const ProblemType& problem_;
  Workspace workspace_;
  PomcpConfig config_;
  double discount_;  // the problem's, asked once: it is used at every simulated step
  double exploration_;
  double prior_value_;
  int max_depth_;
  core::Rng rng_;
  std::vector<ObservationNode> observation_nodes_;
  std::vector<ActionNode> action_nodes_;
  int root_ = -1;
  std::vector<State> root_particles_;
  // Particles of the root's grandchildren (the next roots), tagged with their node.
  std::vector<std::pair<int32_t, State>> next_particles_;
  History history_;  // the real history, then the simulated steps during a simulation
  size_t real_history_ = 0;
  std::vector<int> scratch_actions_;
  std::vector<int> scratch_preferred_;
  std::vector<int> scratch_best_;
  State scratch_state_;
};

// Root parallelism: independent trees, one per thread, each from its own stream of the seed,
// merged at the root (visits summed, values averaged by visits, with and without the prior). The
// result depends on the seed and the number of threads only.
template <typename State, typename Workspace = BaseWorkspace>
class ParallelPomcp {
 public:
  using Tree = Pomcp<State, Workspace>;
  ParallelPomcp(const Problem<State, Workspace>& problem, const PomcpConfig& config, int threads);
  // A simulation budget is split between the trees; a time budget is given to each.
  SearchReport Search(const Budget& budget);
  int BestAction() const;
  std::vector<ActionStats> RootStats() const;
  bool Update(int action, uint64_t observation);
  // Every tree's: a fresh root on `particles`, or the same root with a new belief.
  void SetRootParticles(const std::vector<State>& particles);
  void ReplaceRootBelief(const std::vector<State>& particles);
  int threads() const { return static_cast<int>(trees_.size()); }
  const Tree& tree(int t) const { return trees_[t]; }

 private:
  std::vector<Tree> trees_;
};

// --- Implementation ------------------------------------------------------------------------

template <typename State, typename Workspace>
Pomcp<State, Workspace>::Pomcp(const ProblemType& problem, const PomcpConfig& config)
    : problem_(problem), workspace_(problem.NewWorkspace()), config_(config), rng_(config.seed) {
  if (config.exploration && !(*config.exploration >= 0.0)) {
    throw core::InputError(
        "pomcp", "exploration",
        "c must be zero or positive, got " + std::to_string(*config.exploration));
  }
  if (config.max_depth < 0) {
    throw core::InputError("pomcp", "max_depth", "must be zero (automatic) or positive");
  }
  if (config.start_particles < 1) {
    throw core::InputError("pomcp", "start_particles", "must be at least 1");
  }
  if (problem.NumActions() < 1) throw core::InputError("pomcp", "problem", "has no actions");
  const double discount = discount_ = problem.Discount();
  if (!(discount > 0.0 && discount <= 1.0)) {
    throw core::InputError("pomcp", "discount",
                           "must be in (0, 1], got " + std::to_string(discount));
  }
  exploration_ = config.exploration ? *config.exploration : problem.RewardRange();
  prior_value_ =
      config.preferred_prior_value ? *config.preferred_prior_value : problem.RewardRange();
  if (config.preferred_prior_visits < 0) {
    throw core::InputError("pomcp", "preferred_prior_visits", "must be zero or positive");
  }
  max_depth_ = config.max_depth > 0 ? config.max_depth
               : discount < 1.0 ? static_cast<int>(std::ceil(std::log(0.01) / std::log(discount)))
                                : 100;
  std::vector<State> particles;
  particles.reserve(config.start_particles);
  for (int i = 0; i < config.start_particles; ++i)
    particles.push_back(problem.SampleStartState(rng_));
  SetRootParticles(std::move(particles));
}

template <typename State, typename Workspace>
void Pomcp<State, Workspace>::SetRootParticles(std::vector<State> particles) {
  observation_nodes_.clear();
  action_nodes_.clear();
  next_particles_.clear();
  root_particles_ = std::move(particles);
  history_.resize(real_history_);
  root_ = root_particles_.empty() ? -1 : NewObservationNode(0, root_particles_.front());
}

template <typename State, typename Workspace>
int Pomcp<State, Workspace>::NewObservationNode(uint64_t observation, const State& state) {
  ObservationNode node;
  node.observation = observation;
  node.first_action = static_cast<int32_t>(action_nodes_.size());
  scratch_actions_.clear();
  problem_.LegalActions(workspace_, state, history_, &scratch_actions_);
  scratch_preferred_.clear();
  problem_.PreferredActions(workspace_, state, history_, &scratch_preferred_);
  for (int a : scratch_actions_) {
    ActionNode action;
    action.action = a;
    if (std::find(scratch_preferred_.begin(), scratch_preferred_.end(), a) !=
        scratch_preferred_.end()) {
      action.visits = config_.preferred_prior_visits;
      action.prior = config_.preferred_prior_visits;
      action.value = prior_value_;
    }
    action_nodes_.push_back(action);
  }
  node.num_actions = static_cast<int32_t>(scratch_actions_.size());
  observation_nodes_.push_back(node);
  return static_cast<int>(observation_nodes_.size()) - 1;
}

template <typename State, typename Workspace>
int Pomcp<State, Workspace>::FindChild(int action_node, uint64_t observation) const {
  for (int c = action_nodes_[action_node].first_child; c >= 0;
       c = observation_nodes_[c].next_sibling) {
    if (observation_nodes_[c].observation == observation) return c;
  }
  return -1;
}

template <typename State, typename Workspace>
int Pomcp<State, Workspace>::SelectAction(int node) {
  const ObservationNode& v = observation_nodes_[node];
  // An action never tried comes first; ties are broken at random so no index is favoured.
  const double log_visits = std::log(std::max(1, v.visits));
  double best = -std::numeric_limits<double>::infinity();
  scratch_best_.clear();
  for (int i = v.first_action; i < v.first_action + v.num_actions; ++i) {
    const ActionNode& q = action_nodes_[i];
    const double score = q.visits == 0 ? std::numeric_limits<double>::infinity()
                                       : q.value + exploration_ * std::sqrt(log_visits / q.visits);
    if (score > best) {
      best = score;
      scratch_best_.clear();
    }
    if (score == best) scratch_best_.push_back(i);
  }
  return scratch_best_.size() == 1
             ? scratch_best_.front()
             : scratch_best_[rng_.UniformInt(static_cast<int>(scratch_best_.size()))];
}

template <typename State, typename Workspace>
void Pomcp<State, Workspace>::AddParticle(int node, const State& state) {
  next_particles_.emplace_back(static_cast<int32_t>(node), state);
}

template <typename State, typename Workspace>
double Pomcp<State, Workspace>::Simulate(int node, State& state, int depth) {
  // A history with no legal action ends the simulation, as a terminal state would.
  if (depth >= max_depth_ || observation_nodes_[node].num_actions == 0) return 0.0;
  const int chosen = SelectAction(node);
  const int action = action_nodes_[chosen].action;
  const StepResult step = problem_.Step(workspace_, state, action, rng_);
  history_.push_back({action, step.observation});
  double total = step.reward;
  if (!step.terminal) {
    int child = FindChild(chosen, step.observation);
    const bool expanded = child < 0;
    if (expanded) {
      child = NewObservationNode(step.observation, state);
      observation_nodes_[child].next_sibling = action_nodes_[chosen].first_child;
      action_nodes_[chosen].first_child = child;
    }
    // The root's grandchildren keep the states that reach them: the next root's belief.
    if (depth == 0) AddParticle(child, state);
    total += discount_ * (expanded ? Rollout(state, depth + 1) : Simulate(child, state, depth + 1));
  }
  history_.pop_back();
  ObservationNode& v = observation_nodes_[node];
  ActionNode& q = action_nodes_[chosen];
  ++v.visits;
  ++q.visits;
  q.value += (total - q.value) / q.visits;
  return total;
}

template <typename State, typename Workspace>
double Pomcp<State, Workspace>::Rollout(State& state, int depth) {
  const size_t mark = history_.size();
  double total = 0.0, weight = 1.0;
  for (; depth < max_depth_; ++depth) {
    const int action = problem_.RolloutAction(workspace_, state, history_, rng_);
    if (action < 0) break;
    const StepResult step = problem_.RolloutStep(workspace_, state, action, rng_);
    total += weight * step.reward;
    if (step.terminal) break;
    history_.push_back({action, step.observation});
    weight *= discount_;
  }
  history_.resize(mark);
  return total;
}

template <typename State, typename Workspace>
SearchReport Pomcp<State, Workspace>::Search(const Budget& budget) {
  ValidateBudget(budget);
  SearchReport report;
  if (root_ < 0) return report;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // Each simulation adds at most one observation node, its actions and one particle.
  if (budget.simulations > 0) {
    const size_t more = static_cast<size_t>(budget.simulations);
    observation_nodes_.reserve(observation_nodes_.size() + more);
    action_nodes_.reserve(action_nodes_.size() + more * problem_.NumActions());
    next_particles_.reserve(next_particles_.size() + more);
    history_.reserve(real_history_ + 2 * max_depth_ + 2);
  }
  while (budget.simulations > 0 ? report.simulations < budget.simulations
                                : elapsed() < budget.seconds) {
    scratch_state_ = root_particles_[rng_.UniformInt(static_cast<int>(root_particles_.size()))];
    Simulate(root_, scratch_state_, 0);
    ++report.simulations;
  }
  report.seconds = elapsed();
  return report;
}

template <typename State, typename Workspace>
std::vector<ActionStats> Pomcp<State, Workspace>::RootStats() const {
  std::vector<ActionStats> stats;
  if (root_ < 0) return stats;
  const ObservationNode& v = observation_nodes_[root_];
  for (int i = v.first_action; i < v.first_action + v.num_actions; ++i) {
    const ActionNode& q = action_nodes_[i];
    const long sampled = q.visits - q.prior;
    const double sampled_value =
        sampled > 0 ? (q.value * q.visits - q.prior * prior_value_) / static_cast<double>(sampled)
                    : 0.0;
    stats.push_back({q.action, q.visits, q.value, sampled, sampled_value});
  }
  return stats;
}

// The highest value among tried actions; ties: more visits, then the lower index.
inline int BestOf(const std::vector<ActionStats>& stats) {
  int best = -1;
  for (size_t i = 0; i < stats.size(); ++i) {
    if (stats[i].visits == 0) continue;
    if (best < 0 || stats[i].value > stats[best].value ||
        (stats[i].value == stats[best].value && stats[i].visits > stats[best].visits)) {
      best = static_cast<int>(i);
    }
  }
  return best < 0 ? -1 : stats[best].action;
}

template <typename State, typename Workspace>
int Pomcp<State, Workspace>::BestAction() const {
  return BestOf(RootStats());
}

template <typename State, typename Workspace>
bool Pomcp<State, Workspace>::Update(int action, uint64_t observation) {
  history_.resize(real_history_);
  history_.push_back({action, observation});
  real_history_ = history_.size();
  int child = -1;
  if (root_ >= 0) {
    const ObservationNode& v = observation_nodes_[root_];
    for (int i = v.first_action; i < v.first_action + v.num_actions; ++i) {
      if (action_nodes_[i].action == action) child = FindChild(i, observation);
    }
  }
  std::vector<State> particles;
  for (auto& [node, state] : next_particles_) {
    if (node == child) particles.push_back(std::move(state));
  }
  Reinvigorate(action, &particles);
  if (particles.empty()) {
    SetRootParticles({});
    return false;
  }
  root_particles_ = std::move(particles);
  next_particles_.clear();
  if (child < 0) {
    observation_nodes_.clear();
    action_nodes_.clear();
    root_ = NewObservationNode(observation, root_particles_.front());
  } else {
    KeepSubtree(child);
  }
  return true;
}

template <typename State, typename Workspace>
void Pomcp<State, Workspace>::Reinvigorate(int action, std::vector<State>* particles) {
  // States of the old belief stepped with the real action, made consistent with the real
  // observation by the problem.
  const int wanted = config_.min_root_particles;
  if (static_cast<int>(particles->size()) >= wanted || root_particles_.empty()) return;
  const int needed = wanted - static_cast<int>(particles->size());
  for (int attempt = 0; attempt < needed * config_.reinvigoration_attempts &&
                        static_cast<int>(particles->size()) < wanted;
       ++attempt) {
    State state = root_particles_[rng_.UniformInt(static_cast<int>(root_particles_.size()))];
    const StepResult step = problem_.Step(workspace_, state, action, rng_);
    if (problem_.Reinvigorate(workspace_, &state, step.observation, history_, rng_)) {
      particles->push_back(std::move(state));
    }
  }
}

template <typename State, typename Workspace>
void Pomcp<State, Workspace>::KeepSubtree(int child) {
  std::vector<ObservationNode> old_observations;
  std::vector<ActionNode> old_actions;
  old_observations.swap(observation_nodes_);
  old_actions.swap(action_nodes_);
  observation_nodes_.reserve(old_observations.size());
  action_nodes_.reserve(old_actions.size());
  root_ = CopySubtree(old_observations, old_actions, child);
}

template <typename State, typename Workspace>
int Pomcp<State, Workspace>::CopySubtree(const std::vector<ObservationNode>& old_observations,
                                         const std::vector<ActionNode>& old_actions, int old) {
  const ObservationNode& from = old_observations[old];
  const int index = static_cast<int>(observation_nodes_.size());
  observation_nodes_.push_back(from);
  observation_nodes_[index].next_sibling = -1;
  observation_nodes_[index].first_action = static_cast<int32_t>(action_nodes_.size());
  for (int i = 0; i < from.num_actions; ++i) {
    ActionNode q = old_actions[from.first_action + i];
    q.first_child = -1;
    action_nodes_.push_back(q);
  }
  for (int i = 0; i < from.num_actions; ++i) {
    // Children in their original order, so the copy searches exactly as the original would.
    std::vector<int> children;
    for (int c = old_actions[from.first_action + i].first_child; c >= 0;
         c = old_observations[c].next_sibling) {
      children.push_back(c);
    }
    int32_t head = -1;
    for (auto it = children.rbegin(); it != children.rend(); ++it) {
      const int copied = CopySubtree(old_observations, old_actions, *it);
      observation_nodes_[copied].next_sibling = head;
      head = copied;
    }
    action_nodes_[observation_nodes_[index].first_action + i].first_child = head;
  }
  return index;
}

template <typename State, typename Workspace>
ParallelPomcp<State, Workspace>::ParallelPomcp(const Problem<State, Workspace>& problem,
                                               const PomcpConfig& config, int threads) {
  if (threads < 1) throw core::InputError("pomcp", "threads", "must be at least 1");
  core::Rng seeds(config.seed);
  for (int t = 0; t < threads; ++t) {
    PomcpConfig own = config;
    own.seed = threads == 1 ? config.seed : seeds.Fork(static_cast<uint64_t>(t)).NextU64();
    trees_.emplace_back(problem, own);
  }
}

template <typename State, typename Workspace>
SearchReport ParallelPomcp<State, Workspace>::Search(const Budget& budget) {
  ValidateBudget(budget);
  const int n = threads();
  if (n == 1) return trees_.front().Search(budget);  // on the caller's thread
  std::vector<SearchReport> reports(n);
  std::vector<std::thread> workers;
  const auto start = std::chrono::steady_clock::now();
  for (int t = 0; t < n; ++t) {
    Budget own = budget;
    if (budget.simulations > 0)
      own.simulations = budget.simulations / n + (t < budget.simulations % n);
    if (own.simulations == 0 && own.seconds <= 0.0) continue;
    workers.emplace_back([this, t, own, &reports] { reports[t] = trees_[t].Search(own); });
  }
  for (std::thread& w : workers) w.join();
  SearchReport total;
  for (const SearchReport& r : reports) total.simulations += r.simulations;
  total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return total;
}

template <typename State, typename Workspace>
std::vector<ActionStats> ParallelPomcp<State, Workspace>::RootStats() const {
  std::vector<ActionStats> merged;
  for (const Tree& tree : trees_) {
    for (const ActionStats& s : tree.RootStats()) {
      auto it = std::find_if(merged.begin(), merged.end(),
                             [&](const ActionStats& m) { return m.action == s.action; });
      if (it == merged.end()) {
        merged.push_back({s.action, 0, 0.0});
        it = merged.end() - 1;
      }
      if (s.visits > 0) {
        it->value = (it->value * it->visits + s.value * s.visits) / (it->visits + s.visits);
        it->visits += s.visits;
      }
      if (s.sampled_visits > 0) {
        it->sampled_value =
            (it->sampled_value * it->sampled_visits + s.sampled_value * s.sampled_visits) /
            (it->sampled_visits + s.sampled_visits);
        it->sampled_visits += s.sampled_visits;
      }
    }
  }
  return merged;
}

template <typename State, typename Workspace>
int ParallelPomcp<State, Workspace>::BestAction() const {
  return BestOf(RootStats());
}

template <typename State, typename Workspace>
void ParallelPomcp<State, Workspace>::SetRootParticles(const std::vector<State>& particles) {
  for (Tree& tree : trees_) tree.SetRootParticles(particles);
}

template <typename State, typename Workspace>
void ParallelPomcp<State, Workspace>::ReplaceRootBelief(const std::vector<State>& particles) {
  for (Tree& tree : trees_) tree.ReplaceRootBelief(particles);
}

template <typename State, typename Workspace>
bool ParallelPomcp<State, Workspace>::Update(int action, uint64_t observation) {
  std::vector<char> ok(trees_.size());
  for (size_t t = 0; t < trees_.size(); ++t) ok[t] = trees_[t].Update(action, observation);
  // A tree whose belief ran out borrows another's.
  const auto donor = std::find(ok.begin(), ok.end(), 1);
  if (donor == ok.end()) return false;
  for (size_t t = 0; t < trees_.size(); ++t) {
    if (!ok[t]) trees_[t].SetRootParticles(trees_[donor - ok.begin()].root_particles());
  }
  return true;
}

}  // namespace clutterpick::pomdp
