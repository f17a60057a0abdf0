#pragma once

// MuJoCo's errors without unwinding through its C frames. MuJoCo 2.2 reports an error by calling
// the global mju_user_error and does not expect it to return (it would carry on past the error),
// and a C++ exception thrown there would unwind through C code (undefined behaviour). So the
// handler does what MuJoCo's own compiler does (mjCModel::Compile): it copies the message and
// longjmps back to the setjmp of the innermost guarded call on its thread. Between the two lie
// only MuJoCo's C frames and the guarded lambda, which must hold nothing with a destructor.

#include <cstddef>
#include <optional>
#include <string>
#include <type_traits>

namespace clutterpick::world {

// Installs the handlers (once per process). An error raised outside a guarded call is a broken
// invariant: the handler prints it and aborts.
void InstallMujocoHandlers();

// Calls `fn(arg)`; MuJoCo's errors on this thread return here. True when the call finished;
// false when MuJoCo raised an error, whose message is then in `message` (`size` bytes).
bool CallGuarded(void (*fn)(void*), void* arg, char* message, size_t size);

// Calls `call()`, a lambda of MuJoCo calls holding nothing with a destructor: nullopt when it
// finished, MuJoCo's error message when it raised one.
template <typename Call>
std::optional<std::string> GuardMujoco(Call&& call) {
  char message[512] = "";
  const auto trampoline = [](void* p) { (*static_cast<std::remove_reference_t<Call>*>(p))(); };
  if (CallGuarded(trampoline, &call, message, sizeof(message))) return std::nullopt;
  return std::string(message);
}

}  // namespace clutterpick::world
