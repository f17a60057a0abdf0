#include "common/test_scale.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace clutterpick::test_scale {
namespace {

// The variable's number, or `fallback` when it is unset; aborts when it does not parse or lies
// outside [low, high].
double Setting(const char* variable, double fallback, double low, double high) {
  const char* text = std::getenv(variable);
  if (text == nullptr) return fallback;
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(value >= low && value <= high)) {
    std::fprintf(stderr, "%s=%s: expected a number in [%g, %g]\n", variable, text, low, high);
    std::abort();
  }
  return value;
}

}  // namespace

int PomdpEpisodes(int normal, int minimum) {
  const double scale = Setting("CLUTTERPICK_POMDP_EPISODE_SCALE", 1.0, 1e-6, 1.0);
  return std::max(minimum, static_cast<int>(std::lround(normal * scale)));
}

int RandomPiles(int normal) {
  const double count = Setting("CLUTTERPICK_RANDOM_PILES", normal, 1.0, 1e6);
  return std::min(normal, static_cast<int>(count));
}

}  // namespace clutterpick::test_scale
