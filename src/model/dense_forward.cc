#include "dense_forward.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <utility>

#include "clutterpick/core/cpu.h"

// The kernel's vectors pass between inlined functions only, whose ABI does not matter.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace clutterpick::model {

namespace {

constexpr int kPanel = 16;
constexpr int kGroup = 8;  // panels per group of the weights' layout

// Outputs in group g of a layer of `panels` panels.
int GroupWidth(int panels, int g) { return std::min(kGroup, panels - g * kGroup) * kPanel; }

// --- The kernel, once over the lane width W ----------------------------------------------------

// W floats in one register (GCC's vector extension); W = 1 is a plain float.
template <int W>
struct Lanes {
  typedef float V __attribute__((vector_size(4 * W)));  // (an alias would drop the attribute)
};

template <int W>
[[gnu::always_inline]] inline typename Lanes<W>::V Load(const float* p) {
  typename Lanes<W>::V v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

template <int W>
[[gnu::always_inline]] inline typename Lanes<W>::V Splat(float s) {
  typename Lanes<W>::V v;
  for (int l = 0; l < W; ++l) v[l] = s;
  return v;
}

// a * b + c rounded once, lane by lane: one vector instruction where the target has FMA.
template <int W>
[[gnu::always_inline]] inline typename Lanes<W>::V Fma(const typename Lanes<W>::V& a,
                                                       const typename Lanes<W>::V& b,
                                                       const typename Lanes<W>::V& c) {
  typename Lanes<W>::V r;
#pragma GCC unroll 16
  for (int l = 0; l < W; ++l) r[l] = __builtin_fmaf(a[l], b[l], c[l]);
  return r;
}

// y = relu?(x W + b) for S samples (`x_stride` apart) and P panels of 16 outputs, each output
// summed over the inputs `nonzero` lists (those nonzero in some of the S samples) in index order
// with fused multiply-adds. Input k's weights for the P panels are the run at w + k * w_stride.
// An input zero in every sample adds +0 or -0 to each sum, which started at +0, so skipping it
// changes no bit. The loops over the sums are unrolled in full, so they stay in registers.
template <int W, int S, int P>
[[gnu::always_inline]] inline void Block(const float* __restrict x, int x_stride,
                                         const int* __restrict nonzero, int count,
                                         const float* __restrict w, int w_stride,
                                         const float* __restrict bias, bool relu,
                                         float* __restrict y, int y_stride) {
  using V = typename Lanes<W>::V;
  constexpr int kVectors = P * kPanel / W;  // per sample
  V acc[S][kVectors];
#pragma GCC unroll 16
  for (int s = 0; s < S; ++s) {
#pragma GCC unroll 128
    for (int q = 0; q < kVectors; ++q) acc[s][q] = V{};
  }
  for (int i = 0; i < count; ++i) {
    const int k = nonzero[i];
    const float* run = w + static_cast<size_t>(k) * w_stride;
    V weights[kVectors];
#pragma GCC unroll 128
    for (int q = 0; q < kVectors; ++q) weights[q] = Load<W>(run + q * W);
#pragma GCC unroll 16
    for (int s = 0; s < S; ++s) {
      const V v = Splat<W>(x[s * x_stride + k]);
#pragma GCC unroll 128
      for (int q = 0; q < kVectors; ++q) acc[s][q] = Fma<W>(v, weights[q], acc[s][q]);
    }
  }
#pragma GCC unroll 16
  for (int s = 0; s < S; ++s) {
#pragma GCC unroll 128
    for (int q = 0; q < kVectors; ++q) {
      V out = acc[s][q] + Load<W>(bias + q * W);
      if (relu) out = out > V{} ? out : V{};
      std::memcpy(y + s * y_stride + q * W, &out, sizeof(out));
    }
  }
}

using BlockKernel = void (*)(const float*, int, const int*, int, const float*, int, const float*,
                             bool, float*, int);

// The kernel compiled for each instruction set: the same source at its lane width.
template <int S, int P>
__attribute__((target("avx512f"))) void BlockAvx512(const float* x, int x_stride,
                                                    const int* nonzero, int count, const float* w,
                                                    int w_stride, const float* bias, bool relu,
                                                    float* y, int y_stride) {
  Block<16, S, P>(x, x_stride, nonzero, count, w, w_stride, bias, relu, y, y_stride);
}
template <int S, int P>
__attribute__((target("avx2,fma"))) void BlockAvx2(const float* x, int x_stride, const int* nonzero,
                                                   int count, const float* w, int w_stride,
                                                   const float* bias, bool relu, float* y,
                                                   int y_stride) {
  Block<8, S, P>(x, x_stride, nonzero, count, w, w_stride, bias, relu, y, y_stride);
}
template <int S, int P>
void BlockPortable(const float* x, int x_stride, const int* nonzero, int count, const float* w,
                   int w_stride, const float* bias, bool relu, float* y, int y_stride) {
  Block<1, S, P>(x, x_stride, nonzero, count, w, w_stride, bias, relu, y, y_stride);
}
template <int W, int S, int P>
constexpr BlockKernel kBlock = nullptr;
template <int S, int P>
constexpr BlockKernel kBlock<16, S, P> = &BlockAvx512<S, P>;
template <int S, int P>
constexpr BlockKernel kBlock<8, S, P> = &BlockAvx2<S, P>;
template <int S, int P>
constexpr BlockKernel kBlock<1, S, P> = &BlockPortable<S, P>;

// --- Tiling a layer ----------------------------------------------------------------------------

// How an instruction set tiles a layer: blocks of up to `rows` samples, each over as many
// panels of a group as its registers hold sums for (SumsHeld, less a few for the weights).
constexpr int kMaxRows = 6;
constexpr int RowsOf(int lanes) { return lanes == 1 ? 1 : kMaxRows; }
constexpr int SumsHeld(int lanes) { return lanes == 16 ? 24 : lanes == 8 ? 12 : 16; }
// Panels per block of `rows` samples: a divisor of the group's 8 (so that a group's panels
// split evenly), as many as there are registers for their sums.
constexpr int PanelsOf(int lanes, int rows) {
  const int fit = SumsHeld(lanes) / (rows * kPanel / lanes);
  return fit >= 8 ? 8 : fit >= 4 ? 4 : fit >= 2 ? 2 : 1;
}

// kernels[S - 1][P - 1] for S up to RowsOf(W) and P up to PanelsOf(W, S), else nullptr (and
// not compiled).
using KernelTable = std::array<std::array<BlockKernel, kGroup>, kMaxRows>;
template <int W, int S, int P>
constexpr BlockKernel KernelOrNull() {
  if constexpr (S <= RowsOf(W) && P <= PanelsOf(W, S)) {
    return kBlock<W, S, P>;
  } else {
    return nullptr;
  }
}
template <int W, int S, int... P>
constexpr std::array<BlockKernel, kGroup> KernelRow(std::integer_sequence<int, P...>) {
  return {KernelOrNull<W, S, P + 1>()...};
}
template <int W, int... S>
constexpr KernelTable KernelTableOf(std::integer_sequence<int, S...>) {
  return {KernelRow<W, S + 1>(std::make_integer_sequence<int, kGroup>())...};
}

struct Isa {
  int lanes;
  KernelTable kernels;
};
template <int W>
constexpr Isa kIsa{W, KernelTableOf<W>(std::make_integer_sequence<int, kMaxRows>())};

// The indices k < n at which any of `rows` rows of x (`stride` apart) is nonzero (a NaN counts,
// as in `!=`), ascending, into `nonzero`; returns their count. Without branches.
int NonzeroIndices(const float* x, int rows, int stride, int n, int* nonzero) {
  int count = 0;
  for (int k = 0; k < n; ++k) {
    bool any = false;
    for (int r = 0; r < rows; ++r) any |= x[static_cast<size_t>(r) * stride + k] != 0.0f;
    nonzero[count] = k;
    count += any;
  }
  return count;
}

// One layer on `n` samples: for each group's panels, a few at a time (their weights stay in
// cache), every block of samples over the inputs nonzero in some sample of it.
void LayerPass(const Isa& isa, const DenseForward::Layer& layer, const float* x, int x_stride,
               int n, const int* lists, const int* counts, bool relu, float* y, int y_stride) {
  const int rows = std::min(n, RowsOf(isa.lanes));
  const int per_block = PanelsOf(isa.lanes, rows);
  for (int g = 0; g * kGroup < layer.panels; ++g) {
    const int width = GroupWidth(layer.panels, g);
    const float* group = layer.weights.data() + static_cast<size_t>(g) * kGroup * kPanel * layer.in;
    for (int q = 0; q < width / kPanel; q += per_block) {
      const int panels = std::min(per_block, width / kPanel - q);
      const int first = (g * kGroup + q) * kPanel;  // the block's first output
      for (int s = 0; s < n; s += rows) {
        const int block = s / rows;
        isa.kernels[std::min(rows, n - s) - 1][panels - 1](
            x + static_cast<size_t>(s) * x_stride, x_stride,
            lists + static_cast<size_t>(block) * layer.in, counts[block], group + q * kPanel, width,
            layer.bias.data() + first, relu, y + static_cast<size_t>(s) * y_stride + first,
            y_stride);
      }
    }
  }
}

}  // namespace

void DenseForward::AddLayer(const float* weight, const float* bias, int in, int out) {
  Layer layer;
  layer.in = in;
  layer.out = out;
  layer.panels = (out + kPanel - 1) / kPanel;
  layer.weights.assign(static_cast<size_t>(layer.panels) * in * kPanel, 0.0f);
  layer.bias.assign(static_cast<size_t>(layer.panels) * kPanel, 0.0f);
  for (int o = 0; o < out; ++o) {
    const int panel = o / kPanel, g = panel / kGroup;
    const int width = GroupWidth(layer.panels, g);
    float* group = layer.weights.data() + static_cast<size_t>(g) * kGroup * kPanel * in;
    const int column = (panel - g * kGroup) * kPanel + o % kPanel;
    for (int k = 0; k < in; ++k) {
      group[static_cast<size_t>(k) * width + column] = weight[static_cast<size_t>(o) * in + k];
    }
    layer.bias[o] = bias[o];
  }
  layers_.push_back(std::move(layer));
}

DenseForward::Kernels DenseForward::Available(Kernels wanted) {
  if (wanted == Kernels::kBest || wanted == Kernels::kAvx512) {
    if (core::CpuHasAvx512()) return Kernels::kAvx512;
    wanted = Kernels::kAvx2;
  }
  if (wanted == Kernels::kAvx2 && core::CpuHasAvx2Fma()) return Kernels::kAvx2;
  return Kernels::kPortable;
}

void DenseForward::Forward(const float* x, int n, float* y, DenseBuffers& scratch,
                           Kernels kernels) const {
  if (layers_.empty() || n <= 0) return;
  const Kernels available = Available(kernels);
  const Isa& isa = available == Kernels::kAvx512 ? kIsa<16>
                   : available == Kernels::kAvx2 ? kIsa<8>
                                                 : kIsa<1>;
  const float* in_rows = x;
  int in_stride = layers_.front().in;
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& layer = layers_[l];
    const int out_stride = layer.panels * kPanel;
    std::vector<float>& out = scratch.activations[l % 2];
    if (out.size() < static_cast<size_t>(n) * out_stride) {
      out.resize(static_cast<size_t>(n) * out_stride);
    }
    // Each block's inputs nonzero in some sample of it: a padding slot's features are zero, and
    // so is part of each hidden layer after its ReLU, and a block of one pile's slides shares
    // many of those zeros.
    const int rows = std::min(n, RowsOf(isa.lanes));
    const int blocks = (n + rows - 1) / rows;
    scratch.nonzero.resize(static_cast<size_t>(blocks) * layer.in);
    scratch.counts.resize(blocks);
    for (int b = 0; b < blocks; ++b) {
      scratch.counts[b] = NonzeroIndices(
          in_rows + static_cast<size_t>(b) * rows * in_stride, std::min(rows, n - b * rows),
          in_stride, layer.in, scratch.nonzero.data() + static_cast<size_t>(b) * layer.in);
    }
    LayerPass(isa, layer, in_rows, in_stride, n, scratch.nonzero.data(), scratch.counts.data(),
              l + 1 < layers_.size(), out.data(), out_stride);
    in_rows = out.data();
    in_stride = out_stride;
  }
  const int outputs = layers_.back().out;
  for (int s = 0; s < n; ++s) {
    std::copy(in_rows + static_cast<size_t>(s) * in_stride,
              in_rows + static_cast<size_t>(s) * in_stride + outputs,
              y + static_cast<size_t>(s) * outputs);
  }
}

}  // namespace clutterpick::model
