#pragma once

#include <bit>
#include <cstdint>

namespace clutterpick::core {

// FNV-1a's offset basis and one step of it over the eight bytes of `word`, least significant
// first: the digests of model files and the observation keys of the search.
inline constexpr uint64_t kFnvOffsetBasis = 14695981039346656037ull;
inline uint64_t HashMix(uint64_t hash, uint64_t word) {
  for (int byte = 0; byte < 8; ++byte) {
    hash ^= (word >> (8 * byte)) & 0xffu;
    hash *= 1099511628211ull;
  }
  return hash;
}
inline uint64_t HashMix(uint64_t hash, double value) {
  return HashMix(hash, std::bit_cast<uint64_t>(value));
}

}  // namespace clutterpick::core
