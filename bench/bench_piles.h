#pragma once

// The pile every benchmark measures on.
#include <stdexcept>
#include <string>
#include <vector>

#include "clutterpick/core/scene.h"
#include "clutterpick/scenario/scene_generator.h"

namespace clutterpick::bench {

// A fixed, stable 10-box pile: pattern 9 (a tower on the target) with five more boxes around,
// two of them stacked.
inline const core::Scene& TenBoxPile() {
  static const core::Scene scene = [] {
    core::Scene pile = core::LoadScene(CLUTTERPICK_SOURCE_DIR "/scenes/pattern09.json");
    pile.name = "bench10";
    const double extra[5][6] = {{0.18, 0.10, 0.08, 0.08, 0.04, 0.0},
                                {0.18, -0.10, 0.08, 0.08, 0.04, 0.0},
                                {0.18, 0.10, 0.06, 0.06, 0.03, 0.3},
                                {-0.20, -0.15, 0.10, 0.06, 0.05, 0.2},
                                {0.18, -0.10, 0.05, 0.05, 0.03, -0.4}};
    for (int k = 0; k < 5; ++k) {
      core::Box box;
      box.id = "x" + std::to_string(k);
      box.pos = {extra[k][0], extra[k][1], 0.0};
      box.size = {extra[k][2], extra[k][3], extra[k][4]};
      box.yaw = extra[k][5];
      pile.objects.push_back(box);
    }
    std::vector<int> order(pile.objects.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    scenario::DropBoxes(pile, order);
    core::ValidateSceneGeometry(pile, pile.name);
    if (!scenario::CheckStability(pile).stable)
      throw std::runtime_error("the 10-box bench pile is unstable");
    return pile;
  }();
  return scene;
}

}  // namespace clutterpick::bench
