#include "output_memo.h"

#include <bit>
#include <cstring>

namespace clutterpick::model {

OutputMemo::OutputMemo(int keys, int outputs, int slots)
    : keys_(keys),
      outputs_(outputs),
      slots_(std::bit_ceil(static_cast<size_t>(slots))),
      hashes_(slots_, 0),
      owners_(slots_, 0),
      rows_(std::make_unique_for_overwrite<double[]>(slots_ * keys)),
      values_(std::make_unique_for_overwrite<float[]>(slots_ * outputs)) {}

float* OutputMemo::Lookup(uint64_t owner, const double* key, bool* hit) {
  uint64_t hash = 0x9e3779b97f4a7c15ull ^ owner;
  for (int k = 0; k < keys_; ++k) {
    hash = (hash ^ std::bit_cast<uint64_t>(key[k])) * 0xff51afd7ed558ccdull;
    hash ^= hash >> 29;
  }
  hash |= 1;  // never 0, the empty slot's
  const size_t slot = hash & (slots_ - 1);
  double* row = rows_.get() + slot * keys_;
  *hit = hashes_[slot] == hash && owners_[slot] == owner &&
         std::memcmp(row, key, sizeof(double) * keys_) == 0;
  if (!*hit) {
    hashes_[slot] = hash;
    owners_[slot] = owner;
    std::memcpy(row, key, sizeof(double) * keys_);
  }
  return values_.get() + slot * outputs_;
}

}  // namespace clutterpick::model
