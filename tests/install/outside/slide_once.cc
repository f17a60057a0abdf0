// Settles a scene and slides its target 3 cm along +x with nothing held: what a user's own
// program does with the installed library.
#include <cstdio>

#include "clutterpick/core/action.h"
#include "clutterpick/core/error.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/world/world.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: slide_once SCENE.json\n");
    return 2;
  }
  using namespace clutterpick;
  try {
    world::World world(core::LoadScene(argv[1]));
    world.Settle();
    const world::ActionResult result = world.Execute(core::Slide{0, 0.03, core::kNoSupport});
    std::printf("slide ok %d, target moved %.1f mm, others %.1f mm\n", result.ok ? 1 : 0,
                1e3 * result.translation_m[0], 1e3 * result.moving_amount_m);
    return result.ok ? 0 : 1;
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "slide_once: %s\n", e.what());
    return 2;
  }
}
