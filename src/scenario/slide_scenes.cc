#include "clutterpick/scenario/slide_scenes.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "clutterpick/core/state.h"

namespace clutterpick::scenario {

namespace {

// Values rounded as a scene file holds them (0.1 mm, 1 mm for sizes, 1e-4 rad, 1 g), before the
// checks, so that what is saved is what was found stable.
double Round(double x, double scale) { return std::round(x * scale) / scale; }

core::Box MakeBox(const std::string& id, const core::Vec3& size, double mass) {
  core::Box box;
  box.id = id;
  for (int a = 0; a < 3; ++a) box.size[a] = Round(size[a], 1e3);
  box.mass = Round(mass, 1e3);
  return box;
}

// Cardboard with contents, as the random piles' boxes.
double MassOf(const core::Vec3& size) { return std::clamp(600.0 * size.prod(), 0.05, 1.0); }

// The least share of the target's top the boxes over it cover, so that it is not graspable
// before anything moves (the grasp rule allows 10%).
constexpr double kMinOcclusion = 0.15;
// What the boxes side by side over the target's edge still cover with any one of them gone.
constexpr double kMinOcclusionLeft = 0.12;
// The most of the neighbour's top the boxes on it may cover.
constexpr double kMaxNeighbourOcclusion = 0.7;

// The pile in its own frame: the target's centre at x < 0, the neighbour's at x > 0, the gap
// between them centred on x = 0; every box's pos.z the height of its centre.
struct LocalPile {
  std::vector<core::Box> boxes;  // the target first, then the neighbour
};

LocalPile DrawLocal(SlideFamily family, core::Rng& rng) {
  LocalPile pile;
  const double h = Round(rng.Uniform(0.03, 0.05), 1e3);
  const double gap = Round(rng.Uniform(0.004, 0.012), 1e4);
  core::Box target = MakeBox("t", {rng.Uniform(0.09, 0.12), rng.Uniform(0.08, 0.11), h}, 0.2);
  // Under a board, a longer neighbour, so that its far end shows beyond the board.
  const double neighbour_length =
      family == SlideFamily::kBoard ? rng.Uniform(0.15, 0.19) : rng.Uniform(0.09, 0.12);
  core::Box neighbour =
      MakeBox("n", {neighbour_length, target.size.y() + rng.Uniform(0.0, 0.03), h}, 0.25);
  target.pos = {-0.5 * gap - 0.5 * target.size.x(), 0.0, 0.5 * h};
  neighbour.pos = {0.5 * gap + 0.5 * neighbour.size.x(), rng.Uniform(-0.01, 0.01), 0.5 * h};
  const double target_edge = -0.5 * gap;  // the target's side facing the neighbour
  const double neighbour_edge = 0.5 * gap;
  pile.boxes = {target, neighbour};

  // A box across the gap: `overlap` of it over the target, its centre over the neighbour.
  auto across = [&](const std::string& id, const core::Vec3& size, double overlap, double y,
                    double z_bottom, double mass) {
    // Long enough that its centre lies 1.2 cm inside the neighbour.
    core::Vec3 sized = size;
    sized.x() = std::max(size.x(), 2.0 * (overlap + gap + 0.012));
    core::Box box = MakeBox(id, sized, mass);
    box.pos = {target_edge - overlap + 0.5 * box.size.x(), y, z_bottom + 0.5 * box.size.z()};
    return box;
  };
  switch (family) {
    case SlideFamily::kBoard: {
      // Too wide for the jaws either way; its centre 0.8 to 2 cm inside the neighbour, so
      // that a slide dragging it by a centimetre or two tips it, and over the target by at
      // least 3 cm, leaving 2.5 cm of the target's top in view to press on.
      const core::Vec3 size{rng.Uniform(0.15, 0.18), rng.Uniform(0.15, 0.18),
                            rng.Uniform(0.015, 0.03)};
      core::Box board = MakeBox("b", size, 0.3);
      board.pos = {neighbour_edge + rng.Uniform(0.008, 0.02), rng.Uniform(-0.01, 0.01),
                   h + 0.5 * board.size.z()};
      const double overlap = target_edge - (board.pos.x() - 0.5 * board.size.x());
      if (overlap < 0.03 || overlap > target.size.x() - 0.025) return {};
      pile.boxes.push_back(board);
      break;
    }
    case SlideFamily::kEdge: {
      // Two or three side by side along the gap, spread over the target's side, each 3 to 5 cm
      // wide with 4 mm between them.
      const double span = target.size.y();
      const int count = span / 3.0 - 0.004 >= 0.03 && rng.Bernoulli(0.5) ? 3 : 2;
      for (int k = 0; k < count; ++k) {
        const double width = rng.Uniform(0.03, std::min(0.05, span / count - 0.004));
        const core::Vec3 size{rng.Uniform(0.06, 0.08), width, rng.Uniform(0.02, 0.05)};
        const double slot = span / count;
        const double y = -0.5 * span + (k + 0.5) * slot + rng.Uniform(-0.002, 0.002);
        pile.boxes.push_back(
            across(fmt::format("e{}", k + 1), size, rng.Uniform(0.02, 0.035), y, h, MassOf(size)));
      }
      break;
    }
    case SlideFamily::kStack: {
      // The lower box's centre 0.5 to 1.5 cm inside the neighbour, the upper one's over it.
      const core::Vec3 lower_size{rng.Uniform(0.07, 0.10), rng.Uniform(0.06, 0.09),
                                  rng.Uniform(0.02, 0.04)};
      core::Box lower = MakeBox("s1", lower_size, 1.0);
      lower.mass = Round(MassOf(lower.size), 1e3);
      lower.pos = {neighbour_edge + rng.Uniform(0.005, 0.015), rng.Uniform(-0.01, 0.01),
                   h + 0.5 * lower.size.z()};
      if (target_edge - (lower.pos.x() - 0.5 * lower.size.x()) < 0.02) return {};
      pile.boxes.push_back(lower);
      const core::Vec3 upper_size{rng.Uniform(0.04, 0.07), rng.Uniform(0.04, 0.07),
                                  rng.Uniform(0.02, 0.05)};
      core::Box upper = MakeBox("s2", upper_size, 1.0);
      upper.mass = Round(MassOf(upper.size), 1e3);
      upper.pos = {lower.pos.x() + rng.Uniform(0.0, 0.01), lower.pos.y() + rng.Uniform(-0.01, 0.01),
                   lower.pos.z() + 0.5 * lower.size.z() + 0.5 * upper.size.z()};
      pile.boxes.push_back(upper);
      break;
    }
  }
  return pile;
}

// Whether the footprint of `box` keeps `clearance` from every box of `scene`.
bool Clear(const core::Scene& scene, const core::Box& box, double clearance) {
  core::OrientedRect grown = box.Geometry().Footprint();
  grown.half_extent += core::Vec2::Constant(clearance);
  return std::none_of(scene.objects.begin(), scene.objects.end(), [&](const core::Box& other) {
    return core::RectOverlapArea(grown, other.Geometry().Footprint()) > 0.0;
  });
}

}  // namespace

std::string SlideFamilyName(SlideFamily family) {
  switch (family) {
    case SlideFamily::kBoard:
      return "board";
    case SlideFamily::kEdge:
      return "edge";
    case SlideFamily::kStack:
      return "stack";
  }
  return "?";
}

core::Scene SlidePile(SlideFamily family, const PileConfig& config, core::Rng& rng,
                      const std::string& name) {
  const double pi = std::numbers::pi;
  for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
    const LocalPile local = DrawLocal(family, rng);
    if (local.boxes.empty()) continue;  // the draw does not make the family's pile
    core::Scene scene;
    scene.name = name;
    scene.target = "t";
    // Turned and moved as a whole.
    const double turn = rng.Uniform(-pi, pi);
    const core::Vec2 offset(rng.Uniform(-0.06, 0.06), rng.Uniform(-0.04, 0.04));
    const double c = std::cos(turn), s = std::sin(turn);
    bool on_table = true;
    for (core::Box box : local.boxes) {
      const core::Vec2 p = box.pos.head<2>();
      box.pos.x() = Round(offset.x() + c * p.x() - s * p.y(), 1e4);
      box.pos.y() = Round(offset.y() + s * p.x() + c * p.y(), 1e4);
      box.pos.z() = Round(box.pos.z(), 1e4);
      box.yaw = Round(std::remainder(turn, pi), 1e4);
      on_table = on_table && scene.table.Holds(box.Geometry().Footprint(), 0.01);
      scene.objects.push_back(box);
    }
    if (!on_table) continue;
    const core::State state = core::StateFromScene(scene);
    if (core::OcclusionRatio(state) < kMinOcclusion) continue;
    // Side by side, no one box is enough: taken away alone, the others still cover the target.
    bool each_needed = true;
    for (int k = 2; k < state.size() && family == SlideFamily::kEdge; ++k) {
      core::State without = state;
      without.objects[k].present = false;
      each_needed = each_needed && core::OcclusionRatio(without) >= kMinOcclusionLeft;
    }
    if (!each_needed) continue;
    // The camera sees what holds the boxes up: the belief holds only boxes it sees, and would
    // take a board over a hidden neighbour for one resting on the target alone.
    if (core::OcclusionRatio(state, 1) > kMaxNeighbourOcclusion) continue;
    // The rest of the clutter: loose boxes at least 4 cm from everything.
    const int loose = rng.UniformInt(3);
    for (int k = 0, tries = 0; k < loose && tries < 50; ++tries) {
      const core::Vec3 size{rng.Uniform(0.04, 0.08), rng.Uniform(0.04, 0.08),
                            rng.Uniform(0.02, 0.08)};
      core::Box box = MakeBox(fmt::format("d{}", k + 1), size, MassOf(size));
      box.pos = {Round(rng.Uniform(-0.25, 0.25), 1e4), Round(rng.Uniform(-0.2, 0.2), 1e4),
                 Round(0.5 * box.size.z(), 1e4)};
      box.yaw = Round(rng.Uniform(-0.5 * pi, 0.5 * pi), 1e4);
      if (!scene.table.Holds(box.Geometry().Footprint(), 0.01) || !Clear(scene, box, 0.04))
        continue;
      scene.objects.push_back(box);
      ++k;
    }
    if (RestsAsWritten(scene, config)) return scene;
  }
  throw std::runtime_error(fmt::format("no stable {} slide pile found in {} attempts",
                                       SlideFamilyName(family), config.max_attempts));
}

}  // namespace clutterpick::scenario
