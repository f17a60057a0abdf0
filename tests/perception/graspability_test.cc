#include "clutterpick/perception/graspability.h"

#include <gtest/gtest.h>

#include "clutterpick/perception/perception.h"
#include "pile_fixture.h"

namespace clutterpick::perception {
namespace {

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
  GraspabilityEvaluator evaluator;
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
    const world::ActionResult result = pile.world->Execute(core::Grasp{}, j.on_image.pose);
    EXPECT_TRUE(result.ok) << result.reason;
    EXPECT_EQ(result.lifted_object, 0);
  }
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
  GraspabilityEvaluator evaluator;
  for (int i = 0; i < pile.truth.size(); ++i) {
    const GraspEvaluation e = evaluator.EvaluateOnState(pile.truth, i);
    EXPECT_GE(e.score, 0.0);
    EXPECT_LE(e.score, 1.0);
  }
}

}  // namespace
}  // namespace clutterpick::perception
