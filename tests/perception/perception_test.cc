#include "clutterpick/perception/perception.h"

#include <cmath>
#include <filesystem>
#include <chrono>
#include <map>
#include <numbers>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "clutterpick/core/geometry.h"
#include "clutterpick/eval/scene_generator.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/observation_model.h"
#include "pile_fixture.h"

namespace clutterpick::perception {
namespace {

using core::Vec2;
using testing::ObservedPile;
using testing::ObservePile;

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<core::Scene> BenchmarkPatterns() {
  std::vector<core::Scene> scenes;
  for (int i = 1; i <= 10; ++i) {
    scenes.push_back(core::LoadScene(
        fmt::format("{}/scenes/pattern{:02d}.json", CLUTTERPICK_SOURCE_DIR, i)));
  }
  return scenes;
}

std::vector<core::Scene> RandomPiles(int count) {
  std::vector<core::Scene> scenes;
  for (int i = 0; i < count; ++i) {
    core::Rng rng(1000 + i);
    scenes.push_back(eval::RandomPile(eval::PileConfig{}, rng, fmt::format("pile{:02d}", i)));
  }
  return scenes;
}

// Errors of an observed rectangle against a true one, after turning the observed axes by a
// quarter turn when that matches them up better (a rectangle's own x axis is a convention).
struct RectError {
  double center_m, yaw_rad, edge_m;
};
RectError Compare(const Vec2& center, double yaw, const Vec2& size, const core::ObjectState& t) {
  Vec2 observed_size = size;
  double observed_yaw = yaw;
  if (core::YawDistance(yaw, t.yaw) > 0.25 * std::numbers::pi) {
    observed_yaw += 0.5 * std::numbers::pi;
    observed_size = Vec2(size.y(), size.x());
  }
  return {(center - t.pos.head<2>()).norm(), core::YawDistance(observed_yaw, t.yaw),
          (observed_size - t.size.head<2>()).cwiseAbs().maxCoeff()};
}

// Largest distance between matching corners of two rectangles, over the four ways to match.
double CornerDistance(const core::OrientedRect& a, const core::OrientedRect& b) {
  const auto ca = a.Corners();
  const auto cb = b.Corners();
  double best = 1e9;
  for (int shift = 0; shift < 4; ++shift) {
    double worst = 0.0;
    for (int k = 0; k < 4; ++k) worst = std::max(worst, (ca[k] - cb[(k + shift) % 4]).norm());
    best = std::min(best, worst);
  }
  return best;
}

// Everything the perception checks compare, for one pile.
struct PileReport {
  int fully_visible = 0;
  int found = 0;
  double worst_center_m = 0, worst_yaw_rad = 0, worst_edge_m = 0;
  int phantoms = 0;
  bool target_visible = false;
  double occlusion_error = 0;
  bool belief_covers = true;
  int partly_hidden = 0;
  double observation_error = 0;
  size_t particles = 0;
  std::string notes;
};

PileReport Evaluate(const ObservedPile& pile) {
  PileReport report;
  const core::State& truth = pile.truth;
  const core::Observation& observation = pile.perception.observation;
  const std::vector<PredictedBox> predicted =
      PredictObservation(truth, pile.image.intrinsics);
  for (int i = 0; i < truth.size(); ++i) {
    const core::ObjectState& t = truth.objects[i];
    if (predicted[i].visible_fraction < 0.999) continue;
    ++report.fully_visible;
    const core::ObservedBox* seen = observation.FindColor(world::ObjectColor(i));
    if (!seen) {
      report.notes += fmt::format(" object {} fully visible but not found;", i);
      continue;
    }
    ++report.found;
    const RectError e = Compare(seen->center, seen->yaw, seen->size, t);
    report.worst_center_m = std::max(report.worst_center_m, e.center_m);
    report.worst_yaw_rad = std::max(report.worst_yaw_rad, e.yaw_rad);
    report.worst_edge_m = std::max(report.worst_edge_m, e.edge_m);
    if (e.center_m > 0.005 || e.yaw_rad > 3 * kDeg || e.edge_m > 0.005) {
      report.notes += fmt::format(" object {}: centre {:.1f} mm, yaw {:.2f} deg, edge {:.1f} mm;",
                                  i, 1e3 * e.center_m, e.yaw_rad / kDeg, 1e3 * e.edge_m);
    }
  }
  for (const core::ObservedBox& box : observation.boxes) {
    bool real = false;
    for (int i = 0; i < truth.size(); ++i) {
      const core::ObjectState& t = truth.objects[i];
      if (box.color == world::ObjectColor(i) &&
          t.Geometry().Footprint().Contains(box.center, 0.005) &&
          std::abs(box.top_z - t.Top()) < 0.01) {
        real = true;
      }
    }
    if (!real) {
      ++report.phantoms;
      report.notes += fmt::format(" phantom at ({:.3f}, {:.3f});", box.center.x(), box.center.y());
    }
  }
  report.target_visible = observation.target >= 0;
  if (report.target_visible) {
    report.occlusion_error = std::abs(observation.target_occlusion - core::OcclusionRatio(truth));
  }
  report.observation_error = ObservationError(
      predicted, [&] {
        std::vector<core::Rgb> colors;
        for (int i = 0; i < truth.size(); ++i) colors.push_back(world::ObjectColor(i));
        return colors;
      }(), observation);

  // The belief: the hidden target's true pose and each partly hidden box's true extent lie
  // within 1 cm of some particle.
  core::Rng rng(7);
  const Belief belief = PriorBelief(pile.perception, rng);
  report.particles = belief.particles.size();
  const core::OrientedRect true_target = truth.target().Geometry().Footprint();
  if (report.target_visible && predicted[0].visible_fraction < 0.999) {
    bool covered = false;
    for (const Particle& p : belief.particles) {
      const core::ObjectState& o = p.state.target();
      covered |= (o.pos.head<2>() - true_target.center).norm() <= 0.01 &&
                 core::YawDistance(o.yaw, true_target.yaw) <= 5 * kDeg;
    }
    if (!covered) report.notes += " hidden target pose not in the belief;";
    report.belief_covers &= covered;
  }
  for (int i = 1; i < truth.size(); ++i) {
    if (predicted[i].visible_fraction >= 0.999) continue;
    int object = -1;
    for (size_t k = 1; k < belief.colors.size(); ++k) {
      if (belief.colors[k] == world::ObjectColor(i)) object = static_cast<int>(k);
    }
    if (object < 0) continue;  // not seen at all: not in the belief
    ++report.partly_hidden;
    double best = 1e9;
    for (const Particle& p : belief.particles) {
      best = std::min(best, CornerDistance(p.state.objects[object].Geometry().Footprint(),
                                           truth.objects[i].Geometry().Footprint()));
    }
    if (best > 0.01) {
      report.notes += fmt::format(" object {} extent {:.1f} mm from the belief;", i, 1e3 * best);
      report.belief_covers = false;
    }
  }
  return report;
}

void ExpectPerceptionMatchesTruth(const std::vector<core::Scene>& scenes, double min_coverage) {
  int covered = 0;
  for (size_t s = 0; s < scenes.size(); ++s) {
    const ObservedPile pile = ObservePile(scenes[s], 100 + s);
    const PileReport r = Evaluate(pile);
    SCOPED_TRACE(fmt::format("{}:{}", pile.name, r.notes));
    EXPECT_EQ(r.found, r.fully_visible);
    EXPECT_LT(r.worst_center_m, 0.005);
    EXPECT_LT(r.worst_yaw_rad, 3 * kDeg);
    EXPECT_LT(r.worst_edge_m, 0.005);
    EXPECT_EQ(r.phantoms, 0);
    if (r.target_visible) {
      EXPECT_LE(r.occlusion_error, 0.03);
    }
    EXPECT_LE(r.observation_error, 0.02);
    EXPECT_LE(r.particles, 256u);
    EXPECT_GT(r.particles, 0u);
    covered += r.belief_covers;
    std::printf("%-10s visible %d/%d  centre %.1f mm  yaw %.2f deg  edge %.1f mm  occ.err %.3f  "
                "obs.err %.1f mm  particles %zu  hidden %d %s%s\n",
                pile.name.c_str(), r.found, r.fully_visible, 1e3 * r.worst_center_m,
                r.worst_yaw_rad / kDeg, 1e3 * r.worst_edge_m, r.occlusion_error,
                1e3 * r.observation_error, r.particles, r.partly_hidden,
                r.belief_covers ? "covered" : "NOT covered", r.notes.c_str());
  }
  EXPECT_GE(covered, min_coverage * scenes.size());
}

TEST(PerceptionTest, BenchmarkPatternsMatchTheTrueState) {
  ExpectPerceptionMatchesTruth(BenchmarkPatterns(), 0.95);
}

TEST(PerceptionTest, RandomPilesMatchTheTrueState) {
  ExpectPerceptionMatchesTruth(RandomPiles(50), 0.95);
}

}  // namespace
}  // namespace clutterpick::perception
namespace clutterpick::perception {
TEST(PerceptionDebug, Pile) {
  const int index = std::atoi(std::getenv("PILE") ? std::getenv("PILE") : "14");
  core::Rng rng(1000 + index);
  auto t0 = std::chrono::steady_clock::now();
  const auto scene = eval::RandomPile(eval::PileConfig{}, rng, "debug");
  auto t1 = std::chrono::steady_clock::now();
  const auto pile = testing::ObservePile(scene, 100 + index);
  auto t2 = std::chrono::steady_clock::now();
  core::Rng brng(7);
  const Belief belief = PriorBelief(pile.perception, brng);
  auto t3 = std::chrono::steady_clock::now();
  {
    auto a = std::chrono::steady_clock::now();
    const auto rep = eval::CheckStability(scene);
    auto b = std::chrono::steady_clock::now();
    world::World w(scene);
    w.Settle();
    auto c = std::chrono::steady_clock::now();
    std::printf("check %.3f s stable %d; full settle %.3f s, %ld steps\n", std::chrono::duration<double>(b-a).count(), rep.stable, std::chrono::duration<double>(c-b).count(), w.steps());
  }
  std::printf("gen %.3f observe %.3f belief %.3f s\n", std::chrono::duration<double>(t1-t0).count(), std::chrono::duration<double>(t2-t1).count(), std::chrono::duration<double>(t3-t2).count());
  std::printf("exact %.4f est %.4f poses %zu\n", core::OcclusionRatio(pile.truth), pile.perception.observation.target_occlusion, pile.perception.target_poses.size());
  const auto pred = PredictObservation(pile.truth, pile.image.intrinsics);
  int i = 0;
  for (auto& o : pile.truth.objects) {
    const auto c = world::ObjectColor(i);
    std::printf("obj%d %.3f %.3f %.3f yaw %.3f size %.3f %.3f %.3f top %.3f | pred vis %d frac %.3f c %.4f %.4f size %.4f %.4f area %.5f\n", i, o.pos.x(), o.pos.y(), o.pos.z(), o.yaw, o.size.x(), o.size.y(), o.size.z(), o.Top(), pred[i].visible, pred[i].visible_fraction, pred[i].center.x(), pred[i].center.y(), pred[i].size.x(), pred[i].size.y(), pred[i].visible_area_m2);
    std::printf("      tilt %.2f deg\n", pile.world->Report(i).tilt_deg);
    if (auto* b = pile.perception.observation.FindColor(c)) std::printf("      seen %.4f %.4f yaw %.3f top %.4f size %.4f %.4f area %.5f\n", b->center.x(), b->center.y(), b->yaw, b->top_z, b->size.x(), b->size.y(), b->visible_area_m2);
    ++i;
  }
  if (!pile.perception.target_poses.empty()) {
    const auto& T = pile.perception.target_poses.front();
    const auto& t = pile.truth.target();
    std::printf("pose %.4f %.4f yaw %.4f vs true %.4f %.4f yaw %.4f\n", T.center.x(), T.center.y(), T.yaw, t.pos.x(), t.pos.y(), t.yaw);
    // per-sample comparison on the TRUE footprint
    const auto F = t.Geometry().Footprint();
    int n = 0, truth_cov = 0, est_cov = 0, fn = 0, fp = 0;
    const int tgt = pile.perception.observation.target; (void)tgt;
    for (double u = -F.half_extent.x() + 0.0015; u < F.half_extent.x(); u += 0.003)
      for (double v = -F.half_extent.y() + 0.0015; v < F.half_extent.y(); v += 0.003) {
        const Vec2 xy = F.center + u * F.AxisX() + v * F.AxisY();
        bool tc = false;
        for (int j = 1; j < pile.truth.size(); ++j) if (pile.truth.objects[j].Top() > t.Top() + 1e-3 && pile.truth.objects[j].Geometry().Footprint().Contains(xy)) tc = true;
        core::OrientedRect tiny; tiny.center = xy; tiny.yaw = 0; tiny.half_extent = Vec2(0.0015, 0.0015);
        const double ec = OrthographicOcclusion(*pile.view, pile.perception, tiny, pile.perception.segmentation.regions[tgt].plane, HypothesisConfig{});
        ++n; truth_cov += tc; est_cov += ec > 0.5;
        if (tc && ec < 0.5) { ++fn; if (fn < 15) {
          std::printf("  missed cover at %.4f %.4f by", xy.x(), xy.y());
          for (int j = 1; j < pile.truth.size(); ++j) if (pile.truth.objects[j].Top() > t.Top() + 1e-3 && pile.truth.objects[j].Geometry().Footprint().Contains(xy)) std::printf(" obj%d", j);
          for (auto& r : pile.perception.segmentation.regions) { const auto look = pile.view->LookAt(core::Vec3(xy.x(), xy.y(), r.HeightAt(xy))); std::printf(" [z %.3f seen %d]", r.top_z, (int)look.seen); }
          std::printf("\n"); } }
        if (!tc && ec > 0.5) ++fp;
      }
    std::printf("samples %d truth %d est %d missed %d extra %d\n", n, truth_cov, est_cov, fn, fp);
    for (size_t b = 0; b < pile.perception.boxes.size(); ++b) { const auto& L = pile.perception.boxes[b].largest_extent; std::printf("box %zu top %.3f largest %.4f %.4f yaw %.3f size %.4f %.4f\n", b, pile.perception.observation.boxes[b].top_z, L.center.x(), L.center.y(), L.yaw, 2*L.half_extent.x(), 2*L.half_extent.y()); }
  }
  for (size_t b = 0; b < pile.perception.boxes.size(); ++b) {
    const auto hyps = ExtentHypotheses(*pile.view, pile.perception, b, HypothesisConfig{});
    double mx = 0, my = 0;
    for (auto& h : hyps) { mx = std::max(mx, h.half_extent.x()); my = std::max(my, h.half_extent.y()); }
    std::map<int, int> by_label;
    for (int px = 0; px < pile.view->pixel_count(); ++px) if (pile.view->Valid(px) && pile.view->Color(px) == pile.perception.observation.boxes[b].color) by_label[pile.perception.segmentation.labels[px]]++;
    for (auto [l, c] : by_label) std::printf("  colour pixels label %d: %d\n", l, c);
    std::printf("box %zu: true edges %d outline %zu hyps %zu max size %.3f %.3f\n", b, pile.perception.boxes[b].true_edge_points, pile.perception.boxes[b].outline.size(), hyps.size(), 2*mx, 2*my);
  }
}
}
