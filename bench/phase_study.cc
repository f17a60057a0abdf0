// The world with phases that end at rest against the fixed-phase world (docs/decisions.md,
// "Phases that end at rest"): the same random piles (the sim dataset's), each settled and slid
// as a sim sample is, both ways; the largest distance between a box's poses, the two ways, and
// the thread's CPU time a sample takes each way.
//
//   build/bench/phase_study [--piles N] [--fixed-phases] [--tolerance X] [--dense] [--pyramidal]
//                           [--slide-speed MPS] [--timestep S]
//
// The flags change the faster world: the fixed phase times and settling minimums kept (so that
// only the solver differs), its solver's tolerance, MuJoCo's choice of dense or sparse
// matrices, pyramidal friction cones, the pusher's speed along the slide, the time step.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "clutterpick/scenario/data_generation.h"
#include "clutterpick/scenario/scene_generator.h"
#include "clutterpick/world/world.h"

namespace {

using namespace clutterpick;

double ThreadSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  int piles = 100;
  scenario::GenerationConfig fixed, fast;
  fixed.pile.world = world::FixedPhaseWorld();
  for (int a = 1; a < argc; ++a) {
    const std::string flag = argv[a];
    if (flag == "--piles" && a + 1 < argc) {
      piles = std::atoi(argv[++a]);
    } else if (flag == "--tolerance" && a + 1 < argc) {
      fast.pile.world.solver_tolerance = std::atof(argv[++a]);
    } else if (flag == "--slide-speed" && a + 1 < argc) {
      fast.pile.world.slide_speed_mps = std::atof(argv[++a]);
    } else if (flag == "--timestep" && a + 1 < argc) {
      fast.pile.world.timestep_s = std::atof(argv[++a]);
    } else if (flag == "--fixed-phases") {
      fast.pile.world.phases_end_at_rest = false;
      fast.pile.world.scene_settle_min_s = fixed.pile.world.scene_settle_min_s;
      fast.pile.world.action_settle_min_s = fixed.pile.world.action_settle_min_s;
    } else if (flag == "--rest-speed" && a + 1 < argc) {
      fast.pile.world.settle_speed_mps = std::atof(argv[++a]);
      fast.pile.world.settle_turn_rad_s = 20.0 * fast.pile.world.settle_speed_mps;
    } else if (flag == "--pyramidal") {
      fast.pile.world.elliptic_cones = false;
    } else if (flag == "--dense") {
      fast.pile.world.sparse_solver = false;
    } else {
      std::fprintf(stderr, "phase_study: unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  std::vector<double> differences;
  double fixed_s = 0.0, fast_s = 0.0;
  int made = 0;
  for (int index = 0; index < piles; ++index) {
    core::Rng rng = core::Rng(0).Fork(static_cast<uint64_t>(index));
    const core::Scene scene = scenario::RandomPile(fixed.pile, rng, "sample");
    core::Rng fixed_rng = rng, fast_rng = rng;
    double t = ThreadSeconds();
    const auto a = scenario::PileSlideSample(scene, fixed, fixed_rng);
    fixed_s += ThreadSeconds() - t;
    t = ThreadSeconds();
    const auto b = scenario::PileSlideSample(scene, fast, fast_rng);
    fast_s += ThreadSeconds() - t;
    if (a.has_value() != b.has_value()) {
      std::printf("pile %d: a sample one way only\n", index);
      continue;
    }
    if (!a) continue;
    ++made;
    differences.push_back(scenario::LargestPoseDifference(*a, *b));
  }
  std::sort(differences.begin(), differences.end());
  auto at = [&](double q) {
    if (differences.empty()) return 0.0;
    return 1e3 * differences[std::min(differences.size() - 1,
                                      static_cast<size_t>(q * differences.size()))];
  };
  auto over = [&](double m) {
    return std::count_if(differences.begin(), differences.end(), [m](double d) { return d > m; });
  };
  std::printf(
      "%d piles, %d samples both ways: largest box difference median %.3f mm, 90th %.3f mm, max "
      "%.1f mm; over 0.5 mm %ld, over 1 mm %ld, over 5 mm %ld; CPU per pile fixed %.1f ms, "
      "faster %.1f ms\n",
      piles, made, at(0.5), at(0.9), at(1.0), over(5e-4), over(1e-3), over(5e-3),
      1e3 * fixed_s / piles, 1e3 * fast_s / piles);
}
