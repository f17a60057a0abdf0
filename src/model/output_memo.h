#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace clutterpick::model {

// A network's outputs by what they were computed from, direct-mapped on a hash of it: the
// network (`owner`, an id no other network has), a row of `keys` doubles (a pile in slot order
// and a slide, say) and its `outputs` floats. A pure function's result, memoised: a hit returns
// what the computation would give, bit for bit.
class OutputMemo {
 public:
  OutputMemo(int keys, int outputs, int slots);

  // The outputs slot of `owner` and `key` (keys doubles, compared bit for bit): what it holds
  // when `*hit`, else a slot now keyed on them whose outputs the caller writes.
  float* Lookup(uint64_t owner, const double* key, bool* hit);

  int keys() const { return keys_; }
  int outputs() const { return outputs_; }

 private:
  int keys_, outputs_;
  size_t slots_;
  std::vector<uint64_t> hashes_;  // each slot's hash, 0 for an empty slot
  std::vector<uint64_t> owners_;
  std::unique_ptr<double[]> rows_;  // written before they are read: left uninitialised
  std::unique_ptr<float[]> values_;
};

}  // namespace clutterpick::model
