// How often the world's gripper lifts an uncovered target against its graspability score: the
// measurement behind the planner's graded grasp (ClutterConfig::graded_from_score,
// graded_sure_score) and the episode's minimum image score (EpisodeConfig::
// min_image_grasp_score), docs/decisions.md. Each scene is a lone target with 1-4 neighbours
// 0-3.5 cm from its sides, drawn from its own seed (not the benchmark's scenes). The target is
// scored on its true state (what the planner's particles approximate) and on a rendered image;
// the gripper goes to the image's pose.
//
//   build/bench/grasp_calibration [FIRST_SEED [COUNT]]   (default 7000 300)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/perception/depth_view.h"
#include "clutterpick/perception/graspability.h"
#include "clutterpick/perception/perception.h"
#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/world/world.h"

namespace {

using namespace clutterpick;

core::Box MakeBox(const std::string& id, const core::Vec3& size, const core::Vec2& xy, double yaw) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = core::Vec3(xy.x(), xy.y(), 0.5 * size.z());
  box.yaw = yaw;
  box.mass = std::clamp(600.0 * size.prod(), 0.05, 1.0);
  return box;
}

core::Scene TightScene(uint64_t seed) {
  core::Rng rng(seed);
  core::Scene scene;
  scene.name = fmt::format("tight{}", seed);
  scene.target = "t";
  const double width = rng.Uniform(0.06, 0.139), length = rng.Uniform(width, 0.17);
  const double height = rng.Uniform(0.025, 0.05), yaw = rng.Uniform(-0.3, 0.3);
  scene.objects.push_back(MakeBox("t", {length, width, height}, core::Vec2::Zero(), yaw));
  const core::OrientedRect target = scene.objects[0].Geometry().Footprint();
  const int wanted = 1 + rng.UniformInt(4);
  for (int side = 0; side < 4 && static_cast<int>(scene.objects.size()) <= wanted; ++side) {
    if (rng.Bernoulli(0.35)) continue;
    const double gap = rng.Uniform(0.0, 0.035);
    const double nw = rng.Uniform(0.04, 0.10), nl = rng.Uniform(0.06, 0.16);
    const double nh = rng.Uniform(0.025, 0.07);
    const core::Vec2 axis = side % 2 == 0 ? target.AxisX() : target.AxisY();
    const double half = side % 2 == 0 ? target.half_extent.x() : target.half_extent.y();
    const double sign = side < 2 ? 1.0 : -1.0;
    const double neighbour_yaw = yaw + (side % 2 == 0 ? 0.0 : M_PI / 2) + rng.Uniform(-0.15, 0.15);
    const core::Vec2 tangent(-axis.y(), axis.x());
    const core::Vec2 center =
        axis * sign * (half + gap + 0.5 * nw + 0.002) + tangent * rng.Uniform(-0.03, 0.03);
    const core::Box box = MakeBox(fmt::format("n{}", side), {nw, nl, nh}, center, neighbour_yaw);
    bool clash = false;
    for (const core::Box& other : scene.objects) {
      clash |=
          core::RectOverlapArea(other.Geometry().Footprint(), box.Geometry().Footprint()) > 0.0;
    }
    if (!clash) scene.objects.push_back(box);
  }
  return scene;
}

struct Outcome {
  double state_score, image_score;
  bool has_pose, lifted;
};

void PrintBins(const std::vector<Outcome>& outcomes, const char* name, bool by_image) {
  const double edges[] = {0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.01};
  std::printf(
      "| %s score | image offered a pose | lifted | no image pose |\n|---|---:|---:|---:|\n", name);
  for (size_t b = 0; b + 1 < std::size(edges); ++b) {
    int posed = 0, lifted = 0, unposed = 0;
    for (const Outcome& o : outcomes) {
      const double score = by_image ? o.image_score : o.state_score;
      if (score < edges[b] || score >= edges[b + 1]) continue;
      (o.has_pose ? posed : unposed) += 1;
      lifted += o.lifted ? 1 : 0;
    }
    std::printf("| %.2f-%.2f | %d | %d | %d |\n", edges[b], std::min(edges[b + 1], 1.0), posed,
                lifted, unposed);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const uint64_t first = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 7000;
  const int count = argc > 2 ? std::atoi(argv[2]) : 300;
  const cell::CellConfig cell;
  perception::GraspabilityEvaluator state_grasp(cell, planner::ClutterConfig{}.graspability);
  perception::GraspabilityEvaluator image_grasp(cell);
  std::vector<Outcome> outcomes;
  for (uint64_t seed = first; seed < first + static_cast<uint64_t>(count); ++seed) {
    world::World world(TightScene(seed));
    world.Settle();
    const core::State truth = world.TrueState();
    core::Rng camera(9);
    const cell::RgbdImage image = world.Render(camera);
    const perception::DepthView view(image, world.config().cell.camera.noise_sigma_at_1m_m);
    const perception::Perception seen =
        perception::Perceive(view, truth.target().size, world.config().cell);
    Outcome o{state_grasp.EvaluateOnState(truth, 0).score, 0.0, false, false};
    if (seen.observation.target >= 0) {
      const perception::GraspEvaluation grasp =
          perception::EvaluateGraspabilityOnImage(image_grasp, view, seen, seen.observation.target);
      o.image_score = grasp.score;
      o.has_pose = grasp.pose.has_value();
      if (grasp.pose) {
        const world::ActionResult result = world.Execute(core::Grasp{}, grasp.pose);
        o.lifted = result.ok && result.lifted_object == 0;
      }
    }
    outcomes.push_back(o);
  }
  std::printf("%zu scenes, seeds %llu-%llu\n\n", outcomes.size(),
              static_cast<unsigned long long>(first),
              static_cast<unsigned long long>(first + count - 1));
  PrintBins(outcomes, "true-state", false);
  std::printf("\n");
  PrintBins(outcomes, "image", true);
}
