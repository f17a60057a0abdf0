// The clutter POMDP and its planners, against decisions whose right answer is known by
// construction, and the closed loop against the world.
#include <algorithm>
#include <array>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/eval/report.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/planner/planner.h"
#include "clutterpick/world/world.h"

namespace clutterpick::planner {
namespace {

namespace fs = std::filesystem;

const cell::SupportTolerances kSupport = ClutterConfig{}.cell.support;

core::ObjectState Box(double x, double y, double z, double sx, double sy, double sz) {
  core::ObjectState o;
  o.pos = core::Vec3(x, y, z);
  o.size = core::Vec3(sx, sy, sz);
  return o;
}

// A box of a scene file, by id, full edge lengths and centre.
core::Box SceneBox(const std::string& id, const core::Vec3& size, const core::Vec3& pos) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = pos;
  return box;
}

// A model whose outcome is known: the target moves by the commanded vector; when nothing is
// held, every other box drops 5 cm (a collapse), when a box is held nothing else moves.
class CollapseUnlessHeld final : public model::TransitionModel {
 public:
  std::string name() const override { return "collapse-unless-held"; }
  void PredictSlotsInto(const std::vector<core::State>& slots,
                        const std::vector<model::SlideAction>& actions, core::Rng*,
                        model::Workspace&, std::vector<core::State>* out) const override {
    *out = slots;
    for (size_t i = 0; i < slots.size(); ++i) {
      core::State& s = (*out)[i];
      s.objects[0].pos.x() += actions[i].distance_m * std::cos(actions[i].angle_rad);
      s.objects[0].pos.y() += actions[i].distance_m * std::sin(actions[i].angle_rad);
      if (actions[i].supported) continue;
      for (size_t k = 1; k < s.objects.size(); ++k) {
        if (s.objects[k].present) s.objects[k].pos.z() -= 0.05;
      }
    }
  }
};

TEST(ActionSpaceTest, ARepeatedOrNonPositiveLengthIsRefused) {
  EXPECT_THROW(ActionSpace(3, {0.03, 0.06, 0.03}), core::InputError);
  EXPECT_THROW(ActionSpace(3, {0.03, 0.0}), core::InputError);
  EXPECT_THROW(ActionSpace(3, {}), core::InputError);
  EXPECT_EQ(ActionSpace(3, {0.03, 0.06, 0.09}).size(), 16 * 3 * 3 + 3 + 1);
}

TEST(ActionSpaceTest, EveryIndexDecodesAndEncodesBackInItsOwnBlock) {
  const ActionSpace space(4);
  EXPECT_EQ(space.size(), 17 * 4 + 1);
  for (int a = 0; a < space.size(); ++a) {
    const core::Action action = space.Decode(a);
    EXPECT_EQ(space.Encode(action), a) << a;
    if (a < 64) {
      const auto& slide = std::get<core::Slide>(action);
      EXPECT_EQ(slide.direction, a % 16);
      EXPECT_EQ(slide.support, a < 16 ? core::kNoSupport : a / 16);
    } else if (a < 68) {
      EXPECT_EQ(std::get<core::Remove>(action).object, a - 64);
    } else {
      EXPECT_TRUE(std::holds_alternative<core::Grasp>(action));
    }
  }
}

TEST(PlannerTest, ATargetGraspableAtOnceIsGraspedAtOnce) {
  // A lone box of 12 x 8 cm: the gripper closes across it, nothing in the way.
  const core::State alone{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04)}};
  const model::StaticModel model;
  const Decision decision = PlanWithPomcp({alone}, model, ClutterConfig{}, 300, 1);
  EXPECT_TRUE(std::holds_alternative<core::Grasp>(decision.action));
  EXPECT_GT(decision.value, 9.0);  // +10, nothing before it
}

TEST(PlannerTest, AnUncoveredTargetThatOnlyJustFitsTheGripperIsGraspedNotSlidAround) {
  // A lone 13.6 x 13.8 cm box: across its narrower side the open fingers have 2 mm a side, so
  // its graspability stays below the 0.5 threshold (few jaw positions fit), yet a grasp is the
  // only action that can ever succeed. Graded, its success rises from 0 at a score of 0.1 to 1
  // at 0.3 (where the world's gripper lifts such boxes), and this one is above the ramp; under
  // the paper's hard rule the grasp is a sure failure and the search slides instead.
  const core::State alone{{Box(0.0, 0.0, 0.02, 0.136, 0.138, 0.04)}};
  const model::StaticModel model;
  const ClutterConfig graded;
  const ClutterProblem problem({alone}, model, graded);
  const double success = problem.GraspSuccess(alone);
  EXPECT_EQ(success, 1.0);
  EXPECT_FALSE(problem.Graspable(alone, 0));
  // Within the ramp, the success is where the score lies along it.
  const double score = perception::GraspabilityEvaluator(graded.graspability)
                           .EvaluateOnState(alone, 0, /*decide_only=*/true)
                           .score;
  ClutterConfig ramp = graded;
  ramp.graded_from_score = score - 0.1;
  ramp.graded_sure_score = score + 0.3;
  EXPECT_NEAR(ClutterProblem({alone}, model, ramp).GraspSuccess(alone), 0.25, 1e-9);
  const Decision decision = PlanWithPomcp({alone}, model, graded, 300, 1);
  EXPECT_TRUE(std::holds_alternative<core::Grasp>(decision.action));
  // The expected reward, 10 p - 10 (1 - p), nothing before it.
  EXPECT_NEAR(decision.value, 20.0 * success - 10.0, 1e-6);

  ClutterConfig hard;
  hard.graded_grasp = false;
  EXPECT_EQ(ClutterProblem({alone}, model, hard).GraspSuccess(alone), 0.0);
  const Decision paper = PlanWithPomcp({alone}, model, hard, 300, 1);
  EXPECT_FALSE(std::holds_alternative<core::Grasp>(paper.action));
}

TEST(PlannerTest, TheKeptGraspEvaluationIsTheOneOfTheStateAskedAbout) {
  // The problem keeps its last grasp evaluation; asking about another state, or another box,
  // must evaluate that one. A lone 12 x 8 cm box is graspable; a box over it, not; the box on
  // top, alone in its own top, is.
  const core::State alone{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04)}};
  core::State covered = alone;
  covered.objects.push_back(Box(0.0, 0.0, 0.06, 0.10, 0.10, 0.04));
  const model::StaticModel model;
  const ClutterProblem problem({alone}, model, ClutterConfig{});
  EXPECT_TRUE(problem.Graspable(alone, 0));
  EXPECT_EQ(problem.GraspSuccess(alone), 1.0);
  EXPECT_FALSE(problem.Graspable(covered, 0));
  EXPECT_EQ(problem.GraspSuccess(covered), 0.0);
  EXPECT_TRUE(problem.Graspable(covered, 1));
  EXPECT_FALSE(problem.Graspable(covered, 0));
  core::State moved = covered;
  moved.objects[1].pos.x() += 0.2;  // off the target: uncovered again
  EXPECT_TRUE(problem.Graspable(moved, 0));
  EXPECT_FALSE(problem.Graspable(covered, 0));
}

TEST(PlannerTest, WhereOnlyASupportedSlideAvoidsCollapseThePlannerHoldsTheBox) {
  // A board too wide for the gripper either way (20 x 20 cm) lies over half of the target: it
  // cannot be removed, the target cannot be grasped under it, and (by the model) sliding the
  // target without holding the board topples it.
  const core::State pile{
      {Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(0.0, 0.10, 0.055, 0.20, 0.20, 0.03)}};
  ASSERT_NEAR(core::OcclusionRatio(pile), 0.5, 1e-6);
  const CollapseUnlessHeld model;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const Decision decision = PlanWithPomcp({pile}, model, ClutterConfig{}, 1000, seed);
    const auto* slide = std::get_if<core::Slide>(&decision.action);
    ASSERT_NE(slide, nullptr) << "seed " << seed;
    EXPECT_EQ(slide->support, 1) << "seed " << seed;
  }
  // The same pile for the single-arm planner, which may not hold anything: it does not slide.
  const Decision single = PlanWithPomcp({pile}, model, ConfigFor(Method::kSingleArm, {}), 1000, 1);
  EXPECT_FALSE(std::holds_alternative<core::Slide>(single.action));
}

// Removing `box` from `pile` ends the planner's simulation with the collapse penalty.
void ExpectRemoveCollapses(const core::State& pile, int box) {
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{});
  core::Rng rng(1);
  core::State state = pile;
  const pomdp::StepResult result =
      problem.Step(state, problem.actions().Encode(core::Remove{box}), rng);
  EXPECT_TRUE(result.terminal);
  EXPECT_EQ(result.reward, -ClutterConfig{}.collapse_penalty);
}

TEST(PlannerTest, ASlideThatLeavesABoxBeyondItsTippingLineIsACollapse) {
  // Box 1 (6 x 6 cm) rests on the target (12 x 8 cm, x in [-0.06, 0.06]) centred at x = 0.035.
  // The static model keeps it where it is whatever the target does. Slid 3 cm towards -x, the
  // target's edge passes under it to x = 0.03, 5 mm short of its centre: physics tips it, though
  // no box was predicted to drop. Slid towards +x, the box's centre stays 4 cm inside.
  const core::State pile{
      {Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(0.035, 0.0, 0.06, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{});
  core::Rng rng(1);
  core::State away = pile;
  const pomdp::StepResult tipped =
      problem.Step(away, problem.actions().Encode(core::Slide{8, 0.03, core::kNoSupport}), rng);
  EXPECT_TRUE(tipped.terminal);
  EXPECT_LE(tipped.reward, -ClutterConfig{}.collapse_penalty);
  core::State along = pile;
  const pomdp::StepResult kept =
      problem.Step(along, problem.actions().Encode(core::Slide{0, 0.03, core::kNoSupport}), rng);
  EXPECT_FALSE(kept.terminal);
  EXPECT_GT(kept.reward, -ClutterConfig{}.collapse_penalty);
}

TEST(PlannerTest, ASlideThatLeavesABoxOnItsTippingLineIsACollapse) {
  // Box 1 (6 x 6 cm) rests across the target (12 x 8 cm, x in [-0.06, 0.06]) and a neighbour
  // (x in [0.06, 0.14]), its centre 2 mm inside the neighbour. Slid 6 cm towards -x, the target
  // leaves it on the neighbour alone, 2 mm from its edge, where it stood 3 cm inside the two:
  // within the slide's 6 mm tipping line, a collapse, although no box was predicted to drop.
  // 8 mm inside, it stands; and held, the hand keeps it from being dragged, so the remove's
  // 1 mm line is the one it must keep.
  for (const double inside : {0.002, 0.008}) {
    const core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                            Box(0.10, 0.0, 0.02, 0.08, 0.08, 0.04),
                            Box(0.06 + inside, 0.0, 0.06, 0.06, 0.06, 0.04)}};
    core::State slid = pile;
    slid.objects[0].pos.x() -= 0.06;
    EXPECT_NEAR(cell::LoadedSupportMargin(pile, 2, kSupport), 0.03, 1e-9);
    EXPECT_NEAR(cell::LoadedSupportMargin(slid, 2, kSupport), inside, 1e-9);
    const model::StaticModel model;
    const ClutterProblem problem({pile}, model, ClutterConfig{});
    core::Rng rng(1);
    core::State state = pile;
    const pomdp::StepResult result =
        problem.Step(state, problem.actions().Encode(core::Slide{8, 0.06, core::kNoSupport}), rng);
    EXPECT_EQ(result.terminal, inside < kSupport.slide_topple_line_m) << inside;
    core::State held = pile;
    const pomdp::StepResult kept =
        problem.Step(held, problem.actions().Encode(core::Slide{8, 0.06, 2}), rng);
    EXPECT_FALSE(kept.terminal) << inside;
  }
}

TEST(PlannerTest, AGraspThatDropsABoxRestingOnTheTargetCostsACollapse) {
  // Box 1 (6 x 6 cm) rests across the target's +x edge (1.5 cm of it, 9.4% of the target's
  // top: uncovered enough to grasp) and a neighbour. Lifting the target lifts box 1's edge and
  // drops it: the paper's success forgives that, the clean grasp pays the collapse penalty.
  const core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Box(0.10, 0.0, 0.02, 0.08, 0.08, 0.04),
                          Box(0.075, 0.0, 0.05, 0.06, 0.06, 0.02)}};
  ASSERT_EQ(cell::ToppledByRemoving(pile, 0, kSupport), std::vector<int>{2});
  const model::StaticModel model;
  ClutterConfig clean;
  ClutterConfig paper;
  paper.clean_grasp = false;
  for (const ClutterConfig& config : {clean, paper}) {
    const ClutterProblem problem({pile}, model, config);
    const double p = problem.GraspSuccess(pile);
    ASSERT_GT(p, 0.0);
    core::Rng rng(1);
    core::State state = pile;
    const pomdp::StepResult result =
        problem.Step(state, problem.actions().Encode(core::Grasp{}), rng);
    EXPECT_TRUE(result.terminal);
    const double expected = 20.0 * p - 10.0 - (config.clean_grasp ? 10.0 * p : 0.0);
    EXPECT_NEAR(result.reward, expected, 1e-9) << config.clean_grasp;
  }
  // Box 1 wholly on the neighbour: nothing falls, and the grasp is worth the same either way.
  core::State apart = pile;
  apart.objects[2].pos.x() = 0.10;
  EXPECT_TRUE(cell::ToppledByRemoving(apart, 0, kSupport).empty());
}

TEST(PlannerTest, RemovingABoxAnotherRestsOnIsACollapse) {
  // Box 1 lies on the table beside the target; box 2 rests on its far end (5% of box 1's top,
  // so box 1 passes the remove rule's occlusion test). Lifting box 1 away drops box 2.
  const core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Box(0.15, 0.0, 0.02, 0.10, 0.06, 0.04),
                          Box(0.225, 0.0, 0.06, 0.06, 0.06, 0.04)}};
  EXPECT_TRUE(cell::RestsOn(pile, 2, 1, kSupport));
  EXPECT_FALSE(cell::RestsOn(pile, 1, 2, kSupport));
  EXPECT_FALSE(cell::RestsOn(pile, 0, 1, kSupport));  // side by side on the table
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{});
  ASSERT_TRUE(problem.Graspable(pile, 1));
  ExpectRemoveCollapses(pile, 1);
  // Box 2 first, then box 1: nothing rests on either when it goes.
  core::Rng rng(1);
  core::State state = pile;
  EXPECT_EQ(problem.Step(state, problem.actions().Encode(core::Remove{2}), rng).reward, 0.0);
  const pomdp::StepResult clean =
      problem.Step(state, problem.actions().Encode(core::Remove{1}), rng);
  EXPECT_FALSE(clean.terminal);
  EXPECT_EQ(clean.reward, 0.0);

  // Box 2 also rests on a block beyond box 1 (x from 0.20 to 0.30), its centre 2.5 cm inside
  // that contact (x from 0.20 to 0.255): statically it would stand without box 1, but the lift
  // takes its edge up, so the remove is a collapse all the same.
  core::State bridged = pile;
  bridged.objects.push_back(Box(0.25, 0.0, 0.02, 0.10, 0.06, 0.04));
  ASSERT_TRUE(cell::RestsOn(bridged, 2, 1, kSupport));
  ASSERT_TRUE(cell::RestsOn(bridged, 2, 3, kSupport));
  core::State without = bridged;
  without.objects[1].present = false;
  EXPECT_NEAR(cell::LoadedSupportMargin(without, 2, kSupport), 0.025, 1e-9);
  EXPECT_EQ(cell::ToppledByRemoving(bridged, 1, kSupport), std::vector<int>{2});
}

TEST(PlannerTest, RemovingACounterweightTopplesTheBoardItBalanced) {
  // A 20 cm board rests on a 6 cm block (contact x in [-0.03, 0.03]); two 10 cm tall boxes
  // stand on its ends at x = -0.07 and 0.07. Volumes (uniform density): board 400 cm^3, each
  // box 360 cm^3. Together the load's centre is over the block's middle, 3 cm from the contact's
  // edge. Without one box it is at 0.07 * 360 / 760 = 3.3 cm from the middle: 3 mm beyond the
  // edge, and the board tips.
  const core::State pile{{Box(0.20, 0.0, 0.02, 0.08, 0.08, 0.04),  // the target, apart
                          Box(0.0, 0.0, 0.02, 0.06, 0.10, 0.04),   // the block
                          Box(0.0, 0.0, 0.05, 0.20, 0.10, 0.02),   // the board
                          Box(-0.07, 0.0, 0.11, 0.06, 0.06, 0.10),
                          Box(0.07, 0.0, 0.11, 0.06, 0.06, 0.10)}};
  EXPECT_NEAR(cell::LoadedSupportMargin(pile, 2, kSupport), 0.03, 1e-9);
  core::State without = pile;
  without.objects[3].present = false;
  EXPECT_NEAR(cell::LoadedSupportMargin(without, 2, kSupport), 0.03 - 0.07 * 360.0 / 760.0, 1e-9);
  EXPECT_EQ(cell::ToppledByRemoving(pile, 3, kSupport), std::vector<int>{2});
  EXPECT_EQ(cell::ToppledByRemoving(pile, 4, kSupport), std::vector<int>{2});
  // A box on the table, and the boxes on the board's ends (wholly on it), stand.
  EXPECT_EQ(cell::LoadedSupportMargin(pile, 1, kSupport), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(cell::LoadedSupportMargin(pile, 3, kSupport), 0.03, 1e-9);
  // With the boxes 4 cm tall (144 cm^3 each) the board keeps 1.15 cm without one of them.
  core::State light = pile;
  for (int k : {3, 4}) {
    light.objects[k].size.z() = 0.04;
    light.objects[k].pos.z() = 0.08;
  }
  EXPECT_TRUE(cell::ToppledByRemoving(light, 3, kSupport).empty());
  // 8.1 cm tall (291.6 cm^3 each): without one, the load's centre is 0.07 * 291.6 / 691.6 =
  // 2.951 cm from the middle, 0.5 mm inside the edge. The lift shakes the pile, and a box left
  // within 1 mm of its edge falls.
  core::State balanced = pile;
  for (int k : {3, 4}) {
    balanced.objects[k].size.z() = 0.081;
    balanced.objects[k].pos.z() = 0.06 + 0.0405;
  }
  core::State lifted = balanced;
  lifted.objects[3].present = false;
  EXPECT_NEAR(cell::LoadedSupportMargin(lifted, 2, kSupport), 0.03 - 0.07 * 291.6 / 691.6, 1e-9);
  EXPECT_EQ(cell::ToppledByRemoving(balanced, 3, kSupport), std::vector<int>{2});
  ExpectRemoveCollapses(pile, 3);
}

TEST(PlannerTest, AfterARemoveOnlyRemovesAndTheGraspAreOffered) {
  // The target half under box 1, box 2 on the table 6 cm beside it: slides, the remove of box
  // 1 (box 2 is beyond the 3 cm within which a remove can matter) and the grasp at first; once
  // a remove happened (below the root, or in the episode before this decision), the paper's
  // rule leaves removes and the grasp only.
  const core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Box(0.04, 0.0, 0.06, 0.06, 0.06, 0.04),
                          Box(0.15, 0.0, 0.02, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  auto offered = [&](const ClutterConfig& config, const pomdp::History& history,
                     bool removing = false) {
    const ClutterProblem problem({pile}, model, config, removing);
    std::vector<int> actions;
    problem.LegalActions(pile, history, &actions);
    int slides = 0, removes = 0, grasps = 0;
    for (int a : actions) {
      slides += problem.actions().IsSlide(a);
      removes += problem.actions().IsRemove(a);
      grasps += problem.actions().IsGrasp(a);
    }
    return std::array<int, 3>{slides, removes, grasps};
  };
  const ClutterConfig fresh;
  const std::array<int, 3> at_first = offered(fresh, {});
  EXPECT_GT(at_first[0], 0);
  EXPECT_EQ(at_first[1], 1);
  EXPECT_EQ(at_first[2], 1);
  const ClutterProblem problem({pile}, model, fresh);
  const pomdp::History after_remove{{problem.actions().Encode(core::Remove{2}), 0}};
  EXPECT_EQ(offered(fresh, after_remove), (std::array<int, 3>{0, 1, 1}));
  EXPECT_EQ(offered(fresh, {}, /*removing=*/true), (std::array<int, 3>{0, 1, 1}));
}

TEST(PlannerTest, AKeptTreesNewRootOffersWhatAFreshRootOffers) {
  // After a real step the engine's history holds it; a problem told so (SetRoot) offers the
  // root's actions to that history, as a fresh problem does to an empty one, and counts only
  // removes below the new root as "removing".
  const core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Box(0.04, 0.0, 0.06, 0.06, 0.06, 0.04),
                          Box(0.15, 0.0, 0.02, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem fresh({pile}, model, ClutterConfig{});
  std::vector<int> at_fresh_root;
  fresh.LegalActions(pile, {}, &at_fresh_root);
  ClutterProblem kept({pile}, model, ClutterConfig{});
  // The real step was a remove that failed: the pile is unchanged and nothing was lifted.
  const pomdp::History real{{kept.actions().Encode(core::Remove{2}), 7}};
  kept.SetRoot({pile}, /*removing=*/false, real.size());
  std::vector<int> at_kept_root;
  kept.LegalActions(pile, real, &at_kept_root);
  EXPECT_EQ(at_kept_root, at_fresh_root);
  EXPECT_FALSE(kept.Removing(real));
  pomdp::History below = real;
  below.push_back({kept.actions().Encode(core::Remove{2}), 9});
  EXPECT_TRUE(kept.Removing(below));
}

TEST(PlannerTest, SimpleTargetRemovesTheHighestBoxOverTheTargetThenGrasps) {
  // Boxes 1 and 2 each lie over one end of the target, box 2's top 1 cm higher; box 3 is
  // taller still but beside the target.
  const core::State pile{
      {Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(-0.035, 0.0, 0.06, 0.05, 0.05, 0.04),
       Box(0.035, 0.0, 0.065, 0.05, 0.05, 0.05), Box(0.20, 0.0, 0.15, 0.05, 0.05, 0.30)}};
  const ClutterConfig config;
  const Method method = Method::kSimpleTarget;
  EXPECT_EQ(PlanSimple(method, pile, false, config).action, core::Action(core::Remove{2}));
  EXPECT_EQ(PlanSimple(method, pile, false, config, {core::Remove{2}}).action,
            core::Action(core::Remove{1}));
  EXPECT_EQ(PlanSimple(method, pile, false, config, {core::Remove{1}, core::Remove{2}}).action,
            core::Action(core::Grasp{}));
  EXPECT_EQ(PlanSimple(method, pile, true, config).action, core::Action(core::Grasp{}));
}

TEST(PlannerTest, ThePapersSimpleTakesTheClutterHighestBoxFirst) {
  // The same pile: the paper's simple lifts the tall box beside the target first, though it
  // lies over nothing, then the boxes over the target from the top.
  core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(-0.035, 0.0, 0.06, 0.05, 0.05, 0.04),
                    Box(0.035, 0.0, 0.065, 0.05, 0.05, 0.05),
                    Box(0.20, 0.0, 0.15, 0.05, 0.05, 0.30)}};
  const ClutterConfig config;
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config).action, core::Action(core::Remove{3}));
  pile.objects[3].present = false;
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config).action, core::Action(core::Remove{2}));
  // A board too wide for the jaws either way (16 x 15 cm) is the highest: the next highest box
  // the gripper can take goes first.
  pile.objects[3] = Box(-0.20, 0.0, 0.20, 0.16, 0.15, 0.02);
  ASSERT_FALSE(cell::FitsJaws(pile.objects[3], config.cell.hands.gripper));
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config).action, core::Action(core::Remove{2}));
  // A box 13.9 cm across fits the 14 cm jaws.
  pile.objects[3].size.x() = 0.139;
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config).action, core::Action(core::Remove{3}));
}

TEST(PlannerTest, TheSearchNeverOffersTheRemoveOfABoxTooWideForTheJaws) {
  // A board 16 x 15 cm over half the target, beside a small box over its other half.
  const core::State pile{{Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Box(0.0, 0.10, 0.05, 0.16, 0.15, 0.02),
                          Box(-0.03, -0.02, 0.06, 0.05, 0.04, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{});
  EXPECT_FALSE(problem.Removable(pile, 1));
  EXPECT_TRUE(problem.Removable(pile, 2));
  for (const pomdp::History& history : {pomdp::History{}, pomdp::History{{0, 1}}}) {
    std::vector<int> legal;
    problem.LegalActions(pile, history, &legal);
    EXPECT_EQ(std::count(legal.begin(), legal.end(), problem.actions().Encode(core::Remove{1})), 0);
    EXPECT_EQ(std::count(legal.begin(), legal.end(), problem.actions().Encode(core::Remove{2})), 1);
  }
  for (uint64_t seed : {1u, 2u}) {
    const Decision decision = PlanWithPomcp({pile}, model, ClutterConfig{}, 300, seed);
    for (const RootAction& a : decision.root) EXPECT_NE(a.action, core::Action(core::Remove{1}));
  }
}

TEST(PlannerTest, TheRootHoldsAndRemovesOnlyBoxesThatCanMatter) {
  // Box 1 lies over the target's +x end; box 2 stands 20 cm away, touching nothing; box 3
  // stands 2 cm beside the target's -y side, where a slide can push it and the fingers may
  // need its room. Box 2 is neither held nor removed: taking it away changes nothing for the
  // target, and a remove's reward of 0 made it a free action beside a slide's cost.
  const core::State pile{
      {Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(0.04, 0.0, 0.06, 0.06, 0.06, 0.04),
       Box(0.0, 0.22, 0.03, 0.06, 0.06, 0.06), Box(0.0, -0.08, 0.02, 0.06, 0.04, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{});
  std::vector<int> legal;
  problem.LegalActions(pile, {}, &legal);
  std::array<int, 4> held{}, removed{};
  for (int a : legal) {
    const core::Action action = problem.actions().Decode(a);
    if (const auto* slide = std::get_if<core::Slide>(&action)) {
      if (slide->support != core::kNoSupport) ++held[slide->support];
    }
    if (const auto* remove = std::get_if<core::Remove>(&action)) ++removed[remove->object];
  }
  EXPECT_GT(held[1], 0);
  EXPECT_EQ(held[2], 0);
  EXPECT_GT(held[3], 0);
  EXPECT_GT(problem.GraspSuccess(pile, 2), 0.0);  // the gripper could take it
  EXPECT_EQ(removed[2], 0);
  EXPECT_EQ(removed[3], 1);
}

TEST(PlannerTest, TheSearchPrefersSimplesRemoveOrTheGrasp) {
  // The same pile: a new node starts the remove simple would take (the highest box over the
  // target) with POMCP's prior visits; a graspable target's node starts the grasp; the
  // single-arm planner, which may not remove, prefers nothing while the target is covered.
  const core::State pile{
      {Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(0.03, 0.0, 0.06, 0.05, 0.05, 0.04),
       Box(0.03, 0.0, 0.10, 0.05, 0.05, 0.04), Box(0.20, 0.0, 0.15, 0.05, 0.05, 0.30)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{});
  std::vector<int> preferred;
  problem.PreferredActions(pile, {}, &preferred);
  EXPECT_EQ(preferred, std::vector<int>{problem.actions().Encode(core::Remove{2})});
  const core::State alone{{pile.objects[0]}};
  preferred.clear();
  const ClutterProblem lone({alone}, model, ClutterConfig{});
  lone.PreferredActions(alone, {}, &preferred);
  EXPECT_EQ(preferred, std::vector<int>{lone.actions().Encode(core::Grasp{})});
  preferred.clear();
  ClutterProblem({pile}, model, ConfigFor(Method::kSingleArm, {}))
      .PreferredActions(pile, {}, &preferred);
  EXPECT_TRUE(preferred.empty());
}

TEST(BeliefUpdateTest, KeepsTheParticlesThatPredictTheObservationAndDropsTheOthers) {
  // Two hypotheses of a half-hidden box's extent; the observation after a slide tells them
  // apart only through where the target went: both survive a matching observation, none a
  // far one.
  const core::State a{
      {Box(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Box(0.15, 0.0, 0.02, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  const cell::CameraIntrinsics camera = cell::CameraIntrinsics::FromConfig({});
  const std::vector<core::Rgb> colors = {cell::kTargetColor, cell::ObjectColor(1)};
  core::Observation seen;
  core::ObservedBox target;
  target.center = core::Vec2(0.03, 0.0);
  target.size = core::Vec2(0.12, 0.08);
  target.color = colors[0];
  target.is_target = true;
  core::ObservedBox other;
  other.center = core::Vec2(0.15, 0.0);
  other.size = core::Vec2(0.06, 0.06);
  other.color = colors[1];
  seen.boxes = {target, other};
  seen.target = 0;
  core::Rng rng(5);
  const core::Slide east{0, 0.03, core::kNoSupport};
  const std::vector<core::State> kept =
      UpdateBelief({a}, east, model, seen, colors, camera, 0.02, 8, rng);
  ASSERT_EQ(kept.size(), 8u);  // resampled up to the belief's size
  EXPECT_NEAR(kept.front().objects[0].pos.x(), 0.03, 1e-9);
  const core::Slide north{4, 0.03, core::kNoSupport};  // 3 cm off the observed place
  EXPECT_TRUE(UpdateBelief({a}, north, model, seen, colors, camera, 0.02, 8, rng).empty());
  // A third box comes into view (it lay under one that went): the belief, which never held it,
  // is dropped for a fresh prior, however well its particles match the other boxes.
  core::ObservedBox newcomer = other;
  newcomer.center = core::Vec2(-0.15, 0.0);
  newcomer.color = cell::ObjectColor(2);
  seen.boxes.push_back(newcomer);
  EXPECT_TRUE(UpdateBelief({a}, east, model, seen, colors, camera, 0.02, 8, rng).empty());
}

// The closed loop against the world, with the shipped model.
class EpisodeTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new model::MlpModel(model::MlpModel::Load(
        fs::path(CLUTTERPICK_SOURCE_DIR) / "models" / "default.pt", cell::CellConfig{}));
  }
  static void TearDownTestSuite() { delete model_; }
  static model::MlpModel* model_;
};
model::MlpModel* EpisodeTest::model_ = nullptr;

TEST_F(EpisodeTest, ALoneTargetIsLiftedInOneAction) {
  core::Scene scene;
  scene.name = "alone";
  scene.target = "t";
  scene.objects = {SceneBox("t", {0.12, 0.08, 0.04}, {0.0, 0.0, 0.02})};
  for (Method method : {Method::kProposed, Method::kSimple}) {
    eval::EpisodeConfig config;
    config.agent.method = method;
    config.agent.planner.simulations = 200;
    const eval::EpisodeResult episode = eval::RunEpisode(scene, *model_, config);
    EXPECT_TRUE(episode.success) << MethodName(method) << " " << episode.failure;
    EXPECT_EQ(episode.action_steps, 1);
  }
}

TEST_F(EpisodeTest, AColumnOverTheTargetIsTakenDownFromTheTop) {
  // Pile 197 of the random study, as generated: the target on the table, b1 (13.8 x 11.6 cm)
  // on it, b2 on b1, b3 (the highest) on b2 and b1; only b3's top is uncovered, and b1 stands
  // on the target alone. Lifting b3, then b2, then b1 frees the target (simple's four actions).
  // The planner's belief holds b1 balanced by what is above it in many particles, so every
  // remove risks a predicted collapse; it must still find the sequence, not settle for a grasp
  // of the covered target, a sure failure (which it did while its rollouts after a remove
  // picked among the removes at random).
  core::Scene scene;
  scene.name = "column";
  scene.target = "t";
  auto box = [](const std::string& id, const core::Vec3& size, const core::Vec3& pos, double yaw) {
    core::Box b = SceneBox(id, size, pos);
    b.yaw = yaw;
    b.mass = std::clamp(600.0 * size.prod(), 0.05, 1.0);
    return b;
  };
  scene.objects = {box("t", {0.093, 0.128, 0.032}, {-0.0678, 0.0402, 0.016}, 0.542),
                   box("b1", {0.138, 0.116, 0.038}, {-0.0777, 0.078, 0.051}, 1.4903),
                   box("b2", {0.079, 0.119, 0.049}, {-0.0313, 0.0698, 0.0945}, 0.2169),
                   box("b3", {0.136, 0.095, 0.054}, {-0.0355, 0.0536, 0.146}, -0.3582)};
  eval::EpisodeConfig config;
  config.agent.method = Method::kProposed;
  const eval::EpisodeResult episode = eval::RunEpisode(scene, *model_, config);
  EXPECT_TRUE(episode.success) << episode.failure;
  ASSERT_FALSE(episode.steps.empty());
  EXPECT_EQ(episode.steps.front().action, "remove b3");
}

TEST_F(EpisodeTest, OneSlideReplacesTheRemovesOfThreeBoxesAcrossTheTargetsEdge) {
  // Three boxes lie side by side across the target's edge and the neighbour, each with its
  // centre over the neighbour; any two of them still cover 12% of the target. Simple-target
  // lifts them one by one; the planner slides the target out from under all three at once.
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / "slide_edge_001.json");
  ASSERT_EQ(scene.objects.size(), 7u);
  eval::EpisodeConfig config;
  config.agent.method = Method::kSimpleTarget;
  const eval::EpisodeResult removing = eval::RunEpisode(scene, *model_, config);
  EXPECT_GE(removing.action_steps, 3);
  config.agent.method = Method::kProposed;
  for (uint64_t seed : {0u, 1u}) {
    config.agent.seed = seed;
    const eval::EpisodeResult episode = eval::RunEpisode(scene, *model_, config);
    EXPECT_TRUE(eval::CleanSuccess(episode)) << "seed " << seed << " " << episode.failure;
    ASSERT_FALSE(episode.steps.empty());
    EXPECT_TRUE(std::holds_alternative<core::Slide>(episode.steps.front().world_action))
        << "seed " << seed << ": " << episode.steps.front().action;
    EXPECT_EQ(episode.action_steps, 2) << "seed " << seed;
  }
}

TEST_F(EpisodeTest, UnderABoardTheFirstActionIsASlideHoldingTheBoard) {
  // A board too wide for the jaws lies across the target and the neighbour, its centre 1 to
  // 2 cm inside the neighbour. In the world, the same slide unheld drags it along while held it
  // stays; the planner slides first, holding the board.
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / "slide_board_001.json");
  eval::EpisodeConfig config;
  config.decide_only = true;
  for (uint64_t seed : {0u, 1u}) {
    config.agent.seed = seed;
    const eval::EpisodeResult decided = eval::RunEpisode(scene, *model_, config);
    ASSERT_EQ(decided.steps.size(), 1u);
    const auto* slide = std::get_if<core::Slide>(&decided.steps.front().world_action);
    ASSERT_NE(slide, nullptr) << "seed " << seed << ": " << decided.steps.front().action;
    ASSERT_NE(slide->support, core::kNoSupport) << "seed " << seed;
    EXPECT_EQ(decided.ids[slide->support], "b") << "seed " << seed;

    core::Slide unheld = *slide;
    unheld.support = core::kNoSupport;
    double board_moved_m[2];
    for (const core::Slide& s : {*slide, unheld}) {
      world::World world(scene);
      ASSERT_TRUE(world.Settle().stable);
      const world::ActionResult result = world.Slide(s);
      ASSERT_TRUE(result.ok) << result.reason;
      board_moved_m[s.support == core::kNoSupport] = result.translation_m[slide->support];
    }
    // Held, the fingertip keeps it within a few millimetres; unheld, the target drags it.
    EXPECT_LT(board_moved_m[0], 0.003) << "held";
    EXPECT_GT(board_moved_m[1], 2.0 * board_moved_m[0] + 0.002) << "unheld";
  }
}

TEST_F(EpisodeTest, OneLongHeldSlideFreesTheTargetFromUnderEachBoard) {
  // Each board covers 3 cm or more of its target, which two or three 3 cm slides would free:
  // the planner slides it out further in one action, holding the board, and nothing falls.
  // Where the slide leaves a sliver of the target covered (10%, the grasp rule's limit), one
  // more action may come before the grasp; on most boards none does.
  int in_two = 0;
  for (int k = 1; k <= 5; ++k) {
    const std::string name = "slide_board_00" + std::to_string(k);
    const core::Scene scene =
        core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / (name + ".json"));
    const eval::EpisodeResult episode = eval::RunEpisode(scene, *model_, eval::EpisodeConfig{});
    ASSERT_TRUE(episode.success) << name;
    EXPECT_TRUE(eval::CleanSuccess(episode)) << name;
    EXPECT_LE(episode.steps.size(), 3u) << name;
    in_two += episode.steps.size() == 2;
    const auto* slide = std::get_if<core::Slide>(&episode.steps.front().world_action);
    ASSERT_NE(slide, nullptr) << name << ": " << episode.steps.front().action;
    EXPECT_GT(slide->distance_m, core::kDefaultSlideDistanceM) << name;
    ASSERT_NE(slide->support, core::kNoSupport) << name;
    EXPECT_EQ(episode.ids[slide->support], "b") << name;
  }
  EXPECT_GE(in_two, 4);
}

TEST_F(EpisodeTest, ABoxThatComesIntoViewIsAddedToTheBelief) {
  // A small block on the target lies wholly under a lid: the first image (and so the first
  // belief) has the target and the lid only. Once the lid is gone the block shows; the belief
  // that never held it is replaced by a prior from that image, and the block goes before the
  // grasp.
  core::Scene scene;
  scene.name = "lid";
  scene.target = "t";
  scene.objects = {SceneBox("t", {0.12, 0.08, 0.03}, {0.0, 0.0, 0.015}),
                   SceneBox("block", {0.04, 0.04, 0.02}, {0.0, 0.0, 0.04}),
                   SceneBox("lid", {0.10, 0.10, 0.02}, {0.0, 0.0, 0.06})};
  eval::EpisodeConfig config;
  config.agent.planner.simulations = 300;
  const eval::EpisodeResult episode = eval::RunEpisode(scene, *model_, config);
  ASSERT_GE(episode.steps.size(), 3u);
  EXPECT_EQ(episode.steps[0].action, "remove lid");
  EXPECT_TRUE(episode.steps[1].belief_rebuilt);
  EXPECT_EQ(episode.steps[1].action, "remove block");
  EXPECT_TRUE(episode.success) << episode.failure;
}

TEST_F(EpisodeTest, TheLastActionAllowedIsAGrasp) {
  // Pattern 1 needs a remove before its grasp. With one action allowed, that remove would end
  // the episode at the step limit whatever it did; the grasp is the only chance left (and fails
  // under the box). `plan` shows the planner's own choice instead.
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / "pattern01.json");
  eval::EpisodeConfig config;
  config.agent.planner.simulations = 200;
  config.max_actions = 1;
  const eval::EpisodeResult last = eval::RunEpisode(scene, *model_, config);
  ASSERT_EQ(last.steps.size(), 1u);
  EXPECT_TRUE(std::holds_alternative<core::Grasp>(last.steps.front().world_action));
  config.grasp_on_last_action = false;
  const eval::EpisodeResult planned = eval::RunEpisode(scene, *model_, config);
  ASSERT_EQ(planned.steps.size(), 1u);
  EXPECT_TRUE(std::holds_alternative<core::Remove>(planned.steps.front().world_action));
  EXPECT_EQ(planned.failure, "step_limit");
}

TEST_F(EpisodeTest, TheWorldRefusesNoActionThePlannerSends) {
  // Patterns whose good plans hold a box and slide (5, 8) or remove several (9).
  for (const std::string name : {"pattern05", "pattern08", "pattern09"}) {
    const core::Scene scene =
        core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / (name + ".json"));
    eval::EpisodeConfig config;
    config.agent.planner.simulations = 300;
    config.agent.seed = 3;
    const eval::EpisodeResult episode = eval::RunEpisode(scene, *model_, config);
    ASSERT_FALSE(episode.steps.empty()) << name;
    for (const eval::EpisodeStep& step : episode.steps) {
      EXPECT_EQ(step.refused, 0) << name << ": " << step.action << " after "
                                 << (step.refusals.empty() ? "" : step.refusals.front());
      EXPECT_TRUE(step.ok || std::holds_alternative<core::Grasp>(step.world_action) ||
                  std::holds_alternative<core::Remove>(step.world_action))
          << name << ": " << step.action << ": " << step.reason;
    }
  }
}

}  // namespace
}  // namespace clutterpick::planner
