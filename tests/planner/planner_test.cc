// The clutter POMDP and its planners, against decisions whose right answer is known by
// construction, and the closed loop against the world.
#include <algorithm>
#include <array>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "clutterpick/core/scene.h"
#include "clutterpick/eval/episode.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/planner/clutter_problem.h"
#include "clutterpick/planner/planner.h"
#include "clutterpick/planner/pomcp_planner.h"
#include "clutterpick/planner/simple_planner.h"
#include "clutterpick/world/world.h"
#include "common/first_decision.h"
#include "common/piles.h"

namespace clutterpick::planner {
namespace {

namespace fs = std::filesystem;

// The robot cell the tests plan in (the default one).
const cell::CellConfig& Cell() {
  static const cell::CellConfig cell;
  return cell;
}

// The table their piles stand on (the scene format's default).
const core::Table kTable;

// Runs `f` on `problem` with a fresh workspace of its own.
template <typename F>
auto OnWorkspace(const ClutterProblem& problem, F f) {
  ClutterWorkspace ws = problem.NewWorkspace();
  return f(problem, ws);
}

const cell::SupportTolerances kSupport = cell::CellConfig{}.support;

using test_piles::DecideOnFirstFrame;
using test_piles::FirstDecision;
using test_piles::Object;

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

TEST(PlannerTest, AnUncoveredTargetThatOnlyJustFitsTheGripperIsGraspedNotSlidAround) {
  // A lone 13.6 x 13.8 cm box: across its narrower side the open fingers have 2 mm a side, so
  // its graspability stays below the 0.5 threshold (few jaw positions fit), yet a grasp is the
  // only action that can ever succeed. Graded, its success rises from 0 at a score of 0.1 to 1
  // at 0.3 (where the world's gripper lifts such boxes), and this one is above the ramp; under
  // the paper's hard rule the grasp is a sure failure and the search slides instead.
  const core::State alone{{Object(0.0, 0.0, 0.02, 0.136, 0.138, 0.04)}};
  const model::StaticModel model;
  const ClutterConfig graded;
  const ClutterProblem problem({alone}, model, graded, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  const double success = problem.GraspSuccess(problem_ws, alone);
  EXPECT_EQ(success, 1.0);
  EXPECT_FALSE(problem.Graspable(problem_ws, alone, 0));
  // Within the ramp, the success is where the score lies along it.
  const double score = perception::GraspabilityEvaluator(Cell(), graded.graspability)
                           .EvaluateOnState(alone, 0, /*decide_only=*/true)
                           .score;
  ClutterConfig ramp = graded;
  ramp.graded_from_score = score - 0.1;
  ramp.graded_sure_score = score + 0.3;
  EXPECT_NEAR(OnWorkspace(ClutterProblem({alone}, model, ramp, Cell(), kTable),
                          [&](const ClutterProblem& p, ClutterWorkspace& ws) {
                            return p.GraspSuccess(ws, alone);
                          }),
              0.25, 1e-9);
  // The agent, seeing the box alone in its frame, grasps it: the expected reward,
  // 10 p - 10 (1 - p), nothing before it.
  const core::Scene scene =
      test_piles::Pile("just_fits", {test_piles::BoxOn("t", {0.136, 0.138, 0.04}, {0.0, 0.0})});
  agent::AgentConfig config;
  config.planner.simulations = 300;
  const FirstDecision first = DecideOnFirstFrame(scene, model, config);
  EXPECT_TRUE(std::holds_alternative<core::Grasp>(first.command.action));
  EXPECT_NEAR(first.command.decision.value, 20.0 * success - 10.0, 1e-6);

  ClutterConfig hard;
  hard.graded_grasp = false;
  EXPECT_EQ(OnWorkspace(ClutterProblem({alone}, model, hard, Cell(), kTable),
                        [&](const ClutterProblem& p, ClutterWorkspace& ws) {
                          return p.GraspSuccess(ws, alone);
                        }),
            0.0);
  config.planner.clutter = hard;
  const FirstDecision paper = DecideOnFirstFrame(scene, model, config);
  EXPECT_FALSE(std::holds_alternative<core::Grasp>(paper.command.action));
}

TEST(PlannerTest, TheKeptGraspEvaluationIsTheOneOfTheStateAskedAbout) {
  // The problem keeps its last grasp evaluation; asking about another state, or another box,
  // must evaluate that one. A lone 12 x 8 cm box is graspable; a box over it, not; the box on
  // top, alone in its own top, is.
  const core::State alone{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04)}};
  core::State covered = alone;
  covered.objects.push_back(Object(0.0, 0.0, 0.06, 0.10, 0.10, 0.04));
  const model::StaticModel model;
  const ClutterProblem problem({alone}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  EXPECT_TRUE(problem.Graspable(problem_ws, alone, 0));
  EXPECT_EQ(problem.GraspSuccess(problem_ws, alone), 1.0);
  EXPECT_FALSE(problem.Graspable(problem_ws, covered, 0));
  EXPECT_EQ(problem.GraspSuccess(problem_ws, covered), 0.0);
  EXPECT_TRUE(problem.Graspable(problem_ws, covered, 1));
  EXPECT_FALSE(problem.Graspable(problem_ws, covered, 0));
  core::State moved = covered;
  moved.objects[1].pos.x() += 0.2;  // off the target: uncovered again
  EXPECT_TRUE(problem.Graspable(problem_ws, moved, 0));
  EXPECT_FALSE(problem.Graspable(problem_ws, covered, 0));
}

TEST(PlannerTest, WhereOnlyASupportedSlideAvoidsCollapseThePlannerHoldsTheBox) {
  // A board too wide for the gripper either way lies over half of the target
  // (test_piles::TargetUnderBoard): it cannot be removed, the target cannot be grasped under
  // it, and (by the model) sliding the target without holding the board topples it. From the
  // camera's frame the agent slides, holding the board.
  const core::Scene scene = test_piles::TargetUnderBoard();
  const int board = 2;
  ASSERT_NEAR(core::OcclusionRatio(core::StateFromScene(scene)), 0.5, 1e-6);
  const CollapseUnlessHeld model;
  agent::AgentConfig config;
  for (uint64_t seed : {1u, 2u, 3u}) {
    config.seed = seed;
    const FirstDecision first = DecideOnFirstFrame(scene, model, config);
    const auto* slide = std::get_if<core::Slide>(&first.command.action);
    ASSERT_NE(slide, nullptr) << "seed " << seed;
    EXPECT_EQ(slide->support, first.BeliefIndex(board)) << "seed " << seed;
  }
  // The same pile for the single-arm planner, which may not hold anything: it does not slide.
  config.method = Method::kSingleArm;
  config.seed = 1;
  const FirstDecision single = DecideOnFirstFrame(scene, model, config);
  EXPECT_FALSE(std::holds_alternative<core::Slide>(single.command.action));
}

// Removing `box` from `pile` ends the planner's simulation with the collapse penalty.
void ExpectRemoveCollapses(const core::State& pile, int box) {
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  core::Rng rng(1);
  core::State state = pile;
  const pomdp::StepResult result =
      problem.Step(problem_ws, state, problem.actions().Encode(core::Remove{box}), rng);
  EXPECT_TRUE(result.terminal);
  EXPECT_EQ(result.reward, -ClutterConfig{}.collapse_penalty);
}

TEST(PlannerTest, ASlideThatLeavesABoxBeyondItsTippingLineIsACollapse) {
  // Box 1 (6 x 6 cm) rests on the target (12 x 8 cm, x in [-0.06, 0.06]) centred at x = 0.035.
  // The static model keeps it where it is whatever the target does. Slid 3 cm towards -x, the
  // target's edge passes under it to x = 0.03, 5 mm short of its centre: physics tips it, though
  // no box was predicted to drop. Slid towards +x, the box's centre stays 4 cm inside.
  const core::State pile{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(0.035, 0.0, 0.06, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  core::Rng rng(1);
  core::State away = pile;
  const pomdp::StepResult tipped = problem.Step(
      problem_ws, away, problem.actions().Encode(core::Slide{8, 0.03, core::kNoSupport}), rng);
  EXPECT_TRUE(tipped.terminal);
  EXPECT_LE(tipped.reward, -ClutterConfig{}.collapse_penalty);
  core::State along = pile;
  const pomdp::StepResult kept = problem.Step(
      problem_ws, along, problem.actions().Encode(core::Slide{0, 0.03, core::kNoSupport}), rng);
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
    const core::State pile{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                            Object(0.10, 0.0, 0.02, 0.08, 0.08, 0.04),
                            Object(0.06 + inside, 0.0, 0.06, 0.06, 0.06, 0.04)}};
    core::State slid = pile;
    slid.objects[0].pos.x() -= 0.06;
    EXPECT_NEAR(cell::LoadedSupportMargin(pile, 2, kSupport), 0.03, 1e-9);
    EXPECT_NEAR(cell::LoadedSupportMargin(slid, 2, kSupport), inside, 1e-9);
    const model::StaticModel model;
    const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
    ClutterWorkspace problem_ws = problem.NewWorkspace();
    core::Rng rng(1);
    core::State state = pile;
    const pomdp::StepResult result = problem.Step(
        problem_ws, state, problem.actions().Encode(core::Slide{8, 0.06, core::kNoSupport}), rng);
    EXPECT_EQ(result.terminal, inside < kSupport.slide_topple_line_m) << inside;
    core::State held = pile;
    const pomdp::StepResult kept =
        problem.Step(problem_ws, held, problem.actions().Encode(core::Slide{8, 0.06, 2}), rng);
    EXPECT_FALSE(kept.terminal) << inside;
  }
}

TEST(PlannerTest, AGraspThatDropsABoxRestingOnTheTargetCostsACollapse) {
  // Box 1 (6 x 6 cm) rests across the target's +x edge (1.5 cm of it, 9.4% of the target's
  // top: uncovered enough to grasp) and a neighbour. Lifting the target lifts box 1's edge and
  // drops it: the paper's success forgives that, the clean grasp pays the collapse penalty.
  const core::State pile{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Object(0.10, 0.0, 0.02, 0.08, 0.08, 0.04),
                          Object(0.075, 0.0, 0.05, 0.06, 0.06, 0.02)}};
  ASSERT_EQ(cell::ToppledByRemoving(pile, 0, kSupport), std::vector<int>{2});
  const model::StaticModel model;
  ClutterConfig clean;
  ClutterConfig paper;
  paper.clean_grasp = false;
  for (const ClutterConfig& config : {clean, paper}) {
    const ClutterProblem problem({pile}, model, config, Cell(), kTable);
    ClutterWorkspace problem_ws = problem.NewWorkspace();
    const double p = problem.GraspSuccess(problem_ws, pile);
    ASSERT_GT(p, 0.0);
    core::Rng rng(1);
    core::State state = pile;
    const pomdp::StepResult result =
        problem.Step(problem_ws, state, problem.actions().Encode(core::Grasp{}), rng);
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
  const core::State pile{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Object(0.15, 0.0, 0.02, 0.10, 0.06, 0.04),
                          Object(0.225, 0.0, 0.06, 0.06, 0.06, 0.04)}};
  EXPECT_TRUE(cell::RestsOn(pile, 2, 1, kSupport));
  EXPECT_FALSE(cell::RestsOn(pile, 1, 2, kSupport));
  EXPECT_FALSE(cell::RestsOn(pile, 0, 1, kSupport));  // side by side on the table
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  ASSERT_TRUE(problem.Graspable(problem_ws, pile, 1));
  ExpectRemoveCollapses(pile, 1);
  // Box 2 first, then box 1: nothing rests on either when it goes.
  core::Rng rng(1);
  core::State state = pile;
  EXPECT_EQ(problem.Step(problem_ws, state, problem.actions().Encode(core::Remove{2}), rng).reward,
            0.0);
  const pomdp::StepResult clean =
      problem.Step(problem_ws, state, problem.actions().Encode(core::Remove{1}), rng);
  EXPECT_FALSE(clean.terminal);
  EXPECT_EQ(clean.reward, 0.0);

  // Box 2 also rests on a block beyond box 1 (x from 0.20 to 0.30), its centre 2.5 cm inside
  // that contact (x from 0.20 to 0.255): statically it would stand without box 1, but the lift
  // takes its edge up, so the remove is a collapse all the same.
  core::State bridged = pile;
  bridged.objects.push_back(Object(0.25, 0.0, 0.02, 0.10, 0.06, 0.04));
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
  const core::State pile = test_piles::CounterweightedBoard();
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
  const core::State pile{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Object(0.04, 0.0, 0.06, 0.06, 0.06, 0.04),
                          Object(0.15, 0.0, 0.02, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  auto offered = [&](const ClutterConfig& config, const pomdp::History& history,
                     bool removing = false) {
    const ClutterProblem problem({pile}, model, config, Cell(), kTable, removing);
    ClutterWorkspace problem_ws = problem.NewWorkspace();
    std::vector<int> actions;
    problem.LegalActions(problem_ws, pile, history, &actions);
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
  const ClutterProblem problem({pile}, model, fresh, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  const pomdp::History after_remove{{problem.actions().Encode(core::Remove{2}), 0}};
  EXPECT_EQ(offered(fresh, after_remove), (std::array<int, 3>{0, 1, 1}));
  EXPECT_EQ(offered(fresh, {}, /*removing=*/true), (std::array<int, 3>{0, 1, 1}));
}

TEST(PlannerTest, AKeptTreesNewRootOffersWhatAFreshRootOffers) {
  // After a real step the engine's history holds it; a problem told so (SetRoot) offers the
  // root's actions to that history, as a fresh problem does to an empty one, and counts only
  // removes below the new root as "removing".
  const core::State pile{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Object(0.04, 0.0, 0.06, 0.06, 0.06, 0.04),
                          Object(0.15, 0.0, 0.02, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem fresh({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace fresh_ws = fresh.NewWorkspace();
  std::vector<int> at_fresh_root;
  fresh.LegalActions(fresh_ws, pile, {}, &at_fresh_root);
  ClutterProblem kept({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace kept_ws = kept.NewWorkspace();
  // The real step was a remove that failed: the pile is unchanged and nothing was lifted.
  const pomdp::History real{{kept.actions().Encode(core::Remove{2}), 7}};
  kept.SetRoot({pile}, /*removing=*/false, real.size());
  std::vector<int> at_kept_root;
  kept.LegalActions(kept_ws, pile, real, &at_kept_root);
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
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(-0.035, 0.0, 0.06, 0.05, 0.05, 0.04),
       Object(0.035, 0.0, 0.065, 0.05, 0.05, 0.05), Object(0.20, 0.0, 0.15, 0.05, 0.05, 0.30)}};
  const ClutterConfig config;
  const Method method = Method::kSimpleTarget;
  EXPECT_EQ(PlanSimple(method, pile, false, config, Cell()).action, core::Action(core::Remove{2}));
  EXPECT_EQ(PlanSimple(method, pile, false, config, Cell(), {core::Remove{2}}).action,
            core::Action(core::Remove{1}));
  EXPECT_EQ(
      PlanSimple(method, pile, false, config, Cell(), {core::Remove{1}, core::Remove{2}}).action,
      core::Action(core::Grasp{}));
  EXPECT_EQ(PlanSimple(method, pile, true, config, Cell()).action, core::Action(core::Grasp{}));
}

TEST(PlannerTest, ThePapersSimpleTakesTheClutterHighestBoxFirst) {
  // The same pile: the paper's simple lifts the tall box beside the target first, though it
  // lies over nothing, then the boxes over the target from the top.
  core::State pile{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(-0.035, 0.0, 0.06, 0.05, 0.05, 0.04),
       Object(0.035, 0.0, 0.065, 0.05, 0.05, 0.05), Object(0.20, 0.0, 0.15, 0.05, 0.05, 0.30)}};
  const ClutterConfig config;
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config, Cell()).action,
            core::Action(core::Remove{3}));
  pile.objects[3].present = false;
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config, Cell()).action,
            core::Action(core::Remove{2}));
  // A board too wide for the jaws either way (16 x 15 cm) is the highest: the next highest box
  // the gripper can take goes first.
  pile.objects[3] = Object(-0.20, 0.0, 0.20, 0.16, 0.15, 0.02);
  ASSERT_FALSE(cell::FitsJaws(pile.objects[3], Cell().hands.gripper));
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config, Cell()).action,
            core::Action(core::Remove{2}));
  // A box 13.9 cm across fits the 14 cm jaws.
  pile.objects[3].size.x() = 0.139;
  EXPECT_EQ(PlanSimple(Method::kSimple, pile, false, config, Cell()).action,
            core::Action(core::Remove{3}));
}

TEST(PlannerTest, TheSearchNeverOffersTheRemoveOfABoxTooWideForTheJaws) {
  // A board 16 x 15 cm over half the target, beside a small box over its other half.
  const core::State pile{{Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04),
                          Object(0.0, 0.10, 0.05, 0.16, 0.15, 0.02),
                          Object(-0.03, -0.02, 0.06, 0.05, 0.04, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  EXPECT_FALSE(problem.Removable(pile, 1));
  EXPECT_TRUE(problem.Removable(pile, 2));
  for (const pomdp::History& history : {pomdp::History{}, pomdp::History{{0, 1}}}) {
    std::vector<int> legal;
    problem.LegalActions(problem_ws, pile, history, &legal);
    EXPECT_EQ(std::count(legal.begin(), legal.end(), problem.actions().Encode(core::Remove{1})), 0);
    EXPECT_EQ(std::count(legal.begin(), legal.end(), problem.actions().Encode(core::Remove{2})), 1);
  }
  // From the camera's frame: the board of test_piles::TargetUnderBoard, a small box on the
  // target's uncovered half. The agent's search never tries to remove the board.
  core::Scene scene = test_piles::TargetUnderBoard();
  scene.objects.push_back(test_piles::BoxOn("s", {0.04, 0.04, 0.03}, {-0.085, 0.0}, 0.0, 0.04));
  core::ValidateSceneGeometry(scene, scene.name);
  const int board = 2;
  agent::AgentConfig config;
  config.planner.simulations = 300;
  for (uint64_t seed : {1u, 2u}) {
    config.seed = seed;
    const FirstDecision first = DecideOnFirstFrame(scene, model, config);
    ASSERT_GE(first.BeliefIndex(board), 0);
    ASSERT_FALSE(first.command.decision.root.empty());
    for (const RootAction& a : first.command.decision.root) {
      EXPECT_NE(a.action, core::Action(core::Remove{first.BeliefIndex(board)})) << "seed " << seed;
    }
  }
}

TEST(PlannerTest, TheRootHoldsAndRemovesOnlyBoxesThatCanMatter) {
  // Box 1 lies over the target's +x end; box 2 stands 20 cm away, touching nothing; box 3
  // stands 2 cm beside the target's -y side, where a slide can push it and the fingers may
  // need its room. Box 2 is neither held nor removed: taking it away changes nothing for the
  // target, and a remove's reward of 0 made it a free action beside a slide's cost.
  const core::State pile{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(0.04, 0.0, 0.06, 0.06, 0.06, 0.04),
       Object(0.0, 0.22, 0.03, 0.06, 0.06, 0.06), Object(0.0, -0.08, 0.02, 0.06, 0.04, 0.04)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  std::vector<int> legal;
  problem.LegalActions(problem_ws, pile, {}, &legal);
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
  EXPECT_GT(problem.GraspSuccess(problem_ws, pile, 2), 0.0);  // the gripper could take it
  EXPECT_EQ(removed[2], 0);
  EXPECT_EQ(removed[3], 1);
}

TEST(PlannerTest, TheSearchPrefersSimplesRemoveOrTheGrasp) {
  // The same pile: a new node starts the remove simple would take (the highest box over the
  // target) with POMCP's prior visits; a graspable target's node starts the grasp; the
  // single-arm planner, which may not remove, prefers nothing while the target is covered.
  const core::State pile{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(0.03, 0.0, 0.06, 0.05, 0.05, 0.04),
       Object(0.03, 0.0, 0.10, 0.05, 0.05, 0.04), Object(0.20, 0.0, 0.15, 0.05, 0.05, 0.30)}};
  const model::StaticModel model;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  std::vector<int> preferred;
  problem.PreferredActions(problem_ws, pile, {}, &preferred);
  EXPECT_EQ(preferred, std::vector<int>{problem.actions().Encode(core::Remove{2})});
  const core::State alone{{pile.objects[0]}};
  preferred.clear();
  const ClutterProblem lone({alone}, model, ClutterConfig{}, Cell(), kTable);
  ClutterWorkspace lone_ws = lone.NewWorkspace();
  lone.PreferredActions(lone_ws, alone, {}, &preferred);
  EXPECT_EQ(preferred, std::vector<int>{lone.actions().Encode(core::Grasp{})});
  preferred.clear();
  OnWorkspace(ClutterProblem({pile}, model, ConfigFor(Method::kSingleArm, {}), Cell(), kTable),
              [&](const ClutterProblem& p, ClutterWorkspace& ws) {
                return p.PreferredActions(ws, pile, {}, &preferred);
              });
  EXPECT_TRUE(preferred.empty());
}

TEST(PlannerTest, TwoSearchTreesOverOneProblemAreReproducibleAndSkipTheCoveredGrasp) {
  // Root parallelism (pomdp::ParallelPomcp): two trees searched on two threads over one clutter
  // problem. The result depends on the seed and the number of threads only, so two searches
  // agree visit for visit; and with the target under a box (37.5% of its top covered, the
  // grasp a sure failure) the choice is not the grasp. make test-tsan runs this to check the
  // search's threads for races over the shared problem.
  const core::State pile = core::StateFromScene(test_piles::BoxOnTarget());
  ASSERT_NEAR(core::OcclusionRatio(pile), 0.375, 1e-9);
  const model::StaticModel model;
  const ClutterConfig config;
  const ClutterProblem problem({pile}, model, config, Cell(), kTable);
  ClutterWorkspace problem_ws = problem.NewWorkspace();
  core::Action chosen = core::Grasp{};
  auto search = [&] {
    pomdp::ParallelPomcp<core::State, ClutterWorkspace> trees(problem, SearchConfigFor(config, 7),
                                                              2);
    trees.Search({.simulations = 2000});
    chosen = ChooseAtRoot(trees.RootStats(), problem.actions(), {}).action;
    return trees.RootStats();
  };
  const std::vector<pomdp::ActionStats> first = search(), again = search();
  ASSERT_EQ(first.size(), again.size());
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].action, again[i].action) << i;
    EXPECT_EQ(first[i].visits, again[i].visits) << i;
    EXPECT_DOUBLE_EQ(first[i].value, again[i].value) << i;
  }
  EXPECT_FALSE(std::holds_alternative<core::Grasp>(chosen));
}

TEST(PlannerTest, TreesOnSeveralThreadsShareTheProblemAndAgreeWithOneTree) {
  // The board pile again, searched by two trees on two threads, each with its own workspace:
  // the answer is the one a single tree gives (the held slide), the simulations are all spent,
  // and the same seed gives the same decision.
  const core::State pile{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(0.0, 0.10, 0.055, 0.20, 0.20, 0.03)}};
  const CollapseUnlessHeld model;
  PlannerConfig config;
  config.simulations = 1000;
  config.search_threads = 2;
  Belief belief(config.belief, Cell());
  belief.Assume({pile});
  auto decide = [&](uint64_t seed) {
    PomcpPlanner planner("proposed", model, ClutterConfig{}, config, Cell(), kTable);
    return planner.Decide(belief, {}, seed);
  };
  const Decision first = decide(4);
  const auto* slide = std::get_if<core::Slide>(&first.action);
  ASSERT_NE(slide, nullptr);
  EXPECT_EQ(slide->support, 1);
  EXPECT_EQ(first.simulations, 1000);
  const Decision again = decide(4);
  EXPECT_EQ(again.action, first.action);
  EXPECT_EQ(again.value, first.value);
  EXPECT_EQ(again.model_calls, first.model_calls);
}

TEST(BeliefUpdateTest, KeepsTheParticlesThatPredictTheObservationAndDropsTheOthers) {
  // Two hypotheses of a half-hidden box's extent; the observation after a slide tells them
  // apart only through where the target went: both survive a matching observation, none a
  // far one, and then the belief is estimated again from the frame.
  const core::State a{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(0.15, 0.0, 0.02, 0.06, 0.06, 0.04)}};
  const model::StaticModel model;
  const cell::CameraIntrinsics camera = cell::CameraIntrinsics::FromConfig({});
  const std::vector<core::Rgb> colors = {cell::kTargetColor, cell::ObjectColor(1)};
  perception::Perception seen;
  core::ObservedBox target;
  target.center = core::Vec2(0.03, 0.0);
  target.size = core::Vec2(0.12, 0.08);
  target.color = colors[0];
  target.is_target = true;
  core::ObservedBox other;
  other.center = core::Vec2(0.15, 0.0);
  other.size = core::Vec2(0.06, 0.06);
  other.color = colors[1];
  seen.observation.boxes = {target, other};
  seen.observation.target = 0;
  // Its regions and boxes as perception would list them; no pose of the target fits (none is
  // listed), so a prior of this frame is empty.
  seen.segmentation.regions.resize(3);
  seen.boxes.resize(3);
  core::Rng rng(5);
  BeliefConfig config;
  config.particles = 8;
  auto updated = [&](const core::Slide& slide) {
    Belief belief(config, Cell());
    belief.Assume({a}, colors);
    belief.Update(slide, seen, camera, model, rng);
    return belief;
  };
  const core::Slide east{0, 0.03, core::kNoSupport};
  const Belief kept = updated(east);
  EXPECT_FALSE(kept.rebuilt());
  ASSERT_EQ(kept.particles().size(), 8u);  // resampled up to the belief's size
  EXPECT_NEAR(kept.particles().front().objects[0].pos.x(), 0.03, 1e-9);
  const core::Slide north{4, 0.03, core::kNoSupport};  // 3 cm off the observed place
  EXPECT_TRUE(updated(north).rebuilt());
  // A third box comes into view (it lay under one that went): the belief, which never held it,
  // is dropped for a fresh prior, however well its particles match the other boxes.
  core::ObservedBox newcomer = other;
  newcomer.center = core::Vec2(-0.15, 0.0);
  newcomer.color = cell::ObjectColor(2);
  seen.observation.boxes.push_back(newcomer);
  EXPECT_TRUE(updated(east).rebuilt());
}

// The closed loop against the world, with the shipped model. What these tests ask of the planner
// is what any good plan must do on the pile, checked on the simulator's true states, not which
// action today's network happens to choose.
class EpisodeTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new model::MlpModel(model::MlpModel::Load(
        fs::path(CLUTTERPICK_SOURCE_DIR) / "models" / "default.pt", cell::CellConfig{}));
  }
  static void TearDownTestSuite() { delete model_; }
  static model::MlpModel* model_;

  static eval::EpisodeResult Run(const core::Scene& scene, Method method, uint64_t seed = 0,
                                 long simulations = PlannerConfig{}.simulations) {
    eval::EpisodeConfig config;
    config.agent.method = method;
    config.agent.seed = seed;
    config.agent.planner.simulations = simulations;
    return eval::RunEpisode(scene, *model_, config);
  }
};
model::MlpModel* EpisodeTest::model_ = nullptr;

// The episode succeeded with nothing collapsing at any step, and never grasped the target while
// boxes covered more of its top than the grasp rule forbids by more than perception can tell
// from an image (its occlusion bar, docs/perception.md): the planner judges the rule on what the
// camera shows, so a grasp at the limit is one it could not have known to refuse.
void ExpectCleanSuccessAndNoCoveredGrasp(const eval::EpisodeResult& episode,
                                         const std::string& what) {
  constexpr double kPerceivedOcclusionBar = 0.03;
  EXPECT_TRUE(eval::CleanSuccess(episode)) << what << ": " << episode.failure;
  for (const eval::EpisodeStep& step : episode.steps) {
    if (!std::holds_alternative<core::Grasp>(step.world_action)) continue;
    EXPECT_LT(core::OcclusionRatio(step.true_before),
              cell::GraspRule{}.max_occlusion + kPerceivedOcclusionBar)
        << what << ": grasped under a cover";
  }
}

// The farthest the box `id` moved in one slide of the episode (m), by the simulator's states
// before and after each slide; 0 when there was none.
double LongestSlideTravel(const eval::EpisodeResult& episode, const std::string& id) {
  const size_t k = std::find(episode.ids.begin(), episode.ids.end(), id) - episode.ids.begin();
  double longest = 0.0;
  for (size_t q = 0; q < episode.steps.size(); ++q) {
    if (!std::holds_alternative<core::Slide>(episode.steps[q].world_action)) continue;
    const core::State& after =
        q + 1 < episode.steps.size() ? episode.steps[q + 1].true_before : episode.final_state;
    longest = std::max(longest,
                       (after.objects[k].pos - episode.steps[q].true_before.objects[k].pos).norm());
  }
  return longest;
}

TEST_F(EpisodeTest, ALoneTargetIsLiftedInOneAction) {
  for (Method method : {Method::kProposed, Method::kSimple}) {
    const eval::EpisodeResult episode = Run(test_piles::LoneTarget(), method, 0, 200);
    EXPECT_TRUE(episode.success) << MethodName(method) << " " << episode.failure;
    EXPECT_EQ(episode.action_steps, 1);
  }
}

TEST_F(EpisodeTest, AColumnOverTheTargetIsTakenDownWithoutACollapse) {
  // test_piles::Column197: only the highest box's top is clear, and a box lifted out of order
  // drops what stands on it. The planner's belief holds b1 balanced by what is above it in many
  // particles, so every remove risks a predicted collapse; it must still free the target, in
  // no more actions than simple, and not settle for a grasp of the covered target (which it did
  // while its rollouts after a remove picked among the removes at random).
  const core::Scene scene = test_piles::Column197();
  const eval::EpisodeResult simple = Run(scene, Method::kSimple);
  ASSERT_TRUE(eval::CleanSuccess(simple)) << simple.failure;
  const eval::EpisodeResult episode = Run(scene, Method::kProposed);
  ExpectCleanSuccessAndNoCoveredGrasp(episode, "proposed");
  EXPECT_LE(episode.action_steps, simple.action_steps);
}

TEST_F(EpisodeTest, OneSlideReplacesTheRemovesOfThreeBoxesAcrossTheTargetsEdge) {
  // Three boxes lie side by side across the target's edge and the neighbour, each with its
  // centre over the neighbour; any two of them still cover 12% of the target. Simple-target
  // lifts them one by one; sliding the target out from under all three at once takes fewer
  // actions, and the planner must find a plan that short.
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / "slide_edge_001.json");
  ASSERT_EQ(scene.objects.size(), 7u);
  const eval::EpisodeResult removing = Run(scene, Method::kSimpleTarget);
  EXPECT_GE(removing.action_steps, 3);
  for (uint64_t seed : {0u, 1u}) {
    const eval::EpisodeResult episode = Run(scene, Method::kProposed, seed);
    ExpectCleanSuccessAndNoCoveredGrasp(episode, "seed " + std::to_string(seed));
    EXPECT_LT(episode.action_steps, removing.action_steps) << "seed " << seed;
  }
}

TEST_F(EpisodeTest, UnderABoardTheTargetComesOutAndTheBoardStays) {
  // A board too wide for the jaws lies across the target and the neighbour, its centre 1 to
  // 2 cm inside the neighbour: it cannot be removed, and the target cannot be grasped under it.
  // In the world, a slide that frees the target drags the board along unless the other hand
  // holds it; so whatever the planner does, the target must come out cleanly with the board
  // staying within a few millimetres through every slide.
  const core::Scene scene =
      core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / "slide_board_001.json");
  for (uint64_t seed : {0u, 1u}) {
    const eval::EpisodeResult episode = Run(scene, Method::kProposed, seed);
    ExpectCleanSuccessAndNoCoveredGrasp(episode, "seed " + std::to_string(seed));
    EXPECT_LT(LongestSlideTravel(episode, "b"), 0.005) << "seed " << seed;
    // The same first slide without the hand on the board drags it: the stay was the hold's.
    const auto first_slide =
        std::find_if(episode.steps.begin(), episode.steps.end(), [](const eval::EpisodeStep& s) {
          return std::holds_alternative<core::Slide>(s.world_action);
        });
    ASSERT_NE(first_slide, episode.steps.end()) << "seed " << seed;
    core::Slide unheld = std::get<core::Slide>(first_slide->world_action);
    unheld.support = core::kNoSupport;
    world::World world(scene);
    ASSERT_TRUE(world.Settle().stable);
    for (auto before = episode.steps.begin(); before != first_slide; ++before) {
      world.Execute(before->world_action, before->pose);
    }
    const world::ActionResult result = world.Slide(unheld);
    ASSERT_TRUE(result.ok) << result.reason;
    const size_t board =
        std::find(episode.ids.begin(), episode.ids.end(), "b") - episode.ids.begin();
    EXPECT_GT(result.translation_m[board], 0.005) << "seed " << seed << ", unheld";
  }
}

TEST_F(EpisodeTest, TheTargetComesOutFromUnderEachBoardInFewActions) {
  // Each board covers 3 cm or more of its target, which two or three 3 cm slides would free;
  // a longer slide frees it in one. On every board the target comes out cleanly in at most
  // three actions, the board staying within a few millimetres through every slide; on most,
  // in two (one slide, the grasp).
  int in_two = 0;
  for (int k = 1; k <= 5; ++k) {
    const std::string name = "slide_board_00" + std::to_string(k);
    const core::Scene scene =
        core::LoadScene(fs::path(CLUTTERPICK_SOURCE_DIR) / "scenes" / (name + ".json"));
    const eval::EpisodeResult episode = Run(scene, Method::kProposed);
    ExpectCleanSuccessAndNoCoveredGrasp(episode, name);
    EXPECT_LE(episode.action_steps, 3) << name;
    EXPECT_LT(LongestSlideTravel(episode, "b"), 0.005) << name;
    in_two += episode.action_steps <= 2;
  }
  EXPECT_GE(in_two, 4);
}

TEST_F(EpisodeTest, ABoxThatComesIntoViewIsAddedToTheBelief) {
  // test_piles::BlockUnderLid: the first image (and so the first belief) has the target and
  // the lid only. Once the block shows, the belief that never held it is replaced by a prior
  // from that image, and the target is not grasped until the block is off it.
  const eval::EpisodeResult episode =
      Run(test_piles::BlockUnderLid(), Method::kProposed, 0, /*simulations=*/300);
  ExpectCleanSuccessAndNoCoveredGrasp(episode, "lid");
  ASSERT_FALSE(episode.steps.empty());
  EXPECT_TRUE(episode.steps.front().belief_rebuilt);  // the first prior
  int rebuilt_later = 0;
  for (size_t k = 1; k < episode.steps.size(); ++k)
    rebuilt_later += episode.steps[k].belief_rebuilt;
  EXPECT_GE(rebuilt_later, 1);
}

TEST_F(EpisodeTest, TheLastActionAllowedIsAGrasp) {
  // Pattern 1 needs a remove before its grasp. With one action allowed, anything else would end
  // the episode at the step limit whatever it did; the grasp is the only chance left (and fails
  // under the box). `plan` shows the planner's own choice instead: not the grasp of a covered
  // target.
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
  EXPECT_FALSE(std::holds_alternative<core::Grasp>(planned.steps.front().world_action));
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
