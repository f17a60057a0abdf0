#include "clutterpick/pomdp/pomcp.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "clutterpick/pomdp/episode.h"
#include "clutterpick/pomdp/rocksample.h"
#include "clutterpick/pomdp/tiger.h"
#include "common/test_scale.h"

// Counts every allocation of the program, so that a test can see the search loop make none.
namespace {
std::atomic<long> allocations{0};
}  // namespace
void* operator new(size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
// GCC, once it inlines these into the library's deallocations, takes free() of memory from
// operator new for a mismatch; here operator new is malloc, so it is not one.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace clutterpick::pomdp {
namespace {

// The score tests hold their means to bounds in standard errors of the episodes they ran, so a
// sanitizer run's fewer episodes (test_scale.h) meet a looser bar, never none.
int Episodes(int normal) { return test_scale::PomdpEpisodes(normal); }

// One pull of one of two arms, paying 1 with probability 0.4 or 0.6.
struct Pull {};
class TwoArmedBandit final : public Problem<Pull> {
 public:
  int NumActions() const override { return 2; }
  double Discount() const override { return 0.95; }
  double RewardRange() const override { return 1.0; }
  Pull SampleStartState(core::Rng&) const override { return {}; }
  StepResult Step(Workspace&, Pull&, int action, core::Rng& rng) const override {
    return {0, rng.Bernoulli(action == 0 ? 0.4 : 0.6) ? 1.0 : 0.0, true};
  }
};

TEST(PomcpTest, UctPicksTheBetterArmOfATwoArmedBandit) {
  const TwoArmedBandit bandit;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    PomcpConfig config;
    config.seed = seed;
    Pomcp<Pull> search(bandit, config);
    search.Search({.simulations = 3000});
    EXPECT_EQ(search.BestAction(), 1) << "seed " << seed;
    const std::vector<ActionStats> stats = search.RootStats();
    ASSERT_EQ(stats.size(), 2u);
    EXPECT_GT(stats[1].visits, stats[0].visits);  // UCT spends most pulls on the better arm
    EXPECT_EQ(stats[0].visits + stats[1].visits, 3000);
    EXPECT_NEAR(stats[1].value, 0.6, 0.05);
  }
}

// Mean discounted return of the hand policy over `episodes`.
Summary TigerHandPolicyReturn(int episodes) {
  const Tiger tiger;
  std::vector<double> returns;
  for (int e = 0; e < episodes; ++e) {
    core::Rng world(1000 + e);
    TigerState truth = tiger.SampleStartState(world);
    History history;
    double total = 0.0, weight = 1.0;
    for (int step = 0; step < 100; ++step) {
      const int action = TigerHandPolicy(history);
      BaseWorkspace ws;
      const StepResult r = tiger.Step(ws, truth, action, world);
      total += weight * r.reward;
      weight *= tiger.Discount();
      if (r.terminal) break;
      history.push_back({action, r.observation});
    }
    returns.push_back(total);
  }
  return Summarise(returns);
}

TEST(PomcpTest, OnTigerPomcpDoesAtLeastAsWellAsListeningForALeadOfTwo) {
  const Tiger tiger;
  const int episodes = Episodes(1000);
  const Summary hand = TigerHandPolicyReturn(episodes);
  std::vector<double> returns;
  for (int e = 0; e < episodes; ++e) {
    PomcpConfig config;
    config.seed = static_cast<uint64_t>(e);
    returns.push_back(
        RunEpisode(tiger, config, {.simulations = 4096}, 1, 1000 + static_cast<uint64_t>(e), 100)
            .discounted_return);
  }
  const Summary pomcp = Summarise(returns);
  std::printf("tiger: hand policy %.2f +- %.2f, POMCP %.2f +- %.2f (%d episodes)\n", hand.mean,
              hand.standard_error, pomcp.mean, pomcp.standard_error, episodes);
  // Both face the same tigers: POMCP may fall short of the hand policy by chance alone, but not
  // by two standard errors of the difference.
  EXPECT_GE(pomcp.mean, hand.mean - 2.0 * std::hypot(hand.standard_error, pomcp.standard_error));
}

// Discounted returns of `runs` RockSample episodes, both cores working.
std::vector<double> RockSampleReturns(const RockSample& problem, long simulations, int threads,
                                      int runs, uint64_t seed) {
  std::vector<double> returns(runs);
  std::vector<std::thread> workers;
  const int lanes = threads == 1 ? 2 : 1;  // a parallel search already uses both cores
  for (int lane = 0; lane < lanes; ++lane) {
    workers.emplace_back([&, lane] {
      for (int run = lane; run < runs; run += lanes) {
        PomcpConfig config;
        config.seed = seed + static_cast<uint64_t>(run);
        returns[run] = RunEpisode(problem, config, {.simulations = simulations}, threads,
                                  5000 + static_cast<uint64_t>(run), 100)
                           .discounted_return;
      }
    });
  }
  for (std::thread& w : workers) w.join();
  return returns;
}

// RockSample(7, 8) at 2^14 simulations a step: the POMCP paper (Silver and Veness 2010) reports
// a mean discounted return of about 20. Walking straight east to the exit, sampling nothing,
// earns 10 * 0.95^6 = 7.35: any search that uses its sensor must beat that.
constexpr double kPomcpPaperRockSample78 = 20.0;
const double kExitEastReturn = 10.0 * std::pow(0.95, 6);

// Student's t at one-sided 99.5% for `df` >= 1 degrees of freedom: the mean of df + 1 samples
// falls this many of its estimated standard errors below the true mean once in 200. Between
// the tabulated df, the next lower one's (larger) value.
double StudentT995(int df) {
  static constexpr std::pair<int, double> kTable[] = {
      {1, 63.657}, {2, 9.925},  {3, 5.841},  {4, 4.604},  {5, 4.032},
      {6, 3.707},  {7, 3.499},  {8, 3.355},  {9, 3.250},  {10, 3.169},
      {15, 2.947}, {20, 2.845}, {30, 2.750}, {60, 2.660}, {120, 2.617}};
  double t = kTable[0].second;
  for (const auto& [at, value] : kTable) {
    if (df >= at) t = value;
  }
  return t;
}

// The mean of `runs` episodes against the paper's value: below it by chance, but not by more
// than Student's t (99.5%) standard errors of that mean; and above walking straight to the exit.
void ExpectRockSample78ScoresThePapersValue(int runs) {
  const RockSample problem(7, 8);
  const Summary s = Summarise(RockSampleReturns(problem, 1 << 14, 1, runs, 0));
  std::printf("rocksample(7,8), 2^14 simulations: %.2f +- %.2f over %d runs\n", s.mean,
              s.standard_error, runs);
  EXPECT_GE(s.mean, kPomcpPaperRockSample78 - StudentT995(runs - 1) * s.standard_error);
  EXPECT_GT(s.mean, kExitEastReturn);
}

TEST(PomcpTest, OnAFewRockSample78EpisodesItScoresNearThePapersValue) {
  ExpectRockSample78ScoresThePapersValue(Episodes(6));
}

// The benchmark: 100 episodes, a standard error near half a point.
TEST(PomcpBenchmark, OnRockSample78ItScoresWhatThePomcpPaperReports) {
  ExpectRockSample78ScoresThePapersValue(Episodes(100));
}

TEST(PomcpTest, AFixedSeedGivesIdenticalTrajectories) {
  const RockSample problem(7, 8);
  for (int threads : {1, 2}) {
    auto trajectory = [&] {
      PomcpConfig config;
      config.seed = 42;
      core::Rng world(7);
      RockSampleState truth = problem.SampleStartState(world);
      ParallelPomcp<RockSampleState> planner(problem, config, threads);
      std::vector<int> actions;
      for (int step = 0; step < 12; ++step) {
        planner.Search({.simulations = 2000});
        actions.push_back(planner.BestAction());
        BaseWorkspace ws;
        const StepResult r = problem.Step(ws, truth, actions.back(), world);
        if (r.terminal) break;
        planner.Update(actions.back(), r.observation);
      }
      return actions;
    };
    EXPECT_EQ(trajectory(), trajectory()) << threads << " threads";
  }
}

TEST(PomcpTest, ASearchCanBeResumed) {
  const RockSample problem(7, 8);
  PomcpConfig config;
  config.seed = 3;
  Pomcp<RockSampleState> once(problem, config), twice(problem, config);
  once.Search({.simulations = 3000});
  twice.Search({.simulations = 1000});
  twice.Search({.simulations = 2000});
  const std::vector<ActionStats> a = once.RootStats(), b = twice.RootStats();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].visits, b[i].visits);
    EXPECT_DOUBLE_EQ(a[i].value, b[i].value);
  }
}

TEST(PomcpTest, ASearchAllocatesNothingPerSimulationOnceWarm) {
  const RockSample problem(7, 8);
  PomcpConfig config;
  config.seed = 9;
  Pomcp<RockSampleState> search(problem, config);
  search.Search({.simulations = 2000});  // warms the scratch buffers
  const long before = allocations.load();
  search.Search({.simulations = 20000});
  // Only the reservations at the start of the call: the node arrays, the particles, the history.
  EXPECT_LE(allocations.load() - before, 8);
  std::printf("allocations during 20000 simulations: %ld\n", allocations.load() - before);
}

TEST(PomcpTest, TheTreeBelowTheRealStepIsKeptAndItsBeliefIsConsistent) {
  const Tiger tiger;
  PomcpConfig config;
  config.seed = 1;
  Pomcp<TigerState> search(tiger, config);
  search.Search({.simulations = 4000});
  const long nodes = search.tree_nodes();
  ASSERT_TRUE(search.Update(Tiger::kListen, Tiger::kHearLeft));
  // The new root is the old child: its visits and subtree come along.
  long visits = 0;
  for (const ActionStats& s : search.RootStats()) visits += s.visits;
  EXPECT_GT(visits, 100);
  EXPECT_LT(search.tree_nodes(), nodes);
  // Hearing the tiger on the left makes it more likely there: 0.85 of the particles.
  int left = 0;
  for (const TigerState& s : search.root_particles()) left += s.tiger_left;
  const double share = static_cast<double>(left) / search.root_particles().size();
  EXPECT_NEAR(share, 0.85, 0.05) << search.root_particles().size() << " particles";
}

TEST(PomcpTest, ReinvigorationRefillsABeliefThatRanOut) {
  const RockSample problem(7, 8);
  PomcpConfig config;
  config.seed = 5;
  config.min_root_particles = 50;
  Pomcp<RockSampleState> search(problem, config);
  // No search: no particle reached any child, so the belief after the step is all
  // reinvigorated, and each is consistent with the report.
  ASSERT_TRUE(search.Update(RockSample::kFirstCheck + 3, RockSample::kGood));
  EXPECT_EQ(search.root_particles().size(), 50u);
  for (const RockSampleState& s : search.root_particles()) EXPECT_EQ(s.reports[3], 1);
}

TEST(PomcpBenchmark, ParallelAndSerialSearchesOfTheSameBudgetScoreAlike) {
  const RockSample problem(7, 8);
  const int runs = Episodes(60);
  const Summary serial = Summarise(RockSampleReturns(problem, 1 << 12, 1, runs, 100));
  const Summary parallel = Summarise(RockSampleReturns(problem, 1 << 12, 2, runs, 100));
  std::printf("2^12 simulations: serial %.2f +- %.2f, two trees %.2f +- %.2f\n", serial.mean,
              serial.standard_error, parallel.mean, parallel.standard_error);
  const double se = std::hypot(serial.standard_error, parallel.standard_error);
  EXPECT_LE(std::abs(serial.mean - parallel.mean), 2.0 * se);
}

TEST(PomcpTest, BadParametersAreOneClearError) {
  const RockSample problem(7, 8);
  Pomcp<RockSampleState> search(problem, PomcpConfig{});
  EXPECT_THROW(search.Search({.simulations = 0}), core::InputError);
  EXPECT_THROW(search.Search({.simulations = -5}), core::InputError);
  PomcpConfig negative;
  negative.exploration = -1.0;
  try {
    Pomcp<RockSampleState> bad(problem, negative);
    FAIL() << "accepted c = -1";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.path(), "exploration");
  }
  EXPECT_THROW(RockSample(0, 0), core::InputError);
  EXPECT_THROW(RockSample(3, 10), core::InputError);  // ten rocks on nine cells
  EXPECT_THROW(ParallelPomcp<RockSampleState>(problem, PomcpConfig{}, 0), core::InputError);
}

TEST(RockSampleTest, FollowsThePomcpDefinition) {
  const RockSample problem(7, 8);
  EXPECT_EQ(problem.NumActions(), 13);
  EXPECT_EQ(problem.start().x, 0);
  EXPECT_EQ(problem.start().y, 3);
  RockSampleState s;
  s.x = 0;
  s.y = 1;  // on rock 1
  s.good = 1u << 1;
  core::Rng rng(0);
  BaseWorkspace ws;
  // The sensor is exact on the rock's own cell and half right far away: 2^(-d/20).
  EXPECT_DOUBLE_EQ(problem.CheckAccuracy(s, 1), 1.0);
  EXPECT_NEAR(problem.CheckAccuracy(s, 3), 0.5 * (1 + std::pow(2.0, -std::hypot(6, 2) / 20)),
              1e-12);
  EXPECT_EQ(problem.Step(ws, s, RockSample::kFirstCheck + 1, rng).observation, RockSample::kGood);
  StepResult r = problem.Step(ws, s, RockSample::kSample, rng);
  EXPECT_EQ(r.reward, 10.0);
  EXPECT_EQ(problem.Step(ws, s, RockSample::kSample, rng).reward, -100.0);  // already sampled
  r = problem.Step(ws, s, RockSample::kWest, rng);                          // into the west wall
  EXPECT_EQ(r.reward, -100.0);
  s.x = 6;
  r = problem.Step(ws, s, RockSample::kEast, rng);
  EXPECT_EQ(r.reward, 10.0);
  EXPECT_TRUE(r.terminal);
}

}  // namespace
}  // namespace clutterpick::pomdp
