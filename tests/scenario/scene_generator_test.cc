#include "clutterpick/scenario/scene_generator.h"

#include <gtest/gtest.h>

#include "clutterpick/core/error.h"
#include "clutterpick/core/state.h"
#include "clutterpick/scenario/scripted_slide.h"

namespace clutterpick::scenario {
namespace {

TEST(SceneGeneratorTest, RandomPilesAreValidStableAndReproducible) {
  const PileConfig config;
  int stacked_boxes = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    core::Rng rng(seed);
    const core::Scene scene = RandomPile(config, rng, "pile");
    core::Rng again(seed);
    EXPECT_EQ(core::DumpScene(RandomPile(config, again, "pile")), core::DumpScene(scene));
    EXPECT_GE(static_cast<int>(scene.objects.size()), config.min_boxes);
    EXPECT_LE(static_cast<int>(scene.objects.size()), config.max_boxes);
    EXPECT_NO_THROW(core::ParseScene(core::DumpScene(scene), "generated"));
    EXPECT_TRUE(CheckStability(scene).stable);
    for (const core::Box& box : scene.objects)
      stacked_boxes += box.pos.z() - 0.5 * box.size.z() > 0.005;
  }
  EXPECT_GT(stacked_boxes, 0) << "no pile had a stacked box";
}

TEST(SceneGeneratorTest, PerturbationsKeepTheBoxesAndStayWithinTheirBounds) {
  core::Scene base;
  base.name = "base";
  base.target = "t";
  core::Box t;
  t.id = "t";
  t.size = {0.12, 0.08, 0.03};
  t.pos = {0, 0, 0.015};
  core::Box b = t;
  b.id = "b";
  b.size = {0.06, 0.06, 0.03};
  b.pos = {0.02, 0, 0.045};
  base.objects = {t, b};
  core::Rng rng(4);
  const core::Scene scene = PerturbScene(base, 0.01, 0.1, rng, "perturbed");
  ASSERT_EQ(scene.objects.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(scene.objects[i].id, base.objects[i].id);
    EXPECT_EQ(scene.objects[i].size, base.objects[i].size);
    EXPECT_LE(std::abs(scene.objects[i].pos.x() - base.objects[i].pos.x()), 0.01 + 1e-4);
    EXPECT_LE(std::abs(scene.objects[i].yaw - base.objects[i].yaw), 0.1 + 1e-4);
  }
  // The box on top was put down onto the target again.
  EXPECT_NEAR(scene.objects[1].pos.z(), 0.045, 1e-4);
}

TEST(ScriptedSlideTest, SupportsTheBoxOnTheTargetAndUncoversIt) {
  core::State state;
  state.objects.push_back({{0, 0, 0.015}, 0.0, {0.12, 0.08, 0.03}, true});
  state.objects.push_back({{0.05, 0, 0.045}, 0.0, {0.06, 0.06, 0.03}, true});     // on the +x end
  state.objects.push_back({{-0.12, 0.1, 0.015}, 0.0, {0.05, 0.05, 0.03}, true});  // aside
  const std::vector<core::Slide> slides = ScriptedSupportedSlides(state);
  ASSERT_EQ(slides.size(), 16u);
  EXPECT_EQ(slides[0].support, 1);
  EXPECT_EQ(slides[0].direction, 8);   // straight away from it, along -x
  EXPECT_EQ(slides[15].direction, 0);  // straight into it uncovers least
}

}  // namespace
}  // namespace clutterpick::scenario
