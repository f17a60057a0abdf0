// The cell's geometry against hand-computed answers: where the hands meet a box, the gripper's
// pose and pads, and the support graph of a pile.
#include "clutterpick/cell/cell.h"
#include "clutterpick/core/rng.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include <gtest/gtest.h>

namespace clutterpick::cell {
namespace {

using core::Vec2;
using core::Vec3;

core::ObjectState Box(double x, double y, double z, double sx, double sy, double sz,
                      double yaw = 0.0) {
  core::ObjectState o;
  o.pos = Vec3(x, y, z);
  o.size = Vec3(sx, sy, sz);
  o.yaw = yaw;
  return o;
}

TEST(PressContactTest, PressesTheClearPointOfTheTopNearestThePushLine) {
  // A 12 cm square box (top at 4 cm) and, resting on it, a 4 cm wide bar across its whole
  // depth, centred 1 cm behind its centre. With the default 1 cm fingertip and 3 mm clearance,
  // the bar (grown by 1.3 cm) blocks x in [-4.3, 2.3] cm from above, and a 3 cm push along +x
  // starting behind it runs into it. The 5 mm grid spans x, y in [-5, 5] cm. Pushing along +x,
  // the clear point nearest the push line through the centre is (2.5, 0); along -x it is
  // (-4.5, 0). Alone, the box is pressed at its centre.
  core::State state;
  state.objects = {{Vec3(0.0, 0.0, 0.02), 0.0, Vec3(0.12, 0.12, 0.04), true},
                   {Vec3(-0.01, 0.0, 0.06), 0.0, Vec3(0.04, 0.20, 0.04), true}};
  const HandsConfig hands;
  const auto forward = PressContact(state, 0, Vec2(1, 0), 0.03, std::nullopt, hands);
  ASSERT_TRUE(forward.has_value());
  EXPECT_NEAR((*forward - Vec3(0.025, 0.0, 0.04)).norm(), 0.0, 1e-9);
  const auto backward = PressContact(state, 0, Vec2(-1, 0), 0.03, std::nullopt, hands);
  ASSERT_TRUE(backward.has_value());
  EXPECT_NEAR((*backward - Vec3(-0.045, 0.0, 0.04)).norm(), 0.0, 1e-9);
  // The supporting fingertip at (5, 0) cm, at the pusher's height: a sweep passing within two
  // radii and the clearance (2.3 cm) of it is taken, so the nearest clear points are
  // (2.5, +-2.5) cm.
  const auto beside = PressContact(state, 0, Vec2(1, 0), 0.03, Vec3(0.05, 0.0, 0.05), hands);
  ASSERT_TRUE(beside.has_value());
  EXPECT_NEAR(beside->x(), 0.025, 1e-9);
  EXPECT_NEAR(std::abs(beside->y()), 0.025, 1e-9);
  EXPECT_NEAR(beside->z(), 0.04, 1e-12);
  state.objects.resize(1);
  const auto alone = PressContact(state, 0, Vec2(0, 1), 0.03, std::nullopt, hands);
  ASSERT_TRUE(alone.has_value());
  EXPECT_NEAR((*alone - Vec3(0.0, 0.0, 0.04)).norm(), 0.0, 1e-9);
}

// The press point by its definition: every point of the grid tested in order, the first of the
// lowest score kept. PressContact skips the points an obstacle surely refuses and the columns
// that cannot beat the best point found.
std::optional<Vec3> PressContactByDefinition(const core::State& state, const Vec2& direction,
                                             double distance, const std::optional<Vec3>& supporter,
                                             const HandsConfig& hands) {
  const core::YawBox box = state.objects[0].Geometry();
  const core::OrientedRect rect = box.Footprint();
  const double r = hands.fingertip_radius_m, top = box.Top(), margin = 0.003;
  auto clear = [&](const Vec2& p, const Vec2& end) {
    for (int j = 1; j < state.size(); ++j) {
      const core::YawBox other = state.objects[j].Geometry();
      if (!state.objects[j].present || other.Top() <= top + core::kAboveToleranceM) continue;
      const core::RectFrame footprint(other.Footprint());
      if (footprint.Contains(p, r + margin)) return false;
      if (other.Bottom() < top + 2 * r + margin && footprint.SegmentIntersects(p, end, r + margin))
        return false;
    }
    return !(supporter && std::abs(supporter->z() - (top + r)) < 2 * r + margin &&
             core::PointSegmentDistance(supporter->head<2>(), p, end) < 2 * r + margin);
  };
  const double ax = std::max(0.0, rect.half_extent.x() - r);
  const double ay = std::max(0.0, rect.half_extent.y() - r);
  const int nx = 2 * static_cast<int>(std::ceil(ax / 0.005 - 1e-9));
  const int ny = 2 * static_cast<int>(std::ceil(ay / 0.005 - 1e-9));
  std::optional<Vec3> best;
  double best_score = 1e9;
  for (int ix = 0; ix <= nx; ++ix) {
    for (int iy = 0; iy <= ny; ++iy) {
      const double a = nx > 0 ? -ax + 2.0 * ax * ix / nx : 0.0;
      const double b = ny > 0 ? -ay + 2.0 * ay * iy / ny : 0.0;
      const Vec2 p(rect.center + a * rect.AxisX() + b * rect.AxisY());
      const Vec2 offset = p - rect.center;
      const double score = std::abs(offset.x() * direction.y() - offset.y() * direction.x()) +
                           0.25 * std::abs(offset.dot(direction));
      if (score < best_score && clear(p, p + distance * direction)) {
        best = Vec3(p.x(), p.y(), top);
        best_score = score;
      }
    }
  }
  return best;
}

TEST(PressContactTest, IsTheDefinitionsPointOnRandomPiles) {
  // Boxes over and beside a target, half of them axis-aligned on the 5 mm grid so that their
  // grown edges fall on grid points, where a skipped point would have to be exactly refused.
  // One target in five is 30-40 cm long, so a column has more than 64 rows.
  core::Rng rng(11);
  const HandsConfig hands;
  int pressed = 0, off_centre = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    core::State state;
    const bool aligned = trial % 2 == 0;
    const double yaw0 = aligned ? 0.0 : rng.Uniform(-1.6, 1.6);
    const double long_side = trial % 5 == 4 ? rng.Uniform(0.3, 0.4) : rng.Uniform(0.04, 0.2);
    state.objects.push_back(Box(0.0, 0.0, 0.02, rng.Uniform(0.04, 0.2), long_side, 0.04, yaw0));
    const int others = 1 + rng.UniformInt(5);
    for (int j = 0; j < others; ++j) {
      const double x = aligned ? 0.005 * (rng.UniformInt(41) - 20) : rng.Uniform(-0.1, 0.1);
      const double y = aligned ? 0.005 * (rng.UniformInt(41) - 20) : rng.Uniform(-0.1, 0.1);
      const double sx = aligned ? 0.01 * (2 + rng.UniformInt(10)) : rng.Uniform(0.02, 0.12);
      const double sy = aligned ? 0.01 * (2 + rng.UniformInt(10)) : rng.Uniform(0.02, 0.12);
      const double z = rng.Bernoulli(0.7) ? 0.06 : 0.02 + rng.Uniform(0.0, 0.06);
      state.objects.push_back(Box(x, y, z, sx, sy, 0.04, aligned ? 0.0 : rng.Uniform(-1.6, 1.6)));
    }
    const int d = rng.UniformInt(16);
    const Vec2 direction(std::cos(d * std::numbers::pi / 8), std::sin(d * std::numbers::pi / 8));
    const double distance = rng.Bernoulli(0.5) ? 0.03 : 0.06;
    std::optional<Vec3> supporter;
    if (rng.Bernoulli(0.3)) supporter = Vec3(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), 0.05);
    const auto fast = PressContact(state, 0, direction, distance, supporter, hands);
    const auto exact = PressContactByDefinition(state, direction, distance, supporter, hands);
    ASSERT_EQ(fast.has_value(), exact.has_value()) << "trial " << trial;
    if (!fast) continue;
    ++pressed;
    off_centre += (fast->head<2>() - state.objects[0].pos.head<2>()).norm() > 1e-9;
    // Bit for bit: the same point of the same grid.
    ASSERT_EQ(fast->x(), exact->x()) << "trial " << trial;
    ASSERT_EQ(fast->y(), exact->y()) << "trial " << trial;
    ASSERT_EQ(fast->z(), exact->z()) << "trial " << trial;
  }
  // The piles exercise the search, not only the centre or no press at all.
  EXPECT_GT(pressed, 1000);
  EXPECT_GT(off_centre, 500);
}

TEST(SupportContactTest, HoldsTheFaceTheSlideDragsTowardsAtItsLineOfAction) {
  // A 10 x 6 cm box at the origin. Dragged along +x, the supporter stops it at its +x face
  // (x = 5 cm) with its 1 cm fingertip 2 mm clear: centre at x = 5 + 1 + 0.2 cm, on the line
  // through the box's centre, at half the box's height.
  core::State state;
  state.objects = {Box(0.3, 0.0, 0.02, 0.08, 0.08, 0.04), Box(0.0, 0.0, 0.03, 0.10, 0.06, 0.06)};
  const HandsConfig hands;
  const auto contact = SupportContact(state, 1, Vec2(1, 0), hands);
  ASSERT_TRUE(contact.has_value());
  EXPECT_NEAR((contact->first - Vec3(0.062, 0.0, 0.03)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((contact->second - Vec2(1, 0)).norm(), 0.0, 1e-12);
  // A box standing against that face leaves no room there; along +y the +y face is free.
  state.objects[0] = Box(0.09, 0.0, 0.03, 0.06, 0.06, 0.06);
  const auto blocked = SupportContact(state, 1, Vec2(1, 0), hands);
  EXPECT_FALSE(blocked.has_value());
  const auto beside = SupportContact(state, 1, Vec2(0, 1), hands);
  ASSERT_TRUE(beside.has_value());
  EXPECT_NEAR(beside->first.y(), 0.03 + 0.01 + 0.002, 1e-12);
}

TEST(HandsTest, TheGripperClosesAcrossTheNarrowerSideThatFits) {
  const GripperConfig gripper;  // 14 cm opening, 1.5 cm clearance a side
  const auto narrow = NominalGraspPoseOf(Box(0.1, 0.2, 0.02, 0.08, 0.20, 0.04), gripper);
  ASSERT_TRUE(narrow.has_value());
  EXPECT_NEAR(narrow->opening_m, 0.08 + 0.03, 1e-12);
  EXPECT_NEAR(narrow->closing_yaw, 0.0, 1e-12);
  EXPECT_NEAR((narrow->center - Vec2(0.1, 0.2)).norm(), 0.0, 1e-12);
  // 12 cm across y fits (15 cm does not fit across x).
  const auto turned = NominalGraspPoseOf(Box(0, 0, 0.02, 0.15, 0.10, 0.04, 0.3), gripper);
  ASSERT_TRUE(turned.has_value());
  EXPECT_NEAR(turned->closing_yaw, 0.3 + 0.5 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(turned->opening_m, 0.13, 1e-12);
  // A board wider than the opening less the clearances both ways cannot be gripped.
  EXPECT_FALSE(NominalGraspPoseOf(Box(0, 0, 0.01, 0.20, 0.17, 0.02), gripper).has_value());
  // The pads reach 2 cm below the top, or 80 % of a thinner box.
  EXPECT_DOUBLE_EQ(PadDepth(gripper, 0.05), 0.02);
  EXPECT_DOUBLE_EQ(PadDepth(gripper, 0.015), 0.012);
}

TEST(HandsTest, TheFingerprintChangesWithEveryLengthOfTheHands) {
  const HandsConfig hands;
  EXPECT_EQ(Fingerprint(hands), Fingerprint(HandsConfig{}));
  HandsConfig wider = hands;
  wider.gripper.max_opening_m = 0.15;
  EXPECT_NE(Fingerprint(wider), Fingerprint(hands));
  HandsConfig finger = hands;
  finger.fingertip_radius_m = 0.012;
  EXPECT_NE(Fingerprint(finger), Fingerprint(hands));
}

TEST(GraspRuleTest, GraspableAboveTheThresholdAndBelowTheOcclusionLimit) {
  const GraspRule rule;  // 0.5 and 0.1
  EXPECT_TRUE(rule.Graspable(0.51, 0.0));
  EXPECT_FALSE(rule.Graspable(0.5, 0.0));
  EXPECT_FALSE(rule.Graspable(0.9, 0.1));
  EXPECT_TRUE(rule.Graspable(0.9, 0.09));
}

TEST(SupportGraphTest, ABoardOnABlockTipsWhenItsCounterweightGoes) {
  // A 20 cm board rests on a 6 cm block (contact x in [-0.03, 0.03]); two 10 cm tall boxes
  // stand on its ends at x = +-0.07. Volumes: board 400 cm^3, each box 360 cm^3. Without one
  // box the load's centre is 0.07 * 360 / 760 = 3.3 cm from the middle, 3 mm past the edge.
  const SupportTolerances tolerances;
  const core::State pile{
      {Box(0.20, 0.0, 0.02, 0.08, 0.08, 0.04), Box(0.0, 0.0, 0.02, 0.06, 0.10, 0.04),
       Box(0.0, 0.0, 0.05, 0.20, 0.10, 0.02), Box(-0.07, 0.0, 0.11, 0.06, 0.06, 0.10),
       Box(0.07, 0.0, 0.11, 0.06, 0.06, 0.10)}};
  EXPECT_TRUE(RestsOn(pile, 2, 1, tolerances));
  EXPECT_TRUE(RestsOn(pile, 3, 2, tolerances));
  EXPECT_FALSE(RestsOn(pile, 2, 3, tolerances));
  EXPECT_FALSE(RestsOn(pile, 0, 1, tolerances));  // side by side on the table
  EXPECT_EQ(LoadedSupportMargin(pile, 1, tolerances), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(LoadedSupportMargin(pile, 2, tolerances), 0.03, 1e-9);
  core::State without = pile;
  without.objects[3].present = false;
  EXPECT_NEAR(LoadedSupportMargin(without, 2, tolerances), 0.03 - 0.07 * 360.0 / 760.0, 1e-9);
  EXPECT_TRUE(BroughtPastTippingLine(pile, without, 2, 0.0, tolerances));
  EXPECT_EQ(ToppledByRemoving(pile, 3, tolerances), std::vector<int>{2});
  // Box 3 lies over the target's footprint only when it is moved there.
  EXPECT_FALSE(LiesAboveTarget(pile, 3));
  core::State over = pile;
  over.objects[3].pos.x() = 0.20;
  EXPECT_TRUE(LiesAboveTarget(over, 3));
}

TEST(SupportGraphTest, ABoxRestsOnAnotherWithinTheGapOverMoreThanTheOverlap) {
  // A 10 cm cube on the table and a 6 cm box whose bottom is at its top (z = 0.10).
  const SupportTolerances tolerances;  // 6 mm gap, 1 cm^2 overlap
  const core::ObjectState lower = Box(0.0, 0.0, 0.05, 0.10, 0.10, 0.10);
  core::ObjectState upper = Box(0.02, 0.0, 0.13, 0.06, 0.06, 0.06);
  EXPECT_TRUE(RestsOn(upper.Geometry(), lower.Geometry(), tolerances));
  EXPECT_FALSE(RestsOn(lower.Geometry(), upper.Geometry(), tolerances));
  // 5 mm above the top still rests (measured states float or sink a little); 7 mm does not.
  upper.pos.z() = 0.135;
  EXPECT_TRUE(RestsOn(upper.Geometry(), lower.Geometry(), tolerances));
  upper.pos.z() = 0.137;
  EXPECT_FALSE(RestsOn(upper.Geometry(), lower.Geometry(), tolerances));
  // Over the edge by a strip: x in [0.04, 0.05] is 1 cm x 6 cm = 6 cm^2 on it; moved so that
  // only 0.1 cm x 6 cm = 0.6 cm^2 overlaps, below the 1 cm^2 a box rests on.
  upper.pos.z() = 0.13;
  upper.pos.x() = 0.07;
  EXPECT_NEAR(core::RectOverlapArea(upper.Geometry().Footprint(), lower.Geometry().Footprint()),
              6e-4, 1e-12);
  EXPECT_TRUE(
      SharesRestingArea(upper.Geometry().Footprint(), lower.Geometry().Footprint(), tolerances));
  upper.pos.x() = 0.079;
  EXPECT_FALSE(
      SharesRestingArea(upper.Geometry().Footprint(), lower.Geometry().Footprint(), tolerances));
  EXPECT_FALSE(RestsOn(upper.Geometry(), lower.Geometry(), tolerances));
  // In a state: absent boxes and a box on itself rest on nothing.
  core::State pile{{lower, Box(0.02, 0.0, 0.13, 0.06, 0.06, 0.06)}};
  EXPECT_TRUE(RestsOn(pile, 1, 0, tolerances));
  EXPECT_FALSE(RestsOn(pile, 0, 0, tolerances));
  pile.objects[0].present = false;
  EXPECT_FALSE(RestsOn(pile, 1, 0, tolerances));
}

TEST(CollapseRuleTest, ABoxCollapsesWhenItTiltsDropsOrLeavesTheTable) {
  const CollapseRule rule;  // 15 degrees, 1 cm
  const core::Table table;  // 0.60 x 0.50 m
  const core::ObjectState before = Box(0.1, 0.1, 0.07, 0.05, 0.05, 0.05);
  core::ObjectState after = before;
  after.pos.x() += 0.05;  // slid along: no collapse
  EXPECT_FALSE(rule.Collapsed(before, after, 0.0, table));
  EXPECT_FALSE(rule.Collapsed(before, after, 14.9, table));
  EXPECT_TRUE(rule.Collapsed(before, after, 15.1, table));
  after.pos.z() -= 0.009;
  EXPECT_FALSE(rule.Collapsed(before, after, 0.0, table));
  after.pos.z() -= 0.002;  // 1.1 cm down
  EXPECT_TRUE(rule.Collapsed(before, after, 0.0, table));
  // Its centre past the table's edge (x = 0.30), or below its top.
  after = before;
  after.pos.x() = 0.29;
  EXPECT_FALSE(rule.Collapsed(before, after, 0.0, table));
  after.pos.x() = 0.31;
  EXPECT_TRUE(rule.Collapsed(before, after, 0.0, table));
  // The same place on a wider table is on it.
  EXPECT_FALSE(rule.Collapsed(before, after, 0.0, core::Table{core::Vec2(0.8, 0.5)}));
}

}  // namespace
}  // namespace clutterpick::cell
