#include "clutterpick/perception/graspability.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "clutterpick/perception/perception.h"
#include "clutterpick/scenario/scene_generator.h"
#include "pile_fixture.h"

namespace clutterpick::perception {
namespace {

using core::Vec2;
using testing::ObservedPile;
using testing::ObservePile;

core::Box MakeBox(const std::string& id, core::Vec3 size, core::Vec2 xy, double yaw = 0.0,
                  double z_bottom = 0.0) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = {xy.x(), xy.y(), z_bottom + 0.5 * size.z()};
  box.yaw = yaw;
  return box;
}

core::Scene MakeScene(std::vector<core::Box> boxes) {
  core::Scene scene;
  scene.name = "grasp";
  scene.target = "t";
  scene.objects = std::move(boxes);
  return scene;
}

struct Judged {
  GraspEvaluation on_image;
  GraspEvaluation on_state;
};

Judged Judge(const ObservedPile& pile) {
  Judged judged;
  GraspabilityEvaluator evaluator(pile.world->config().cell);
  const int target = pile.perception.observation.target;
  if (target >= 0) {
    judged.on_image = EvaluateGraspabilityOnImage(evaluator, *pile.view, pile.perception, target);
  }
  judged.on_state = evaluator.EvaluateOnState(pile.truth, 0);
  return judged;
}

TEST(GraspabilityTest, AnIsolatedBoxIsGraspableAndTheImagesGraspLiftsIt) {
  for (double yaw : {0.0, 0.4, 1.2}) {
    const ObservedPile pile =
        ObservePile(MakeScene({MakeBox("t", {0.10, 0.06, 0.04}, {0.05, 0.02}, yaw),
                               MakeBox("far", {0.06, 0.06, 0.05}, {-0.18, -0.12})}),
                    3);
    const Judged j = Judge(pile);
    SCOPED_TRACE(yaw);
    EXPECT_GT(j.on_image.score, 0.9);
    EXPECT_TRUE(j.on_image.graspable);
    EXPECT_LT(j.on_image.occlusion, 0.01);
    EXPECT_GT(j.on_state.score, 0.9);
    EXPECT_TRUE(j.on_state.graspable);
    // The pose found on the image, carried out in the simulator, lifts the box.
    ASSERT_TRUE(j.on_image.pose.has_value());
    EXPECT_LE(j.on_image.pose->opening_m, 0.14);
    // The jaw closes across one of the box's sides, at most 10 degrees off square to it.
    const double off = std::remainder(j.on_image.pose->closing_yaw - yaw, 0.5 * std::numbers::pi);
    EXPECT_LE(std::abs(off), 10.0 * std::numbers::pi / 180.0 + 0.02);
    const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
    EXPECT_TRUE(result.ok) << result.reason;
    EXPECT_EQ(result.lifted_object, 0);
  }
}

TEST(GraspabilityTest, AThinBoxOnTheTableIsGraspableOnTheImage) {
  // 2.2 cm tall: the pads go 1.76 cm down (0.8 of the height), 4.4 mm above the table, which is
  // within the table's depth noise band; the image must not read that noise as obstacles.
  for (double height : {0.015, 0.022}) {
    const ObservedPile pile =
        ObservePile(MakeScene({MakeBox("t", {0.10, 0.08, height}, {0.02, 0.0}, 0.3)}), 7);
    const Judged j = Judge(pile);
    SCOPED_TRACE(height);
    EXPECT_GT(j.on_image.score, 0.9);
    EXPECT_TRUE(j.on_image.graspable);
    ASSERT_TRUE(j.on_image.pose.has_value());
    const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
    EXPECT_TRUE(result.ok) << result.reason;
    EXPECT_EQ(result.lifted_object, 0);
  }
}

TEST(GraspabilityTest, ABoxThatOnlyJustFitsTheGripperIsGraspedAcrossItsOwnSide) {
  // 12.4 x 13.0 cm, turned 7 degrees: across its 12.4 cm side it leaves 8 mm a side in the
  // 14 cm opening. At the nearest fixed closing directions (0 and 15 degrees from the x axis),
  // the box is 12.4 cos 7 + 13.0 sin 7 = 13.9 cm and 12.4 cos 8 + 13.0 sin 8 = 14.1 cm wide:
  // no room for the fingers. Only the box's own axes fit it.
  const double yaw = 7.0 * std::numbers::pi / 180.0;
  const ObservedPile pile =
      ObservePile(MakeScene({MakeBox("t", {0.124, 0.130, 0.04}, {0.0, 0.0}, yaw)}), 8);
  const Judged j = Judge(pile);
  ASSERT_TRUE(j.on_image.pose.has_value());
  ASSERT_TRUE(j.on_state.pose.has_value());
  EXPECT_GT(j.on_image.score, 0.0);
  EXPECT_GT(j.on_state.score, 0.0);
  // The jaw closes across the 12.4 cm side (the box's x axis, modulo pi), fully open.
  for (const cell::GraspPose& pose : {*j.on_image.pose, *j.on_state.pose}) {
    const double apart = std::remainder(pose.closing_yaw - yaw, std::numbers::pi);
    EXPECT_LT(std::abs(apart), 0.03);
    EXPECT_NEAR(pose.opening_m, 0.14, 1e-9);
  }
  const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
  EXPECT_TRUE(result.ok) << result.reason;
  EXPECT_EQ(result.lifted_object, 0);
}

TEST(GraspabilityTest, TheFingerMarginIsForNeighboursNotForTheBoxItself) {
  // A lone box 13.4 cm across (15 cm the other way, too wide for the jaw): fully open, the
  // fingers have 3 mm a side. Grown by the 3 mm finger margin against the box's own edges, they
  // would touch it and it would never be graspable; the world's gripper lifts it.
  const core::Vec3 size{0.134, 0.15, 0.04};
  {
    const ObservedPile pile = ObservePile(MakeScene({MakeBox("t", size, {0.0, 0.0}, 0.2)}), 5);
    const Judged j = Judge(pile);
    ASSERT_TRUE(j.on_image.pose.has_value());
    EXPECT_GT(j.on_image.score, 0.0);
    EXPECT_NEAR(j.on_image.pose->opening_m, 0.14, 1e-9);
    const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
    EXPECT_TRUE(result.ok) << result.reason;
    EXPECT_EQ(result.lifted_object, 0);
  }
  {
    // A neighbour 1.2 cm beyond one 15 cm side. Shifted as far from it as the box's far edge
    // allows (3 mm), the 1 cm finger keeps 2 mm to the neighbour: less than the margin that a
    // neighbour's edge, placed by the image to a pixel or two, keeps.
    const ObservedPile pile = ObservePile(
        MakeScene({MakeBox("t", size, {0.0, 0.0}), MakeBox("n", {0.06, 0.15, 0.04}, {0.109, 0.0})}),
        5);
    const Judged j = Judge(pile);
    EXPECT_FALSE(j.on_image.pose.has_value()) << "score " << j.on_image.score;
  }
}

TEST(GraspabilityTest, ABoxAMillimetreOrTwoNarrowerThanTheOpenJawIsGraspedAndLifted) {
  // A lone 5 cm tall box 13.7 cm across (16 cm the other way): the open jaw (14 cm) has 1.5 mm
  // a side. The camera cannot see the table just beyond the box's far edges at the pads' level
  // (its top hides a band of 2 to 3 mm there), and at the planner's 4 mm cells the gap is under
  // a cell; the fingers are tested against the box's top exactly, so both find the grasp, and
  // the world's gripper lifts the box with the image's pose.
  const core::Vec3 size{0.137, 0.16, 0.05};
  const ObservedPile pile = ObservePile(MakeScene({MakeBox("t", size, {0.06, -0.03}, 1.4)}), 11);
  const Judged j = Judge(pile);
  ASSERT_TRUE(j.on_image.pose.has_value());
  ASSERT_TRUE(j.on_state.pose.has_value());
  EXPECT_GT(j.on_image.score, 0.0);
  EXPECT_GT(j.on_state.score, 0.0);
  const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
  EXPECT_TRUE(result.ok) << result.reason;
  EXPECT_EQ(result.lifted_object, 0);

  // On a state the fit is exact: 13.9 cm fits the 14 cm jaw, 14.05 cm does not.
  GraspabilityEvaluator evaluator{cell::CellConfig{}};
  for (const double width : {0.139, 0.1405}) {
    core::State state;
    core::ObjectState box;
    box.size = {width, 0.16, 0.05};
    box.pos = {0.0013, -0.0021, 0.025};  // off the map's cell grid
    box.yaw = 0.3;
    state.objects.push_back(box);
    const GraspEvaluation on_state = evaluator.EvaluateOnState(state, 0);
    SCOPED_TRACE(width);
    EXPECT_EQ(on_state.score > 0.0, width < 0.14);
  }
}

// The scene without every box that lies over the target, or over a box taken away.
core::Scene WithoutWhatCoversTheTarget(core::Scene scene) {
  std::vector<core::Box> taken{scene.objects[scene.TargetIndex()]};
  std::vector<core::Box> kept;
  bool changed = true;
  while (changed) {
    changed = false;
    kept.clear();
    for (const core::Box& box : scene.objects) {
      bool over = false;
      for (const core::Box& below : taken) {
        over |=
            box.id != below.id && box.pos.z() > below.pos.z() &&
            core::RectOverlapArea(box.Geometry().Footprint(), below.Geometry().Footprint()) > 0.0;
      }
      if (over && box.id != scene.target) {
        taken.push_back(box);
        changed = true;
      } else {
        kept.push_back(box);
      }
    }
    scene.objects = kept;
  }
  return scene;
}

TEST(GraspabilityTest, UncoveredTargetsOfRandomPilesGetAGraspThatLiftsThem) {
  // Random piles with everything over the target taken away: the image's grasp, carried out by
  // the simulator's gripper, is the truth. The sanitizer build checks fewer piles.
  const char* count_env = std::getenv("CLUTTERPICK_RANDOM_PILES");
  const int count = count_env ? std::atoi(count_env) : 40;
  int uncovered = 0, posed = 0, lifted = 0;
  for (int i = 0; i < count; ++i) {
    core::Rng rng(2000 + i);
    const core::Scene scene = WithoutWhatCoversTheTarget(
        scenario::RandomPile(scenario::PileConfig{}, rng, fmt::format("pile{:02d}", i)));
    const ObservedPile pile = ObservePile(scene, 9);
    if (core::OcclusionRatio(pile.truth, 0) >= 0.1) continue;  // a box slid onto it
    ++uncovered;
    const Judged j = Judge(pile);
    // A box whose narrower side leaves the open fingers 1 cm a side, resting on the table with
    // nothing within 3 cm of it, is graspable outright.
    const core::ObjectState& target = pile.truth.target();
    const bool roomy =
        std::min(target.size.x(), target.size.y()) <= 0.12 &&
        target.pos.z() - 0.5 * target.size.z() < 0.002 && [&] {
          core::OrientedRect around = target.Geometry().Footprint();
          around.half_extent += Vec2::Constant(0.03);
          for (int k = 1; k < pile.truth.size(); ++k) {
            if (core::RectOverlapArea(pile.truth.objects[k].Geometry().Footprint(), around) > 0.0) {
              return false;
            }
          }
          return true;
        }();
    if (roomy) {
      EXPECT_TRUE(j.on_image.graspable) << pile.name << " score " << j.on_image.score;
    }
    if (!j.on_image.pose) {
      std::printf("no pose %s\n", pile.name.c_str());
      continue;
    }
    ++posed;
    const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
    if (result.ok && result.lifted_object == 0) ++lifted;
  }
  std::printf("%d piles: %d uncovered targets, %d with a grasp on the image, %d lifted\n", count,
              uncovered, posed, lifted);
  ASSERT_GT(uncovered, count / 2);
  EXPECT_GE(posed, 0.9 * uncovered) << posed << " of " << uncovered << " uncovered targets";
  EXPECT_GE(lifted, 0.95 * posed) << lifted << " of " << posed << " grasps";
}

TEST(GraspabilityTest, NeighboursCloserThanAFingerOnBothSidesMakeABoxUngraspable) {
  // A box too long for the gripper's opening along x, with neighbours 5 mm away (less than the
  // 10 mm finger) along both long sides: no closing direction leaves room for the fingers.
  const double gap = 0.005;
  const core::Vec3 size{0.16, 0.05, 0.04};
  const ObservedPile pile = ObservePile(
      MakeScene({MakeBox("t", size, {0.0, 0.0}), MakeBox("left", size, {0.0, 0.05 + gap}),
                 MakeBox("right", size, {0.0, -0.05 - gap})}),
      4);
  const Judged j = Judge(pile);
  EXPECT_LT(j.on_image.score, 0.5);
  EXPECT_FALSE(j.on_image.graspable);
  EXPECT_LT(j.on_state.score, 0.5);
  EXPECT_FALSE(j.on_state.graspable);
  // The same box with its neighbours 4 cm away is graspable across its width.
  const ObservedPile open =
      ObservePile(MakeScene({MakeBox("t", size, {0.0, 0.0}), MakeBox("left", size, {0.0, 0.09}),
                             MakeBox("right", size, {0.0, -0.09})}),
                  4);
  const Judged k = Judge(open);
  EXPECT_TRUE(k.on_image.graspable);
  EXPECT_TRUE(k.on_state.graspable);
  // And the simulator agrees on both: the tight grasp collides, the open one lifts.
  EXPECT_FALSE(pile.world->Execute(core::Grasp{}).ok);
  ASSERT_TRUE(k.on_image.pose.has_value());
  EXPECT_TRUE(open.world->Execute(core::Grasp{}, k.on_image.pose).ok);
}

TEST(GraspabilityTest, AMostlyCoveredBoxIsNotGraspable) {
  // A lid over 75% of the target: its occlusion ratio is far above 0.1.
  const ObservedPile pile =
      ObservePile(MakeScene({MakeBox("t", {0.12, 0.08, 0.03}, {0.0, 0.0}),
                             MakeBox("lid", {0.10, 0.10, 0.03}, {-0.015, 0.0}, 0.0, 0.03)}),
                  5);
  const Judged j = Judge(pile);
  EXPECT_NEAR(j.on_state.occlusion, 0.75, 0.05);
  EXPECT_GT(j.on_image.occlusion, 0.5);
  EXPECT_FALSE(j.on_image.graspable);
  EXPECT_FALSE(j.on_state.graspable);
}

TEST(GraspabilityTest, ScoresStayInTheUnitInterval) {
  const ObservedPile pile = ObservePile(MakeScene({MakeBox("t", {0.08, 0.08, 0.03}, {0.02, -0.01}),
                                                   MakeBox("n", {0.06, 0.10, 0.05}, {0.095, 0.0})}),
                                        6);
  GraspabilityEvaluator evaluator{cell::CellConfig{}};
  for (int i = 0; i < pile.truth.size(); ++i) {
    const GraspEvaluation e = evaluator.EvaluateOnState(pile.truth, i);
    EXPECT_GE(e.score, 0.0);
    EXPECT_LE(e.score, 1.0);
  }
}

TEST(GraspabilityTest, ThePlannersSearchOnAStateIsTheWholeMapsSearch) {
  // The state's search fills only the columns of the rotated map that its masks and the box can
  // reach, from sampling tables it keeps across calls; the general search, given the same cells
  // by a classifier, fills every column from a fresh evaluator's tables. Every box of random
  // piles, one warm evaluator for all of them: the same score and the same grasp, exactly.
  // Besides the piles, a box with neighbours standing about as far off as the open fingers
  // reach, where the outer columns decide.
  GraspabilityEvaluator warm{cell::CellConfig{}};
  const double cell_m = warm.config().state_cell_m;
  int compared = 0, posed = 0;
  for (int i = 0; i < 112; ++i) {
    core::Rng rng(3000 + i);
    core::State state;
    if (i < 12) {
      state = core::StateFromScene(
          scenario::RandomPile(scenario::PileConfig{}, rng, fmt::format("pile{:02d}", i)));
    } else {
      const core::Vec3 size(rng.Uniform(0.04, 0.12), rng.Uniform(0.04, 0.12), 0.04);
      state.objects.push_back({core::Vec3(0, 0, 0.02), rng.Uniform(-1.5, 1.5), size, true});
      for (int k = 0, others = 1 + rng.UniformInt(3); k < others; ++k) {
        const double reach = rng.Uniform(0.05, 0.15), angle = rng.Uniform(-3.2, 3.2);
        const double h = rng.Uniform(0.02, 0.08);
        state.objects.push_back(
            {core::Vec3(reach * std::cos(angle), reach * std::sin(angle), 0.5 * h),
             rng.Uniform(-1.5, 1.5),
             core::Vec3(rng.Uniform(0.02, 0.08), rng.Uniform(0.02, 0.08), h), true});
      }
    }
    for (int object = 0; object < state.size(); ++object) {
      const core::ObjectState& box = state.objects[object];
      const double level = box.Top() - cell::PadDepth(warm.gripper(), box.size.z());
      auto classify = [&](const Vec2& point) {
        // The highest box over the point, as the state's height map paints them.
        int top = -1;
        float height = -1.0f;
        for (int k = 0; k < state.size(); ++k) {
          const core::ObjectState& other = state.objects[k];
          const float other_top = static_cast<float>(other.Top());
          if (core::RectFrame(other.Geometry().Footprint()).Contains(point) &&
              (top < 0 || other.Top() > state.objects[top].Top())) {
            top = k;
            height = other_top;
          }
        }
        uint8_t bits = 0;
        if (top == object) bits |= kCellObject;
        if (top >= 0 && top != object && height > level) bits |= kCellCollision;
        return bits;
      };
      const core::OrientedRect footprint = box.Geometry().Footprint();
      GraspabilityEvaluator fresh{cell::CellConfig{}};
      const GraspEvaluation whole = fresh.Evaluate(classify, footprint, footprint.center,
                                                   footprint.half_extent.norm(), cell_m, box.yaw);
      const GraspEvaluation on_state = warm.EvaluateOnState(state, object);
      ++compared;
      EXPECT_EQ(on_state.score, whole.score) << "pile " << i << " box " << object;
      ASSERT_EQ(on_state.pose.has_value(), whole.pose.has_value());
      if (!whole.pose) continue;
      ++posed;
      EXPECT_EQ(on_state.pose->center, whole.pose->center);
      EXPECT_EQ(on_state.pose->closing_yaw, whole.pose->closing_yaw);
      EXPECT_EQ(on_state.pose->opening_m, whole.pose->opening_m);
    }
  }
  EXPECT_GT(posed, compared / 4) << posed << " of " << compared << " boxes have a grasp";
}

}  // namespace
}  // namespace clutterpick::perception
