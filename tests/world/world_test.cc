#include "clutterpick/world/world.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <gtest/gtest.h>

#include "clutterpick/core/scene.h"

namespace clutterpick::world {
namespace {

using core::Vec2;
using core::Vec3;

core::Box MakeBox(const std::string& id, Vec3 size, Vec3 pos, double yaw = 0.0) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = pos;
  box.yaw = yaw;
  return box;
}

core::Scene MakeScene(std::vector<core::Box> boxes) {
  core::Scene scene;
  scene.name = "test";
  scene.target = "t";
  scene.objects = std::move(boxes);
  core::ValidateSceneGeometry(scene, scene.name);
  return scene;
}

// A small box resting in the middle of a large flat target.
core::Scene SmallBoxOnLargeTarget() {
  return MakeScene({MakeBox("t", {0.20, 0.16, 0.03}, {0, 0, 0.015}),
                    MakeBox("s", {0.05, 0.05, 0.04}, {0, 0, 0.05})});
}

class LoneBoxSlideTest : public testing::TestWithParam<int> {};

TEST_P(LoneBoxSlideTest, MovesTheCommandedDistanceInTheCommandedDirection) {
  const int direction = GetParam();
  World world(MakeScene({MakeBox("t", {0.10, 0.08, 0.04}, {0, 0, 0.02}, 0.2)}));
  ASSERT_TRUE(world.Settle().stable);
  const Vec2 start = world.TrueState().objects[0].pos.head<2>();
  const ActionResult result = world.Slide({direction, 0.03, core::kNoSupport});
  ASSERT_TRUE(result.ok) << result.reason;
  EXPECT_FALSE(result.fault);
  const Vec2 moved = world.TrueState().objects[0].pos.head<2>() - start;
  const Vec2 u = core::SlideDirectionVector(direction);
  EXPECT_NEAR(moved.dot(u), 0.03, 0.005);
  EXPECT_LT(std::abs(moved.dot(Vec2(-u.y(), u.x()))), 0.005);
  EXPECT_NEAR(result.translation_m[0], 0.03, 0.005);
  EXPECT_EQ(result.moving_amount_m, 0.0);  // there are no other boxes to move
  EXPECT_FALSE(result.collapse);
}

INSTANTIATE_TEST_SUITE_P(AllSixteenDirections, LoneBoxSlideTest, testing::Range(0, 16));

TEST(WorldTest, SupportHoldsTheBoxOnTopWhileTheTargetSlidesOut) {
  // Slides along a face normal of the supported box, where the fingertip pushes straight back.
  for (int direction : {0, 4, 8, 12}) {
    World world(SmallBoxOnLargeTarget());
    ASSERT_TRUE(world.Settle().stable);
    const ActionResult result = world.Slide({direction, 0.03, 1});
    ASSERT_TRUE(result.ok) << result.reason;
    EXPECT_GE(result.translation_m[0], 0.025) << "direction " << direction;
    EXPECT_LT(result.translation_m[1], 0.005) << "direction " << direction;
    EXPECT_NEAR(result.moving_amount_m, result.translation_m[1], 1e-12);
    EXPECT_FALSE(result.collapse);
  }
}

TEST(WorldTest, SupportWeakensAsTheSlideTurnsAwayFromTheFaceNormal) {
  // A point contact with friction 1 resists drag within 45 degrees of its normal; at the cone's
  // edge it holds less than head-on, yet far more than no support at all.
  auto drag = [](int direction, int support) {
    World world(SmallBoxOnLargeTarget());
    world.Settle();
    return world.Slide({direction, 0.03, support}).translation_m[1];
  };
  const double head_on = drag(0, 1);
  const double oblique = drag(2, 1);
  const double unsupported = drag(2, core::kNoSupport);
  EXPECT_LT(head_on, oblique);
  EXPECT_LT(oblique, 0.5 * unsupported);
}

TEST(WorldTest, WithoutSupportFrictionDragsTheBoxOnTopAlong) {
  World world(SmallBoxOnLargeTarget());
  ASSERT_TRUE(world.Settle().stable);
  const ActionResult result = world.Slide({0, 0.03, core::kNoSupport});
  ASSERT_TRUE(result.ok) << result.reason;
  EXPECT_GE(result.translation_m[0], 0.025);
  EXPECT_GT(result.translation_m[1], 0.015);
}

TEST(WorldTest, ABoxWhoseSupportIsSlidAwayFallsAndIsACollapse) {
  World world(MakeScene({MakeBox("t", {0.12, 0.12, 0.03}, {0, 0, 0.015}),
                         MakeBox("b", {0.05, 0.05, 0.04}, {0, 0, 0.05})}));
  ASSERT_TRUE(world.Settle().stable);
  const double z_before = world.TrueState().objects[1].pos.z();
  const ActionResult result = world.Slide({0, 0.12, 1});
  ASSERT_TRUE(result.ok) << result.reason;
  EXPECT_TRUE(result.collapse);
  ASSERT_EQ(result.collapsed, std::vector<int>{1});
  EXPECT_LT(world.TrueState().objects[1].pos.z(), z_before - 0.02);  // it dropped to the table
}

TEST(WorldTest, AStablePileLeftAloneStaysPut) {
  World world(MakeScene({MakeBox("t", {0.12, 0.08, 0.03}, {0, 0, 0.015}),
                         MakeBox("n", {0.08, 0.08, 0.03}, {0.11, 0, 0.015}),
                         MakeBox("b", {0.10, 0.08, 0.03}, {0.065, 0, 0.045}, 0.1),
                         MakeBox("c", {0.06, 0.06, 0.03}, {0.06, 0.0, 0.075}, 0.5)}));
  ASSERT_TRUE(world.Settle().stable);
  const core::State before = world.TrueState();
  ASSERT_TRUE(world.Wait(5.0));
  const core::State after = world.TrueState();
  for (int i = 0; i < before.size(); ++i) {
    EXPECT_LT((after.objects[i].pos - before.objects[i].pos).norm(), 0.001) << world.ids()[i];
  }
}

// The distance box `id` moved and its tilt after `seconds` alone, from its pose in the scene.
std::pair<double, double> DriftAlone(const core::Scene& scene, const std::string& id,
                                     double seconds) {
  World world(scene);
  const auto index = std::find(world.ids().begin(), world.ids().end(), id) - world.ids().begin();
  const Vec3 start = world.TrueState().objects[index].pos;
  EXPECT_TRUE(world.Wait(seconds));
  return {(world.TrueState().objects[index].pos - start).norm(),
          world.Report(static_cast<int>(index)).tilt_deg};
}

TEST(TableTest, ALoneBoxThatMuJoCosBoxTableThrewStandsStill) {
  // A box alone near the table's corner, which a box geom as the table top threw 110 mm and
  // turned upside down (MuJoCo 2.2's box-box collider); on the table's plane it stays put.
  core::Scene scene =
      MakeScene({MakeBox("t", {0.1401, 0.0844, 0.0374}, {0.0463, -0.0352, 0.0187}, 3.2958),
                 MakeBox("d0", {0.069, 0.0916, 0.0284}, {-0.2109, 0.1241, 0.0142}, 2.2915)});
  scene.objects[0].mass = 0.118;
  scene.objects[0].friction = 0.525;
  scene.objects[1].mass = 0.286;
  scene.objects[1].friction = 0.412;
  World world(scene);
  const SettleReport settle = world.Settle();
  EXPECT_TRUE(settle.stable);
  EXPECT_LT(settle.max_shift_m, 0.001);
  for (const std::string id : {"t", "d0"}) {
    const auto [shift, tilt] = DriftAlone(scene, id, 5.0);
    EXPECT_LT(shift, 0.001) << id;
    EXPECT_LT(tilt, 1.0) << id;
  }
}

TEST(TableTest, ABoxPushedOverTheEdgeRestsUntilItsCentreIsPastItThenFallsOff) {
  World world(MakeScene({MakeBox("t", {0.10, 0.08, 0.04}, {0, 0, 0.02}),
                         MakeBox("n", {0.06, 0.06, 0.04}, {0.25, 0, 0.02})}));
  ASSERT_TRUE(world.Settle().stable);
  // 4 cm along +x: its centre 1 cm inside the edge at x = 0.30 m, 2 cm of it overhanging. Its
  // centre of mass is over the table, so it rests there, level.
  const ActionResult over = world.SlideAlong(0.0, 0.04, core::kNoSupport, 1);
  ASSERT_TRUE(over.ok) << over.reason;
  EXPECT_FALSE(over.collapse);
  const Vec3 resting = world.TrueState().objects[1].pos;
  EXPECT_GT(resting.x() + 0.03, 0.31);
  EXPECT_NEAR(resting.z(), 0.02, 0.001);
  ASSERT_TRUE(world.Wait(2.0));
  EXPECT_LT((world.TrueState().objects[1].pos - resting).norm(), 0.001);
  EXPECT_LT(world.Report(1).tilt_deg, 1.0);
  // 5 cm more takes its centre 4 cm past the edge: it falls towards the floor, 0.75 m below.
  const ActionResult off = world.SlideAlong(0.0, 0.05, core::kNoSupport, 1);
  ASSERT_TRUE(off.ok) << off.reason;
  EXPECT_FALSE(off.fault);
  EXPECT_TRUE(off.collapse);
  EXPECT_EQ(off.collapsed, std::vector<int>{1});
  EXPECT_LT(world.TrueState().objects[1].pos.z(), -0.5);
  EXPECT_LT(off.translation_m[0], 0.001);  // the target was not touched
}

TEST(WorldTest, ABoardAcrossTwoBoxesStaysOnTheOneBearingItWhenTheOtherIsSlidOut) {
  // A board wider than the jaws open both ways (0.20 x 0.17 m) on two 4 cm boxes 1 cm apart,
  // its centre 4 cm inside the neighbour "n" and its other end 5 cm over the target.
  core::Scene scene = MakeScene({MakeBox("t", {0.10, 0.10, 0.04}, {-0.06, 0, 0.02}),
                                 MakeBox("n", {0.10, 0.10, 0.04}, {0.05, 0, 0.02}),
                                 MakeBox("b", {0.20, 0.17, 0.03}, {0.04, 0, 0.055})});
  scene.objects[2].mass = 0.3;
  const auto [shift, tilt] = DriftAlone(scene, "b", 5.0);
  EXPECT_LT(shift, 0.001);
  EXPECT_LT(tilt, 1.0);

  World world(scene);
  ASSERT_TRUE(world.Settle().stable);
  const int board = 2;
  ASSERT_EQ(world.ids()[board], "b");
  const Vec3 board_before = world.TrueState().objects[board].pos;
  // Along -x, 7 cm: the target comes out from under the board, the supporter holding the board.
  const ActionResult result = world.Slide({8, 0.07, board});
  ASSERT_TRUE(result.ok) << result.reason;
  EXPECT_GT(result.translation_m[0], 0.05);
  EXPECT_FALSE(result.collapse);
  const core::State after = world.TrueState();
  EXPECT_LT((after.objects[board].pos - board_before).norm(), 0.005);
  EXPECT_LT(world.Report(board).tilt_deg, 2.0);
  EXPECT_NEAR(after.objects[board].pos.z(), board_before.z(), 0.002);  // still on "n"
  // The target is wholly out from under the board.
  EXPECT_LT(after.objects[0].pos.x() + 0.05, board_before.x() - 0.10);
}

TEST(WorldTest, GraspLiftsAnUnobstructedBoxOutOfTheWorkspace) {
  World world(MakeScene({MakeBox("t", {0.06, 0.10, 0.05}, {0, 0, 0.025}, 0.4),
                         MakeBox("n", {0.06, 0.06, 0.05}, {0.15, 0, 0.025})}));
  ASSERT_TRUE(world.Settle().stable);
  const ActionResult result = world.Execute(core::Grasp{});
  ASSERT_TRUE(result.ok) << result.reason;
  EXPECT_EQ(result.lifted_object, 0);
  EXPECT_TRUE(result.objects[0].lifted);
  EXPECT_FALSE(world.TrueState().objects[0].present);
  EXPECT_FALSE(result.collapse);
  EXPECT_LT(result.translation_m[1], 0.001);  // the neighbour was not touched
}

TEST(WorldTest, RemoveTakesABoxOffTheTargetWithoutDisturbingIt) {
  World world(SmallBoxOnLargeTarget());
  ASSERT_TRUE(world.Settle().stable);
  const ActionResult result = world.Execute(core::Remove{1});
  ASSERT_TRUE(result.ok) << result.reason;
  EXPECT_EQ(result.lifted_object, 1);
  EXPECT_LT(result.translation_m[0], 0.002);
}

TEST(WorldTest, GraspFailsAndLiftsNothingWhenNeighboursLeaveNoRoomForAFinger) {
  // Neighbours 5 mm away on both jaw sides: less than a 10 mm finger.
  World world(MakeScene({MakeBox("t", {0.06, 0.16, 0.05}, {0, 0, 0.025}),
                         MakeBox("l", {0.06, 0.16, 0.05}, {-0.065, 0, 0.025}),
                         MakeBox("r", {0.06, 0.16, 0.05}, {0.065, 0, 0.025})}));
  ASSERT_TRUE(world.Settle().stable);
  const ActionResult result = world.Execute(core::Grasp{});
  EXPECT_FALSE(result.ok);
  EXPECT_NE(result.reason.find("collided"), std::string::npos) << result.reason;
  EXPECT_EQ(result.lifted_object, -1);
  for (const ObjectReport& object : result.objects) EXPECT_FALSE(object.lifted);
  EXPECT_TRUE(world.TrueState().objects[0].present);
  EXPECT_LT(world.TrueState().objects[0].pos.z(), 0.03);
}

TEST(WorldTest, ASlideWithNoClearPressPointIsRejectedAndNothingMoves) {
  // A lid covers the whole target: the pusher has nowhere to come down.
  World world(MakeScene({MakeBox("t", {0.08, 0.08, 0.03}, {0, 0, 0.015}),
                         MakeBox("lid", {0.12, 0.12, 0.02}, {0, 0, 0.04})}));
  ASSERT_TRUE(world.Settle().stable);
  const core::State before = world.TrueState();
  const ActionResult result = world.Slide({0, 0.03, core::kNoSupport});
  EXPECT_FALSE(result.ok);
  EXPECT_NE(result.reason.find("no visible point"), std::string::npos) << result.reason;
  EXPECT_EQ(world.TrueState().objects[0].pos, before.objects[0].pos);
}

TEST(WorldTest, ASimulationFaultIsReportedNotACrash) {
  // MuJoCo warns when its constraint rows run out mid-simulation; the world must report that as
  // a fault and refuse to go on, not crash or carry on with a wrong state.
  WorldConfig config;
  config.max_constraint_rows = 8;
  World world(SmallBoxOnLargeTarget(), config);
  const SettleReport settle = world.Settle();
  const ActionResult result = world.Slide({0, 0.03, 1});
  ASSERT_TRUE(world.faulted());
  EXPECT_TRUE(settle.fault.has_value() || result.fault.has_value());
  EXPECT_FALSE(result.ok);
  // Once faulted, every further action is refused, not attempted.
  const ActionResult after = world.Execute(core::Grasp{});
  EXPECT_FALSE(after.ok);
  EXPECT_TRUE(after.fault.has_value());
}

TEST(WorldTest, AMuJoCoErrorIsAFaultAndTheProcessCarriesOn) {
  // A scratch stack of 1000 numbers holds MuJoCo's forward pass over this pile (the world
  // builds) but not a step's, so mj_step's mj_stackAlloc raises MuJoCo's error "Stack overflow".
  // It must come back as the world's fault, on whichever thread the world runs, and the next
  // world must work.
  auto faulting_world = [] {
    WorldConfig config;
    config.stack_mjtnums = 1000;
    World world(SmallBoxOnLargeTarget(), config);
    EXPECT_FALSE(world.faulted());
    const SettleReport settle = world.Settle();
    EXPECT_TRUE(world.faulted());
    ASSERT_TRUE(settle.fault.has_value());
    EXPECT_NE(settle.fault->find("MuJoCo error"), std::string::npos) << *settle.fault;
    EXPECT_NE(settle.fault->find("Stack overflow"), std::string::npos) << *settle.fault;
    EXPECT_FALSE(settle.stable);
    const ActionResult result = world.Slide({0, 0.03, 1});
    EXPECT_FALSE(result.ok);
    EXPECT_TRUE(result.fault.has_value());
  };
  faulting_world();
  std::thread(faulting_world).join();

  World next(SmallBoxOnLargeTarget());
  EXPECT_FALSE(next.faulted());
  EXPECT_TRUE(next.Settle().stable);
  const ActionResult slid = next.Slide({0, 0.03, 1});
  EXPECT_TRUE(slid.ok) << slid.reason;
  EXPECT_FALSE(slid.fault.has_value());
}

TEST(WorldTest, SameSceneSameOutcome) {
  auto run = [] {
    World world(SmallBoxOnLargeTarget());
    world.Settle();
    return world.Slide({3, 0.03, 1}).objects[1].pos;
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace clutterpick::world

namespace clutterpick::world {
namespace {

// MuJoCo recomputes what it derives from the restored state, which rounds differently in the
// last bits; nothing physical can differ by a nanometre.
TEST(CheckpointTest, ARestoredWorldGoesOnAsTheSavedOneDid) {
  World fresh(SmallBoxOnLargeTarget());
  fresh.Settle();
  const ActionResult expected = fresh.Slide({3, 0.03, 1});

  World world(SmallBoxOnLargeTarget());
  world.Settle();
  const WorldCheckpoint settled = world.Save();
  const core::State at_rest = world.TrueState();
  world.Slide({11, 0.03, core::kNoSupport});  // another slide first, then back to the start
  world.Restore(settled);
  EXPECT_EQ(world.TrueState().objects[1].pos, at_rest.objects[1].pos);  // the state itself
  const ActionResult slid = world.Slide({3, 0.03, 1});
  ASSERT_TRUE(slid.ok) << slid.reason;
  for (size_t i = 0; i < slid.objects.size(); ++i) {
    EXPECT_LT((slid.objects[i].pos - expected.objects[i].pos).norm(), 1e-9) << i;
    EXPECT_NEAR(slid.objects[i].yaw, expected.objects[i].yaw, 1e-9) << i;
  }
  EXPECT_EQ(slid.sim_time_s, expected.sim_time_s);
}

TEST(SettleTest, APileAtRestIsDoneOnceItHasStayedStillForTheQuietTime) {
  const core::Scene scene = MakeScene({MakeBox("t", {0.10, 0.08, 0.04}, {0, 0, 0.02})});
  World world(scene);
  const SettleReport report = world.Settle();
  EXPECT_TRUE(report.stable);
  const WorldConfig& config = world.config();
  EXPECT_LE(world.sim_time_s(), config.scene_settle_min_s + config.settle_quiet_s + 0.01);
  // The fixed-phase world waits its 0.3 s whatever the pile does.
  World fixed(scene, FixedPhaseWorld());
  EXPECT_TRUE(fixed.Settle().stable);
  EXPECT_GE(fixed.sim_time_s(), 0.3);
}

TEST(SettleTest, ABoxDroppedOntoTheTableIsNotAtRestUntilItHasLanded) {
  // 5 cm above the table: it lands after sqrt(2 h / g) = 0.10 s, and then comes to rest.
  World world(MakeScene({MakeBox("t", {0.10, 0.08, 0.04}, {0, 0, 0.07})}));
  const SettleReport report = world.Settle();
  EXPECT_TRUE(report.settled);
  EXPECT_GE(world.sim_time_s(), std::sqrt(2 * 0.05 / 9.81));
  EXPECT_NEAR(world.TrueState().objects[0].pos.z(), 0.02, 0.0005);
  const Vec3 rest = world.TrueState().objects[0].pos;
  ASSERT_TRUE(world.Wait(1.0));
  EXPECT_LT((world.TrueState().objects[0].pos - rest).norm(), 1e-4);
}

TEST(SlideTest, ASlideEndsOnceThePileHasComeToRest) {
  const core::Scene scene = MakeScene({MakeBox("t", {0.10, 0.08, 0.04}, {0, 0, 0.02}, 0.2)});
  World world(scene);
  ASSERT_TRUE(world.Settle().stable);
  const Vec3 start = world.TrueState().objects[0].pos;
  const ActionResult result = world.Slide({0, 0.03, core::kNoSupport});
  ASSERT_TRUE(result.ok) << result.reason;
  const Vec3 end = world.TrueState().objects[0].pos;
  EXPECT_NEAR((end - start).x(), 0.03, 0.0005);
  // At rest when the slide ends: a second of waiting does not move it.
  ASSERT_TRUE(world.Wait(1.0));
  EXPECT_LT((world.TrueState().objects[0].pos - end).norm(), 1e-4);
  // ... and sooner than with the fixed phase times: 0.6 s of sliding and at least 0.3 s more.
  World fixed(scene, FixedPhaseWorld());
  fixed.Settle();
  const ActionResult fixed_result = fixed.Slide({0, 0.03, core::kNoSupport});
  EXPECT_LT(result.sim_time_s, fixed_result.sim_time_s - 0.3);
  EXPECT_GE(result.sim_time_s, 0.6);
}

// The scenes of the tests above, slid with and without the fixed phase times: every box ends
// where it did, within the slide's tracking tolerance (docs/decisions.md, "Servo tracking").
TEST(FixedPhaseTest, TheWorldsScenesEndAsInTheFixedPhaseWorld) {
  const core::Scene lone = MakeScene({MakeBox("t", {0.10, 0.08, 0.04}, {0, 0, 0.02}, 0.2)});
  core::Scene board = MakeScene({MakeBox("t", {0.10, 0.10, 0.04}, {-0.06, 0, 0.02}),
                                 MakeBox("n", {0.10, 0.10, 0.04}, {0.05, 0, 0.02}),
                                 MakeBox("b", {0.20, 0.17, 0.03}, {0.04, 0, 0.055})});
  board.objects[2].mass = 0.3;
  const std::vector<std::pair<core::Scene, core::Slide>> cases = {
      {lone, {0, 0.03, core::kNoSupport}},
      {lone, {5, 0.03, core::kNoSupport}},
      {lone, {11, 0.03, core::kNoSupport}},
      {SmallBoxOnLargeTarget(), {0, 0.03, 1}},
      {SmallBoxOnLargeTarget(), {4, 0.03, 1}},
      {SmallBoxOnLargeTarget(), {2, 0.03, 1}},
      {SmallBoxOnLargeTarget(), {0, 0.03, core::kNoSupport}},
      {board, {8, 0.07, 2}},
  };
  for (const auto& [scene, slide] : cases) {
    World fast(scene);
    World fixed(scene, FixedPhaseWorld());
    fast.Settle();
    fixed.Settle();
    const ActionResult a = fast.Slide(slide);
    const ActionResult b = fixed.Slide(slide);
    ASSERT_EQ(a.ok, b.ok);
    for (size_t i = 0; i < a.objects.size(); ++i) {
      EXPECT_LT((a.objects[i].pos - b.objects[i].pos).norm(), 0.0005)
          << "box " << i << ", direction " << slide.direction << ", support " << slide.support;
    }
  }
}

}  // namespace
}  // namespace clutterpick::world
