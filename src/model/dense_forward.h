#pragma once

#include <cstddef>
#include <new>
#include <vector>

#include "clutterpick/model/workspace.h"

namespace clutterpick::model {

// Storage on 64-byte boundaries: a panel's row of 16 weights is then one cache line.
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlignment)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlignment); }
  bool operator==(const CacheLineAllocator&) const { return true; }
};

// The inference pass of a small multilayer perceptron on weights packed for the CPU: per layer,
// groups of up to 8 panels of 16 outputs, each input's weights for a group contiguous. Every
// output sums its nonzero inputs in index order with fused multiply-adds, whatever the batch
// size, so a sample's result does not depend on the batch it is in, nor on the lane width the
// kernel runs at: 16 (AVX-512), 8 (AVX2 and FMA) where the CPU has them (checked at run time),
// else 1.
class DenseForward {
 public:
  // `weight` is the layer's [out][in] matrix, row-major (LibTorch's Linear); ReLU follows every
  // layer but the last.
  void AddLayer(const float* weight, const float* bias, int in, int out);

  int inputs() const { return layers_.empty() ? 0 : layers_.front().in; }
  int outputs() const { return layers_.empty() ? 0 : layers_.back().out; }

  // The kernels a pass runs: the widest this CPU has, or a given width (for tests and
  // benchmarks; one the CPU lacks falls back to the next below it). All give the same results
  // bit for bit.
  enum class Kernels { kBest, kAvx512, kAvx2, kPortable };
  // What `wanted` runs as on this CPU.
  static Kernels Available(Kernels wanted);

  // y[n][outputs()] from x[n][inputs()] (row-major), with the buffers in `scratch`.
  void Forward(const float* x, int n, float* y, DenseBuffers& scratch,
               Kernels kernels = Kernels::kBest) const;

  struct Layer {
    int in = 0, out = 0, panels = 0;
    // [group][in][16 x the group's panels]: a nonzero input's weights for a group are one run.
    std::vector<float, CacheLineAllocator<float>> weights;
    std::vector<float> bias;  // [panels * 16], zero past `out`
  };

 private:
  std::vector<Layer> layers_;
};

}  // namespace clutterpick::model
