#include "clutterpick/core/scene.h"

#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "clutterpick/core/action.h"
#include "clutterpick/core/error.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"

namespace clutterpick::core {
namespace {

const std::string kValid = R"({
  "format": "clutterpick.scene/1", "name": "two_stack", "target": "t",
  "objects": [
    {"id": "t",  "size": [0.12, 0.08, 0.04], "pos": [0.00, 0.00, 0.020]},
    {"id": "b1", "size": [0.10, 0.10, 0.05], "pos": [0.03, 0.00, 0.065], "yaw": 0.3,
     "mass": 0.25, "friction": 0.6}
  ]})";

// The valid scene with one substring replaced.
std::string With(const std::string& from, const std::string& to) {
  std::string text = kValid;
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(SceneTest, ParsesFieldsAndDefaults) {
  const Scene scene = ParseScene(kValid, "inline");
  EXPECT_EQ(scene.name, "two_stack");
  ASSERT_EQ(scene.objects.size(), 2u);
  EXPECT_EQ(scene.objects[0].mass, 0.2);
  EXPECT_EQ(scene.objects[0].friction, 0.5);
  EXPECT_EQ(scene.objects[0].yaw, 0.0);
  EXPECT_EQ(scene.objects[1].mass, 0.25);
  EXPECT_EQ(scene.table.size, Vec2(0.60, 0.50));
  EXPECT_EQ(scene.TargetIndex(), 0);
}

TEST(SceneTest, SavedAndLoadedAgainIsIdentical) {
  const Scene scene = ParseScene(kValid, "inline");
  const std::filesystem::path file = std::filesystem::path(testing::TempDir()) / "round_trip.json";
  SaveScene(scene, file);
  const Scene again = LoadScene(file);
  EXPECT_EQ(again, scene);
  EXPECT_EQ(DumpScene(again), DumpScene(scene));
}

struct BadScene {
  std::string text;
  std::string path;     // the JSON path the error must name
  std::string problem;  // a fragment of the problem it must state
};

void PrintTo(const BadScene& bad, std::ostream* os) {
  *os << "path \"" << bad.path << "\": " << bad.problem;
}

class BadSceneTest : public testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, IsRejectedNamingThePath) {
  const BadScene& bad = GetParam();
  try {
    ParseScene(bad.text, "bad.json");
    FAIL() << "accepted: " << bad.text;
  } catch (const InputError& error) {
    EXPECT_EQ(error.source(), "bad.json");
    EXPECT_EQ(error.path(), bad.path) << error.what();
    EXPECT_NE(error.problem().find(bad.problem), std::string::npos) << error.what();
    EXPECT_EQ(std::string(error.what()).find('\n'), std::string::npos) << "not one line";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Rules, BadSceneTest,
    testing::Values(
        BadScene{"{\"format\": ", "", "invalid JSON: parse error at line 1, column 12"},
        BadScene{"{}", "", "expected a scene object"}, BadScene{"[1, 2]", "", "expected an object"},
        BadScene{With("clutterpick.scene/1", "clutterpick.scene/2"), "format",
                 "expected \"clutterpick.scene/1\""},
        BadScene{With("\"format\": \"clutterpick.scene/1\",", ""), "format", "missing"},
        BadScene{With("\"target\": \"t\"", "\"target\": \"zz\""), "target", "not the id"},
        BadScene{With("\"target\": \"t\",", ""), "target", "missing"},
        BadScene{With("\"name\"", "\"colour\""), "colour", "unknown key"},
        BadScene{With("\"mass\": 0.25", "\"mass\": 0.25, \"color\": 1"), "objects[1].color",
                 "unknown key"},
        BadScene{With("[0.10, 0.10, 0.05]", "[0.10, -0.10, 0.05]"), "objects[1].size[1]",
                 "[0.01, 0.4]"},
        BadScene{With("[0.10, 0.10, 0.05]", "[0.10, 0.10, 5.0]"), "objects[1].size[2]",
                 "[0.01, 0.4]"},
        BadScene{With("[0.10, 0.10, 0.05]", "[0.10, 0.10]"), "objects[1].size", "array of 3"},
        BadScene{With("[0.10, 0.10, 0.05]", "[0.10, \"a\", 0.05]"), "objects[1].size[1]",
                 "got string"},
        BadScene{With("\"yaw\": 0.3", "\"yaw\": 1e999"), "", "out of range"},
        BadScene{With("\"yaw\": 0.3", "\"yaw\": NaN"), "", "invalid JSON"},
        BadScene{With("\"mass\": 0.25", "\"mass\": 0"), "objects[1].mass", "[0.001, 50]"},
        BadScene{With("\"friction\": 0.6", "\"friction\": true"), "objects[1].friction",
                 "got boolean"},
        BadScene{With("\"id\": \"b1\"", "\"id\": \"t\""), "objects[1].id", "duplicate"},
        BadScene{With("\"id\": \"b1\", ", ""), "objects[1]", "missing required key \"id\""},
        BadScene{With("[0.03, 0.00, 0.065]", "[0.28, 0.00, 0.065]"), "objects[1].pos", "outside"},
        BadScene{With("[0.03, 0.00, 0.065]", "[0.03, 0.00, 0.055]"), "objects[1]",
                 "interpenetrates objects[0]"},
        BadScene{With("[0.00, 0.00, 0.020]", "[0.00, 0.00, 0.010]"), "objects[0].pos[2]",
                 "below the table"},
        BadScene{With("\"objects\": [", "\"objects\": [], \"x\": ["), "x", "unknown key"},
        BadScene{"{\"format\": \"clutterpick.scene/1\", \"target\": \"t\", \"objects\": []}",
                 "objects", "1 to 16"}));

TEST(SceneTest, SmallInterpenetrationIsTolerated) {
  // 1.5 mm of overlap is within the 2 mm an approximate file may have.
  EXPECT_NO_THROW(ParseScene(With("[0.03, 0.00, 0.065]", "[0.03, 0.00, 0.0635]"), "ok.json"));
}

TEST(SceneTest, ADocumentNestedDeeperThanAnySceneIsOneClearError) {
  // 100 000 brackets deep, balanced: once a stack overflow in the error path.
  for (const std::string& inner : {std::string(100000, '[') + std::string(100000, ']'),
                                   "{\"format\": \"clutterpick.scene/1\", \"objects\": " +
                                       std::string(100000, '[') + std::string(100000, ']') + "}"}) {
    try {
      ParseScene(inner, "deep.json");
      FAIL() << "accepted";
    } catch (const InputError& error) {
      EXPECT_EQ(error.source(), "deep.json");
      EXPECT_NE(error.problem().find("nested deeper than"), std::string::npos) << error.what();
    }
  }
}

TEST(SceneTest, MissingFileIsAnInputError) {
  EXPECT_THROW(LoadScene("/nonexistent/scene.json"), InputError);
}

TEST(StateTest, TargetComesFirstWhereverItIsInTheFile) {
  Scene scene = ParseScene(With("\"target\": \"t\"", "\"target\": \"b1\""), "inline");
  const State state = StateFromScene(scene);
  EXPECT_EQ(state.objects[0].size, Vec3(0.10, 0.10, 0.05));
  EXPECT_EQ(TargetFirstOrder(scene), (std::vector<int>{1, 0}));
}

TEST(StateTest, OcclusionRatioIsTheCoveredFractionOfTheTop) {
  // Target 0.12 x 0.08 at the origin; a 0.06 x 0.06 box above it centred at x = 0.06 covers
  // [0.03, 0.06] x [-0.03, 0.03] of the top: 0.03 * 0.06 / (0.12 * 0.08) = 0.1875.
  State state;
  state.objects.push_back({Vec3(0, 0, 0.02), 0.0, Vec3(0.12, 0.08, 0.04), true});
  state.objects.push_back({Vec3(0.06, 0, 0.06), 0.0, Vec3(0.06, 0.06, 0.04), true});
  EXPECT_NEAR(OcclusionRatio(state), 0.1875, 1e-12);
  // A box beside the target at the same height hides nothing; a removed one neither.
  state.objects.push_back({Vec3(-0.10, 0, 0.02), 0.0, Vec3(0.08, 0.08, 0.04), true});
  EXPECT_NEAR(OcclusionRatio(state), 0.1875, 1e-12);
  state.objects[1].present = false;
  EXPECT_NEAR(OcclusionRatio(state), 0.0, 1e-12);
}

TEST(StateTest, ShiftedOcclusionRatiosAreThoseOfTheMovedStates) {
  // Boxes strewn over and around the target at random heights; the target moved alone by each
  // of 16 shifts, its occlusion computed from the moved state. The shifted ratios are computed
  // in the target's frame, so they agree to rounding, not bit for bit.
  Rng rng(5);
  int partly = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    State state;
    state.objects.push_back(
        {Vec3(0, 0, 0.02), rng.Uniform(-1.5, 1.5), Vec3(0.12, 0.08, 0.04), true});
    const int others = 1 + rng.UniformInt(6);
    for (int k = 0; k < others; ++k) {
      state.objects.push_back(
          {Vec3(rng.Uniform(-0.15, 0.15), rng.Uniform(-0.15, 0.15), rng.Uniform(0.0, 0.1)),
           rng.Uniform(-1.5, 1.5), Vec3(rng.Uniform(0.03, 0.12), rng.Uniform(0.03, 0.12), 0.04),
           rng.Bernoulli(0.9)});
    }
    Vec2 shifts[16];
    double ratios[16];
    for (int d = 0; d < 16; ++d) shifts[d] = rng.Uniform(0.0, 0.1) * SlideDirectionVector(d);
    ShiftedOcclusionRatios(state, 0, shifts, 16, ratios);
    for (int d = 0; d < 16; ++d) {
      State moved = state;
      moved.objects[0].pos.head<2>() = state.objects[0].pos.head<2>() + shifts[d];
      const double exact = OcclusionRatio(moved);
      ASSERT_NEAR(ratios[d], exact, 1e-12) << trial << " " << d;
      partly += exact > 0.0 && exact < 1.0;
    }
  }
  // Most shifts leave the target partly covered, by one box or several.
  EXPECT_GT(partly, 10000);
}

TEST(TableTest, HoldsAFootprintWhoseCornersAreAllOnIt) {
  const Table table;  // 0.60 x 0.50 m: x in [-0.30, 0.30], y in [-0.25, 0.25]
  const OrientedRect square{Vec2(0.25, 0.0), 0.0, Vec2(0.05, 0.05)};  // reaches x = 0.30
  EXPECT_TRUE(table.Holds(square));
  EXPECT_FALSE(table.Holds(square, 0.005));  // not 5 mm inside the edge
  EXPECT_TRUE(table.Holds({Vec2(0.245, 0.0), 0.0, Vec2(0.05, 0.05)}, 0.005));
  // Turned 45 degrees its corner reaches 0.25 + 0.05 sqrt 2 = 0.3207: off, unless the margin
  // lets it reach 2.1 cm over the edge.
  const OrientedRect diamond{Vec2(0.25, 0.0), std::numbers::pi / 4, Vec2(0.05, 0.05)};
  EXPECT_FALSE(table.Holds(diamond));
  EXPECT_TRUE(table.Holds(diamond, -0.021));
  EXPECT_FALSE(table.Holds(diamond, -0.020));
  // The table's own size decides, not the default one.
  EXPECT_TRUE((Table{Vec2(0.8, 0.6)}).Holds(diamond));
  EXPECT_FALSE((Table{Vec2(0.8, 0.6)}).Holds({Vec2(0.0, 0.28), 0.0, Vec2(0.05, 0.05)}));
}

}  // namespace
}  // namespace clutterpick::core
