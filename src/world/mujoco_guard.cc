#include "mujoco_guard.h"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include <mujoco/mujoco.h>

namespace clutterpick::world {

namespace {

// The innermost guarded call of this thread: where an error jumps and where its message goes.
// MuJoCo's callback takes no user data, so the target must be found per thread.
struct Guard {
  std::jmp_buf jump;
  char* message;
  size_t size;
};
thread_local Guard* active_guard = nullptr;

void OnMujocoError(const char* message) {
  Guard* guard = active_guard;
  if (!guard) {
    std::fprintf(stderr, "MuJoCo error outside a guarded call: %s\n", message);
    std::abort();
  }
  std::snprintf(guard->message, guard->size, "%s", message);
  std::longjmp(guard->jump, 1);
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = [](const char*) {};  // counted through mjData::warning instead
    mju_user_error = OnMujocoError;
  });
}

bool CallGuarded(void (*fn)(void*), void* arg, char* message, size_t size) {
  Guard guard;
  guard.message = message;
  guard.size = size;
  Guard* const outer = active_guard;
  if (setjmp(guard.jump) != 0) {
    active_guard = outer;
    return false;
  }
  active_guard = &guard;
  fn(arg);
  active_guard = outer;
  return true;
}

}  // namespace clutterpick::world
