#include "clutterpick/scenario/stability.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace clutterpick::scenario {
namespace {

core::Box MakeBox(const std::string& id, const core::Vec3& size, const core::Vec3& pos, double yaw,
                  double mass) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = pos;
  box.yaw = yaw;
  box.mass = mass;
  return box;
}

// Values rounded as a scene file holds them (0.1 mm, 1e-4 rad), so a saved scene is this one.
double Round(double x, double scale) { return std::round(x * scale) / scale; }

}  // namespace

Drift LeaveAlone(const core::Scene& scene, double seconds, const world::WorldConfig& config) {
  world::World world(scene, world::SizedForPile(config, static_cast<int>(scene.objects.size())));
  const core::State before = world.TrueState();
  Drift drift;
  drift.fault = !world.Wait(seconds);
  const core::State after = world.TrueState();
  for (int i = 0; i < before.size(); ++i) {
    const double shift = (after.objects[i].pos - before.objects[i].pos).norm();
    if (drift.worst_object < 0 || shift > drift.max_shift_m) {
      drift.max_shift_m = shift;
      drift.worst_object = i;
    }
    drift.max_tilt_deg = std::max(drift.max_tilt_deg, world.Report(i).tilt_deg);
  }
  return drift;
}

core::Scene LoneBox(core::Rng& rng, const std::string& name, const core::Table& table) {
  core::Scene scene;
  scene.name = name;
  scene.target = "t";
  scene.table = table;
  const core::Vec3 size(Round(rng.Uniform(0.04, 0.14), 1e4), Round(rng.Uniform(0.04, 0.12), 1e4),
                        Round(rng.Uniform(0.02, 0.07), 1e4));
  const double yaw = Round(rng.Uniform(-std::numbers::pi, std::numbers::pi), 1e4);
  // The footprint's half extents along the table's axes, so that it lies wholly on the table.
  const double c = std::abs(std::cos(yaw)), s = std::abs(std::sin(yaw));
  const double reach_x = 0.5 * (c * size.x() + s * size.y());
  const double reach_y = 0.5 * (s * size.x() + c * size.y());
  const double limit_x = 0.5 * table.size.x() - reach_x - 1e-3;
  const double limit_y = 0.5 * table.size.y() - reach_y - 1e-3;
  const core::Vec3 pos(Round(rng.Uniform(-limit_x, limit_x), 1e4),
                       Round(rng.Uniform(-limit_y, limit_y), 1e4), 0.5 * size.z());
  scene.objects.push_back(MakeBox("t", size, pos, yaw, 0.2));
  scene.objects.back().friction = 0.5;
  core::ValidateSceneGeometry(scene, name);
  return scene;
}

core::Scene BoardAcrossTwo(core::Rng& rng, const std::string& name) {
  core::Scene scene;
  scene.name = name;
  scene.target = "t";
  const double h = Round(rng.Uniform(0.025, 0.05), 1e4);
  const double gap = Round(rng.Uniform(0.005, 0.03), 1e4);
  const core::Vec3 target(Round(rng.Uniform(0.08, 0.12), 1e4), Round(rng.Uniform(0.08, 0.12), 1e4),
                          h);
  const core::Vec3 neighbour(Round(rng.Uniform(0.08, 0.12), 1e4),
                             Round(rng.Uniform(0.08, 0.12), 1e4), h);
  const core::Vec3 board(Round(rng.Uniform(0.18, 0.22), 1e4), Round(rng.Uniform(0.15, 0.18), 1e4),
                         Round(rng.Uniform(0.02, 0.03), 1e4));
  // The target's right side at x = -gap / 2, the neighbour's left side at +gap / 2.
  const double xt = Round(-0.5 * gap - 0.5 * target.x(), 1e4);
  const double xn = Round(0.5 * gap + 0.5 * neighbour.x(), 1e4);
  // The board's centre over the neighbour, at least 1 cm inside it, and its other end at least
  // 2 cm over the target.
  const double lo = xn - 0.5 * neighbour.x() + 0.01;
  const double hi = std::min(xn + 0.5 * neighbour.x() - 0.01, -0.5 * gap - 0.02 + 0.5 * board.x());
  const double xb = Round(rng.Uniform(lo, hi), 1e4);
  const double yaw = Round(rng.Uniform(-0.15, 0.15), 1e4);
  scene.objects.push_back(MakeBox("t", target, {xt, 0.0, 0.5 * h}, 0.0, 0.2));
  scene.objects.push_back(
      MakeBox("n", neighbour, {xn, Round(rng.Uniform(-0.02, 0.02), 1e4), 0.5 * h}, 0.0, 0.2));
  scene.objects.push_back(MakeBox("b", board, {xb, 0.0, h + 0.5 * board.z()}, yaw, 0.3));
  core::ValidateSceneGeometry(scene, name);
  return scene;
}

}  // namespace clutterpick::scenario
