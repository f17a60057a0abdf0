// How still the world keeps what should stand still (docs/decisions.md, "The table top"): seeded
// lone boxes anywhere on the table, piles from `generate random`, and boards across two boxes,
// each left alone for 5 s from its pose in the scene; the largest drift of any box.
//
//   build/bench/stability_study [--table plane|box] [--lone N] [--piles N] [--boards N]
//                               [--timeconst S] [--impratio R] [--seconds S]
//                               [--save DIR [--save-over MM]]
// --save writes every scene over its family's limits (or drifting more than --save-over MM) to
// DIR, to replay with `clutterpick`.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/scenario/scene_generator.h"
#include "clutterpick/scenario/stability.h"

namespace {

using namespace clutterpick;

struct Family {
  std::string name;
  int count = 0;
  double shift_limit_m = 0.0;
  double tilt_limit_deg = 0.0;
  std::function<core::Scene(int)> scene;  // scene k of the family
};

bool Over(const Family& family, const scenario::Drift& d) {
  return d.fault || d.max_shift_m > family.shift_limit_m || d.max_tilt_deg > family.tilt_limit_deg;
}

// Leaves every scene of the family alone on every core; the drifts come back in order.
std::vector<scenario::Drift> Run(const Family& family, double seconds,
                                 const world::WorldConfig& config, const std::string& save_dir,
                                 double save_over_m) {
  std::vector<scenario::Drift> results(family.count);
  std::atomic<int> next{0};
  std::vector<std::thread> threads;
  for (unsigned t = 0; t < std::max(1u, std::thread::hardware_concurrency()); ++t) {
    threads.emplace_back([&] {
      for (int k = next++; k < family.count; k = next++) {
        const core::Scene scene = family.scene(k);
        results[k] = scenario::LeaveAlone(scene, seconds, config);
        if (!save_dir.empty() &&
            (Over(family, results[k]) || results[k].max_shift_m > save_over_m)) {
          core::SaveScene(scene, save_dir + "/" + scene.name + ".json");
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  return results;
}

void Summarise(const Family& family, const std::vector<scenario::Drift>& drifts) {
  if (drifts.empty()) return;
  std::vector<double> shifts;
  int over = 0, faults = 0, worst = 0;
  double max_tilt = 0.0;
  for (size_t k = 0; k < drifts.size(); ++k) {
    const scenario::Drift& d = drifts[k];
    shifts.push_back(d.max_shift_m);
    if (Over(family, d)) ++over;
    faults += d.fault;
    if (d.max_shift_m > drifts[worst].max_shift_m) worst = static_cast<int>(k);
    max_tilt = std::max(max_tilt, d.max_tilt_deg);
  }
  std::vector<double> sorted = shifts;
  std::sort(sorted.begin(), sorted.end());
  std::printf(
      "%-7s %5zu scenes: %4d over %.0f mm or %.0f deg (%d faults); largest drift: median %.3f mm, "
      "90th %.3f mm, max %.1f mm (scene %d); largest tilt %.2f deg\n",
      family.name.c_str(), drifts.size(), over, family.shift_limit_m * 1e3, family.tilt_limit_deg,
      faults, sorted[sorted.size() / 2] * 1e3, sorted[sorted.size() * 9 / 10] * 1e3,
      sorted.back() * 1e3, worst, max_tilt);
}

}  // namespace

int main(int argc, char** argv) {
  world::WorldConfig config;
  int lone = 1000, piles = 200, boards = 200;
  double seconds = 5.0;
  std::string save_dir;
  double save_over_m = 1e9;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string flag = argv[a], value = argv[a + 1];
    if (flag == "--table") {
      config.table_top = value == "box" ? world::TableTop::kBox : world::TableTop::kPlane;
    } else if (flag == "--lone") {
      lone = std::atoi(value.c_str());
    } else if (flag == "--piles") {
      piles = std::atoi(value.c_str());
    } else if (flag == "--boards") {
      boards = std::atoi(value.c_str());
    } else if (flag == "--timeconst") {
      config.contact_timeconst_s = std::atof(value.c_str());
    } else if (flag == "--dmax") {
      config.contact_impedance[1] = std::atof(value.c_str());
      config.contact_impedance[0] =
          std::min(config.contact_impedance[0], config.contact_impedance[1]);
    } else if (flag == "--dmin") {
      config.contact_impedance[0] = std::atof(value.c_str());
    } else if (flag == "--impratio") {
      config.impratio = std::atof(value.c_str());
    } else if (flag == "--save-over") {
      save_over_m = 1e-3 * std::atof(value.c_str());
    } else if (flag == "--save") {
      save_dir = value;
    } else if (flag == "--seconds") {
      seconds = std::atof(value.c_str());
    } else {
      std::fprintf(stderr, "stability_study: unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  const core::Rng pile_rng(0);  // `clutterpick generate random --seed 0`: stream k of seed 0
  const Family families[] = {
      {"lone", lone, 0.001, 1.0,
       [](int k) {
         core::Rng rng(10000 + k);
         return scenario::LoneBox(rng, fmt::format("lone{}", k));
       }},
      {"piles", piles, 0.005, 5.0,
       [&](int k) {
         core::Rng rng = pile_rng.Fork(static_cast<uint64_t>(k));
         scenario::PileConfig piles;
         piles.world = config;
         return scenario::RandomPile(piles, rng, fmt::format("pile_{:03d}", k + 1));
       }},
      {"boards", boards, 0.001, 1.0,
       [](int k) {
         core::Rng rng(20000 + k);
         return scenario::BoardAcrossTwo(rng, fmt::format("board{}", k));
       }},
  };
  for (const Family& family : families)
    Summarise(family, Run(family, seconds, config, save_dir, save_over_m));
  return 0;
}
