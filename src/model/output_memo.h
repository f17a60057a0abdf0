#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace clutterpick::model {

// A network's outputs by what they were computed from, direct-mapped on a hash of it: a row of
// `keys` doubles (a pile in slot order and a slide, say) and its `outputs` floats. A pure
// function's result, memoised: a hit returns what the computation would give, bit for bit.
class OutputMemo {
 public:
  OutputMemo(int keys, int outputs, int slots);

  // The outputs slot of `key` (keys doubles, compared bit for bit): what it holds when `*hit`,
  // else a slot now keyed on `key` whose outputs the caller writes.
  float* Lookup(const double* key, bool* hit);

 private:
  int keys_, outputs_;
  size_t slots_;
  std::vector<uint64_t> hashes_;  // each slot's key's hash, 0 for an empty slot
  std::vector<double> rows_;
  std::vector<float> values_;
};

}  // namespace clutterpick::model
