#pragma once

#include <cstdint>

#include "clutterpick/core/rng.h"

namespace clutterpick::core {

// The random streams of an episode seeded with `seed` (docs/architecture.md): each step draws
// its camera frame, its belief and its search from a stream of its own, so that what one part
// draws never shifts another's draws (a planner that searches longer sees the same frames).
enum class EpisodeStream : uint64_t { kCamera = 0, kBelief = 1, kSearch = 2 };
inline constexpr uint64_t kStreamsPerStep = 4;

// The generator of `stream` at `step` (0 for the first frame) of the episode seeded `seed`.
inline Rng StepStream(uint64_t seed, int step, EpisodeStream stream) {
  return Rng(seed).Fork(kStreamsPerStep * static_cast<uint64_t>(step) +
                        static_cast<uint64_t>(stream));
}

}  // namespace clutterpick::core
