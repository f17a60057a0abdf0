// The cell's geometry against hand-computed answers: where the hands meet a box, the gripper's
// pose and pads, and the support graph of a pile.
#include "clutterpick/cell/cell.h"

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

}  // namespace
}  // namespace clutterpick::cell
