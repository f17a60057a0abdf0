#include "output_memo.h"

#include <bit>
#include <cstring>

namespace clutterpick::model {

OutputMemo::OutputMemo(int keys, int outputs, int slots)
    : keys_(keys),
      outputs_(outputs),
      slots_(std::bit_ceil(static_cast<size_t>(slots))),
      hashes_(slots_, 0),
      rows_(slots_ * keys, 0.0),
      values_(slots_ * outputs, 0.0f) {}

float* OutputMemo::Lookup(const double* key, bool* hit) {
  uint64_t hash = 0x9e3779b97f4a7c15ull;
  for (int k = 0; k < keys_; ++k) {
    hash = (hash ^ std::bit_cast<uint64_t>(key[k])) * 0xff51afd7ed558ccdull;
    hash ^= hash >> 29;
  }
  hash |= 1;  // never 0, the empty slot's
  const size_t slot = hash & (slots_ - 1);
  double* row = rows_.data() + slot * keys_;
  *hit = hashes_[slot] == hash && std::memcmp(row, key, sizeof(double) * keys_) == 0;
  if (!*hit) {
    hashes_[slot] = hash;
    std::memcpy(row, key, sizeof(double) * keys_);
  }
  return values_.data() + slot * outputs_;
}

}  // namespace clutterpick::model
