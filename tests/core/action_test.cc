#include "clutterpick/core/action.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "clutterpick/core/error.h"

namespace clutterpick::core {
namespace {

const std::vector<std::string> kIds = {"t", "b1", "b2"};

TEST(ActionTest, DirectionsAreMultiplesOf22AndAHalfDegrees) {
  EXPECT_NEAR(SlideDirectionVector(0).x(), 1.0, 1e-12);
  EXPECT_NEAR(SlideDirectionVector(4).y(), 1.0, 1e-12);
  EXPECT_NEAR(SlideDirectionVector(8).x(), -1.0, 1e-12);
  EXPECT_NEAR(SlideDirectionVector(2).x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(SlideDirectionVector(2).y(), std::sqrt(0.5), 1e-12);
}

TEST(ActionTest, EveryDirectionsVectorAndAngleAreItsTurnOfTheTable) {
  // The 16 directions come from a table, others are computed: both are k * 22.5 degrees.
  for (int k = -3; k <= 19; ++k) {
    const double angle = k * std::numbers::pi / 8.0;
    const Vec2 v = SlideDirectionVector(k);
    EXPECT_NEAR(v.x(), std::cos(angle), 1e-15) << k;
    EXPECT_NEAR(v.y(), std::sin(angle), 1e-15) << k;
    EXPECT_NEAR(std::remainder(SlideDirectionAngle(k) - angle, 2.0 * std::numbers::pi), 0.0, 1e-12)
        << k;
    EXPECT_LE(std::abs(SlideDirectionAngle(k)), std::numbers::pi) << k;
  }
}

TEST(ActionTest, TextFormRoundTrips) {
  for (const Action& action : {Action(Slide{3, 0.03, 2}), Action(Slide{15, 0.05, kNoSupport}),
                               Action(Remove{1}), Action(Grasp{})}) {
    EXPECT_EQ(ParseAction(FormatAction(action, kIds), kIds, "test"), action);
  }
  EXPECT_EQ(FormatAction(Slide{3, 0.03, 2}, kIds), "slide 3 0.03 b2");
}

TEST(ActionTest, BadTextIsRejectedWithTheOffendingText) {
  for (const std::string bad :
       {"", "slide", "slide 16 0.03", "slide -1 0.03", "slide 2x 0.03", "slide 2 0", "slide 2 nan",
        "slide 2 0.03 zz", "slide 2 0.03 t", "remove t", "remove", "grasp now", "push 3"}) {
    try {
      ParseAction(bad, kIds, "--do");
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const InputError& error) {
      EXPECT_EQ(error.source(), "--do");
      EXPECT_EQ(error.path(), bad);
    }
  }
}

}  // namespace
}  // namespace clutterpick::core
