#include "clutterpick/scenario/scene_generator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>

#include "clutterpick/cell/rules.h"
#include "clutterpick/core/coverage.h"
#include "clutterpick/core/error.h"

namespace clutterpick::scenario {
namespace {

const std::string kTargetId = "t";
// A box rests on the tops within this of the highest one under it, with its centre at least
// kRestMarginM inside the region they hold it up on.
constexpr double kFlatToleranceM = 5e-4;
constexpr double kRestMarginM = 0.005;

// The highest top, among boxes `placed`, under `footprint` (overlap above a sliver counts).
double SupportHeight(const core::Scene& scene, const std::vector<int>& placed,
                     const core::OrientedRect& footprint) {
  double height = 0.0;
  for (int j : placed) {
    const core::YawBox other = scene.objects[j].Geometry();
    if (core::RectOverlapArea(footprint, other.Footprint()) > 1e-6)
      height = std::max(height, other.Top());
  }
  return height;
}

// Generated values are rounded (0.1 mm, 1e-4 rad, 1 g) so that files read well; rounding comes
// before the checks, so what is saved is exactly what was found stable.
void RoundForFile(core::Scene& scene) {
  // Multiply by the integer scale, then divide: the nearest double to the decimal value.
  auto round = [](double x, double scale) { return std::round(x * scale) / scale; };
  for (core::Box& box : scene.objects) {
    for (int a = 0; a < 3; ++a) {
      box.pos[a] = round(box.pos[a], 1e4);
      box.size[a] = round(box.size[a], 1e3);
    }
    box.yaw = round(box.yaw, 1e4);
    box.mass = round(box.mass, 1e3);
  }
}

bool Valid(const core::Scene& scene) {
  try {
    core::ValidateSceneGeometry(scene, scene.name);
    return true;
  } catch (const core::InputError&) {
    return false;
  }
}

}  // namespace

world::SettleReport CheckStability(const core::Scene& scene, const world::WorldConfig& config) {
  world::World world(scene, config);
  return world.Settle(/*stop_when_unstable=*/true);
}

bool RestsAsWritten(const core::Scene& scene, const PileConfig& config) {
  if (!Valid(scene)) return false;
  // Building the world costs more than settling it: size the solver to the pile being checked.
  const world::WorldConfig world =
      world::SizedForPile(config.world, static_cast<int>(scene.objects.size()));
  const world::SettleReport settle = CheckStability(scene, world);
  return settle.stable && settle.max_shift_m <= config.rest_shift_m &&
         settle.max_tilt_deg <= config.rest_tilt_deg;
}

void DropBoxes(core::Scene& scene, const std::vector<int>& order) {
  std::vector<int> placed;
  for (int i : order) {
    core::Box& box = scene.objects[i];
    box.pos.z() = SupportHeight(scene, placed, box.Geometry().Footprint()) + 0.5 * box.size.z();
    placed.push_back(i);
  }
}

namespace {

// Pulls a box that overhangs the table back inside it.
void KeepOnTable(const core::Table& table, core::Box& box) {
  const core::OrientedRect rect = box.Geometry().Footprint();
  double reach_x = 0.0, reach_y = 0.0;
  for (const core::Vec2& corner : rect.Corners()) {
    reach_x = std::max(reach_x, std::abs(corner.x() - box.pos.x()));
    reach_y = std::max(reach_y, std::abs(corner.y() - box.pos.y()));
  }
  const core::Vec2 limit =
      0.5 * table.size - core::Vec2(reach_x, reach_y) - core::Vec2::Constant(0.005);
  box.pos.x() = std::clamp(box.pos.x(), -limit.x(), limit.x());
  box.pos.y() = std::clamp(box.pos.y(), -limit.y(), limit.y());
}

// The layer of each box (1: on the table), boxes resting only on boxes listed before them.
std::vector<int> Layers(const core::Scene& scene, const cell::SupportTolerances& tolerances) {
  std::vector<int> layer(scene.objects.size(), 1);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (cell::RestsOn(scene.objects[i].Geometry(), scene.objects[j].Geometry(), tolerances))
        layer[i] = std::max(layer[i], layer[j] + 1);
    }
  }
  return layer;
}

// Adds `box` to the pile, dropped onto what is beneath it; false (and the scene unchanged)
// when the pile would be invalid, taller than `max_layers` or would not rest as written.
bool TryAdd(core::Scene& scene, core::Box box, const PileConfig& pile) {
  KeepOnTable(scene.table, box);
  core::Scene next = scene;
  next.objects.push_back(box);
  RoundForFile(next);  // sizes first, so that the height below is exact
  std::vector<int> placed(next.objects.size() - 1);
  std::iota(placed.begin(), placed.end(), 0);
  core::Box& added = next.objects.back();
  added.pos.z() = SupportHeight(next, placed, added.Geometry().Footprint()) + 0.5 * added.size.z();
  RoundForFile(next);
  if (pile.max_layers > 0 && Layers(next, pile.world.cell.support).back() > pile.max_layers)
    return false;
  // It rests flat only on the boxes whose tops are at the height it comes down to, and only
  // with its centre well inside where they hold it; elsewhere it would lean on a corner.
  const core::YawBox geometry = added.Geometry();
  if (geometry.Bottom() > 1e-9) {
    const cell::SupportTolerances flat{.rest_gap_m = kFlatToleranceM};
    std::vector<core::RectFrame> supports;
    for (int j : placed) {
      const core::YawBox other = next.objects[j].Geometry();
      if (cell::RestsOn(geometry, other, flat)) supports.push_back(other.Footprint());
    }
    const core::OrientedRect footprint = geometry.Footprint();
    if (core::SupportMargin(footprint, supports, footprint.center) < kRestMarginM) return false;
  }
  // Boxes that go under a stacked target come before it: check them as a pile of their own.
  core::Scene check = next;
  if (check.TargetIndex() < 0) check.target = check.objects.front().id;
  if (!RestsAsWritten(check, pile)) return false;
  scene = std::move(next);
  return true;
}

}  // namespace

core::Scene RandomPile(const PileConfig& config, core::Rng& rng, const std::string& name) {
  const double pi = std::numbers::pi;
  // Boxes go down one at a time and each must leave the pile stable, so a pile grows to its
  // drawn size instead of being rejected whole (which favoured small piles).
  constexpr int kTriesPerBox = 12;
  for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
    core::Scene scene;
    scene.name = name;
    scene.target = kTargetId;
    const int count = config.min_boxes + rng.UniformInt(config.max_boxes - config.min_boxes + 1);
    const bool target_stacked = rng.Bernoulli(config.target_stacked_probability);

    auto random_box = [&](const std::string& id, double min_edge) {
      core::Box box;
      box.id = id;
      box.size = {rng.Uniform(min_edge, config.max_edge_m),
                  rng.Uniform(min_edge, config.max_edge_m),
                  rng.Uniform(config.min_height_m, config.max_height_m)};
      box.yaw = rng.Uniform(-0.5 * pi, 0.5 * pi);
      box.mass = std::clamp(600.0 * box.size.prod(), 0.05, 1.0);  // cardboard with contents
      return box;
    };

    // Boxes under a stacked target come first, so that it can rest on them.
    core::Box target = random_box(kTargetId, config.target_min_edge_m);
    target.pos.head<2>() = core::Vec2(rng.Uniform(-0.08, 0.08), rng.Uniform(-0.06, 0.06));
    int next_id = 1;
    bool ok = true;
    if (target_stacked) {
      const int under = 1 + rng.UniformInt(2);
      for (int k = 0; k < under && ok; ++k) {
        core::Box base = random_box(fmt::format("b{}", next_id++), 0.06);
        base.size.z() = std::min(base.size.z(), 0.04);
        base.pos.head<2>() =
            target.pos.head<2>() + core::Vec2(rng.Uniform(-0.04, 0.04), rng.Uniform(-0.04, 0.04));
        ok = TryAdd(scene, base, config);
      }
    }
    if (!ok || !TryAdd(scene, target, config)) continue;

    int failures = 0;
    while (static_cast<int>(scene.objects.size()) < count && failures < kTriesPerBox) {
      core::Box box = random_box(fmt::format("b{}", next_id), config.min_edge_m);
      const double angle = rng.Uniform(0.0, 2.0 * pi);
      const bool on_top = rng.Bernoulli(config.stack_probability);
      const double distance = on_top ? rng.Uniform(0.0, 0.5 * config.spread_m)
                                     : rng.Uniform(0.5 * config.spread_m, config.spread_m);
      box.pos.head<2>() =
          target.pos.head<2>() + distance * core::Vec2(std::cos(angle), std::sin(angle));
      if (TryAdd(scene, box, config)) {
        ++next_id;
        failures = 0;
      } else {
        ++failures;
      }
    }
    if (static_cast<int>(scene.objects.size()) >= config.min_boxes) return scene;
  }
  throw std::runtime_error(
      fmt::format("no stable random pile found in {} attempts", config.max_attempts));
}

core::Scene PerturbScene(const core::Scene& base, double shift_m, double turn_rad, core::Rng& rng,
                         const std::string& name, int max_attempts) {
  // Boxes are put down again from the lowest up, so each lands on what supports it.
  std::vector<int> order(base.objects.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return base.objects[a].pos.z() - 0.5 * base.objects[a].size.z() <
           base.objects[b].pos.z() - 0.5 * base.objects[b].size.z();
  });
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    core::Scene scene = base;
    scene.name = name;
    for (core::Box& box : scene.objects) {
      box.pos.x() += rng.Uniform(-shift_m, shift_m);
      box.pos.y() += rng.Uniform(-shift_m, shift_m);
      box.yaw += rng.Uniform(-turn_rad, turn_rad);
    }
    DropBoxes(scene, order);
    RoundForFile(scene);
    if (!Valid(scene)) continue;
    if (CheckStability(scene).stable) return scene;
  }
  throw std::runtime_error(fmt::format("no stable perturbation of \"{}\" found in {} attempts",
                                       base.name, max_attempts));
}

std::string StabilityVerdict(const core::Scene& scene, const std::string& source, bool settle,
                             bool allow_unstable) {
  if (!settle) return "ok";
  world::World world(scene);
  const world::SettleReport report = world.Settle();
  const std::string problem = world::DescribeInstability(report, world.ids());
  if (problem.empty()) {
    return fmt::format("ok, stable (largest shift {:.1f} mm)", report.max_shift_m * 1e3);
  }
  if (!allow_unstable) throw core::InputError(source, "objects", problem);
  return "ok (unstable, allowed): " + problem;
}

}  // namespace clutterpick::scenario
