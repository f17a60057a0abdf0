#include "dense_forward.h"

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

#include "clutterpick/core/cpu.h"

namespace clutterpick::model {

namespace {

constexpr int kPanel = 16;
// Panels per group of the by-input layout: the one-sample AVX-512 pass holds a group's sums in 8
// registers; the AVX2 one takes it in two halves of 4 panels, 8 registers each.
constexpr int kGroup = 8;

// Outputs in group g of a layer of `panels` panels.
int GroupWidth(int panels, int g) { return std::min(kGroup, panels - g * kGroup) * kPanel; }

// Eight outputs: the sum plus the bias, through the ReLU where `relu`.
__attribute__((target("avx2,fma"), always_inline)) inline void Store(__m256 sum, const float* bias,
                                                                     bool relu, float* y) {
  __m256 v = _mm256_add_ps(sum, _mm256_loadu_ps(bias));
  if (relu) v = _mm256_max_ps(v, _mm256_setzero_ps());
  _mm256_storeu_ps(y, v);
}

// For each 8-bit mask, the positions of its set bits in ascending order, and their count.
struct SetBits {
  uint8_t position[8];
  uint8_t count;
};
constexpr std::array<SetBits, 256> MakeSetBits() {
  std::array<SetBits, 256> table{};
  for (int mask = 0; mask < 256; ++mask) {
    for (int bit = 0; bit < 8; ++bit) {
      if (mask >> bit & 1) table[mask].position[table[mask].count++] = static_cast<uint8_t>(bit);
    }
  }
  return table;
}
constexpr std::array<SetBits, 256> kSetBits = MakeSetBits();

// The indices k < n at which any of `rows` rows of x (`stride` apart) is nonzero (a NaN
// counts, as in `!=`), ascending, into `nonzero`, which has room for n (a block's eight stores
// start at the count, at most its first index); returns their count. Eight inputs at a time,
// without branches.
__attribute__((target("avx2"), always_inline)) inline int NonzeroIndicesOfRows(const float* x,
                                                                               int rows, int stride,
                                                                               int n,
                                                                               int* nonzero) {
  const __m256 zero = _mm256_setzero_ps();
  int count = 0, k = 0;
  for (; k + 8 <= n; k += 8) {
    int mask = 0;
    for (int r = 0; r < rows; ++r) {
      mask |= _mm256_movemask_ps(_mm256_cmp_ps(
          _mm256_loadu_ps(x + static_cast<size_t>(r) * stride + k), zero, _CMP_NEQ_UQ));
    }
    const SetBits& bits = kSetBits[mask];
    const __m256i positions =
        _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(bits.position)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(nonzero + count),
                        _mm256_add_epi32(positions, _mm256_set1_epi32(k)));
    count += bits.count;
  }
  for (; k < n; ++k) {
    bool any = false;
    for (int r = 0; r < rows; ++r) any |= x[static_cast<size_t>(r) * stride + k] != 0.0f;
    nonzero[count] = k;
    count += any;
  }
  return count;
}

// A block's (up to 6 samples, `stride` apart) inputs nonzero in some sample of it; a block of
// one sample (the planner's call) without the loop over rows.
__attribute__((target("avx2"))) int NonzeroIndicesOfBlock(const float* x, int rows, int stride,
                                                          int n, int* nonzero) {
  if (rows == 1) return NonzeroIndicesOfRows(x, 1, 0, n, nonzero);
  return NonzeroIndicesOfRows(x, rows, stride, n, nonzero);
}

// y = relu?(x W + b) for S samples (up to 6) and one panel of 16 outputs, each output summed
// over the inputs `nonzero` lists (those nonzero in some of the S samples) in order with fused
// multiply-adds. An input zero in every sample adds +0 or -0 to each sum, which started at +0,
// so skipping it changes no bit. The accumulators are named variables: GCC keeps an array of
// them in memory, storing every one at every step.
template <int S>
__attribute__((target("avx2,fma"))) void KernelRows(const float* __restrict x, int x_stride,
                                                    const int* __restrict nonzero, int count,
                                                    const float* __restrict panel,
                                                    const float* bias, bool relu, float* y,
                                                    int y_stride) {
  __m256 a0 = _mm256_setzero_ps(), b0 = a0, a1 = a0, b1 = a0, a2 = a0, b2 = a0, a3 = a0, b3 = a0,
         a4 = a0, b4 = a0, a5 = a0, b5 = a0;
  const float* x1 = x + x_stride;
  const float* x2 = x1 + x_stride;
  const float* x3 = x2 + x_stride;
  const float* x4 = x3 + x_stride;
  const float* x5 = x4 + x_stride;
  for (int i = 0; i < count; ++i) {
    const int k = nonzero[i];
    const __m256 w0 = _mm256_loadu_ps(panel + kPanel * k);
    const __m256 w1 = _mm256_loadu_ps(panel + kPanel * k + 8);
    __m256 v = _mm256_broadcast_ss(x + k);
    a0 = _mm256_fmadd_ps(v, w0, a0);
    b0 = _mm256_fmadd_ps(v, w1, b0);
    if constexpr (S > 1) {
      v = _mm256_broadcast_ss(x1 + k);
      a1 = _mm256_fmadd_ps(v, w0, a1);
      b1 = _mm256_fmadd_ps(v, w1, b1);
    }
    if constexpr (S > 2) {
      v = _mm256_broadcast_ss(x2 + k);
      a2 = _mm256_fmadd_ps(v, w0, a2);
      b2 = _mm256_fmadd_ps(v, w1, b2);
    }
    if constexpr (S > 3) {
      v = _mm256_broadcast_ss(x3 + k);
      a3 = _mm256_fmadd_ps(v, w0, a3);
      b3 = _mm256_fmadd_ps(v, w1, b3);
    }
    if constexpr (S > 4) {
      v = _mm256_broadcast_ss(x4 + k);
      a4 = _mm256_fmadd_ps(v, w0, a4);
      b4 = _mm256_fmadd_ps(v, w1, b4);
    }
    if constexpr (S > 5) {
      v = _mm256_broadcast_ss(x5 + k);
      a5 = _mm256_fmadd_ps(v, w0, a5);
      b5 = _mm256_fmadd_ps(v, w1, b5);
    }
  }
  Store(a0, bias, relu, y);
  Store(b0, bias + 8, relu, y + 8);
  if constexpr (S > 1)
    Store(a1, bias, relu, y + y_stride), Store(b1, bias + 8, relu, y + y_stride + 8);
  if constexpr (S > 2)
    Store(a2, bias, relu, y + 2 * y_stride), Store(b2, bias + 8, relu, y + 2 * y_stride + 8);
  if constexpr (S > 3)
    Store(a3, bias, relu, y + 3 * y_stride), Store(b3, bias + 8, relu, y + 3 * y_stride + 8);
  if constexpr (S > 4)
    Store(a4, bias, relu, y + 4 * y_stride), Store(b4, bias + 8, relu, y + 4 * y_stride + 8);
  if constexpr (S > 5)
    Store(a5, bias, relu, y + 5 * y_stride), Store(b5, bias + 8, relu, y + 5 * y_stride + 8);
}

// One sample and P panels (up to 4, 8P sums: enough to hide the fused multiply-add's latency
// when no other sample shares the weights) over only the inputs `nonzero` lists, in index order,
// on the by-input layout: input k's weights for these panels start at group + k * width. A term
// whose input is zero adds +0 or -0 to a sum that started at +0, which changes nothing, so the
// result equals a sum over every input bit for bit; the weights of a zero input are not read.
template <int P>
__attribute__((target("avx2,fma"))) void KernelOneRowSparse(
    const float* __restrict x, const int* __restrict nonzero, int count,
    const float* __restrict group, int width, const float* bias, bool relu, float* y) {
  __m256 acc[2 * P];
#pragma GCC unroll 8
  for (int q = 0; q < 2 * P; ++q) acc[q] = _mm256_setzero_ps();
  for (int i = 0; i < count; ++i) {
    const int k = nonzero[i];
    const float* w = group + static_cast<size_t>(k) * width;
    const __m256 v = _mm256_broadcast_ss(x + k);
#pragma GCC unroll 8
    for (int q = 0; q < 2 * P; ++q) acc[q] = _mm256_fmadd_ps(v, _mm256_loadu_ps(w + 8 * q), acc[q]);
  }
#pragma GCC unroll 8
  for (int q = 0; q < 2 * P; ++q) Store(acc[q], bias + 8 * q, relu, y + 8 * q);
}

// One sample over the inputs `nonzero` lists, panels [begin, end) of a layer of `panels` (begin
// a multiple of 4): each group of the by-input layout in halves of up to four panels.
void OneRowSparseAvx2(const float* x, const int* nonzero, int count, int in, const float* by_input,
                      const float* bias, int begin, int end, int panels, bool relu, float* y) {
  for (int p = begin; p < end; p += 4) {
    const int g = p / kGroup, m = std::min(4, end - p);
    const float* half =
        by_input + static_cast<size_t>(g) * kGroup * kPanel * in + (p - g * kGroup) * kPanel;
    const int width = GroupWidth(panels, g);
    const float* b = bias + p * kPanel;
    float* out = y + p * kPanel;
    switch (m) {
      case 4:
        KernelOneRowSparse<4>(x, nonzero, count, half, width, b, relu, out);
        break;
      case 3:
        KernelOneRowSparse<3>(x, nonzero, count, half, width, b, relu, out);
        break;
      case 2:
        KernelOneRowSparse<2>(x, nonzero, count, half, width, b, relu, out);
        break;
      default:
        KernelOneRowSparse<1>(x, nonzero, count, half, width, b, relu, out);
        break;
    }
  }
}

// The AVX-512 forms of the kernels above: a panel's row of 16 weights is one register, and the
// 32 registers hold the sums of P panels for S samples (up to 4 × 6). Each output's sum is the
// same fused multiply-adds in the same order, so the results are the AVX2 kernels' bit for bit.
// The loops over the arrays of sums are unrolled in full, so GCC keeps them in registers.
__attribute__((target("avx512f"), always_inline)) inline void Store512(__m512 sum,
                                                                       const float* bias, bool relu,
                                                                       float* y) {
  __m512 v = _mm512_add_ps(sum, _mm512_loadu_ps(bias));
  // The zero-masked form: GCC 12's _mm512_max_ps warns of its own undefined register.
  if (relu) v = _mm512_maskz_max_ps(0xFFFF, v, _mm512_setzero_ps());
  _mm512_storeu_ps(y, v);
}

template <int S, int P>
__attribute__((target("avx512f"))) void KernelRows512(const float* __restrict x, int x_stride,
                                                      int in, const int* __restrict nonzero,
                                                      int count, const float* __restrict panel,
                                                      const float* bias, bool relu, float* y,
                                                      int y_stride) {
  const size_t panel_stride = static_cast<size_t>(in) * kPanel;
  __m512 acc[P][S];
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) {
#pragma GCC unroll 16
    for (int s = 0; s < S; ++s) acc[p][s] = _mm512_setzero_ps();
  }
  for (int i = 0; i < count; ++i) {
    const int k = nonzero[i];
    __m512 w[P];
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p) w[p] = _mm512_loadu_ps(panel + p * panel_stride + kPanel * k);
#pragma GCC unroll 16
    for (int s = 0; s < S; ++s) {
      const __m512 v = _mm512_set1_ps(x[s * x_stride + k]);
#pragma GCC unroll 16
      for (int p = 0; p < P; ++p) acc[p][s] = _mm512_fmadd_ps(v, w[p], acc[p][s]);
    }
  }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) {
#pragma GCC unroll 16
    for (int s = 0; s < S; ++s) {
      Store512(acc[p][s], bias + p * kPanel, relu, y + s * y_stride + p * kPanel);
    }
  }
}

// One sample and P panels over the inputs `nonzero` lists, on the by-input layout: a nonzero
// input's weights for the P panels are one run of memory, which the one-sample pass (bound by
// reading its weights) reads faster than P runs a panel apart.
template <int P>
__attribute__((target("avx512f"))) void KernelOneRowSparse512(
    const float* __restrict x, const int* __restrict nonzero, int count,
    const float* __restrict group, const float* bias, bool relu, float* y) {
  __m512 acc[P];
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) acc[p] = _mm512_setzero_ps();
  for (int i = 0; i < count; ++i) {
    const int k = nonzero[i];
    const float* w = group + static_cast<size_t>(k) * P * kPanel;
    const __m512 v = _mm512_set1_ps(x[k]);
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p)
      acc[p] = _mm512_fmadd_ps(v, _mm512_loadu_ps(w + p * kPanel), acc[p]);
  }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) Store512(acc[p], bias + p * kPanel, relu, y + p * kPanel);
}

// The same arithmetic, one lane at a time.
void KernelPortable(int samples, const float* x, int x_stride, int in, const float* packed,
                    const float* bias, bool relu, float* y, int y_stride) {
  for (int s = 0; s < samples; ++s) {
    float acc[kPanel] = {};
    for (int k = 0; k < in; ++k) {
      const float xs = x[s * x_stride + k];
      for (int c = 0; c < kPanel; ++c) acc[c] = std::fma(xs, packed[kPanel * k + c], acc[c]);
    }
    for (int c = 0; c < kPanel; ++c) {
      const float v = acc[c] + bias[c];
      y[s * y_stride + c] = relu ? std::max(v, 0.0f) : v;
    }
  }
}

// A block of up to 6 samples (12 accumulators) over the inputs `nonzero` lists, panels
// [panel_begin, panel_end) of `panels`; a block of one sample on the by-input layout.
void Rows(int rows, const float* x, int x_stride, const int* nonzero, int count, int in,
          const float* packed, const float* by_input, const float* bias, int panel_begin,
          int panel_end, int panels, bool relu, float* y, int y_stride) {
  const size_t panel_stride = static_cast<size_t>(in) * kPanel;
  if (rows == 1) {
    OneRowSparseAvx2(x, nonzero, count, in, by_input, bias, panel_begin, panel_end, panels, relu,
                     y);
    return;
  }
  for (int p = panel_begin; p < panel_end; ++p) {
    const float* panel = packed + p * panel_stride;
    float* out = y + p * kPanel;
    const float* b = bias + p * kPanel;
    switch (rows) {
      case 6:
        KernelRows<6>(x, x_stride, nonzero, count, panel, b, relu, out, y_stride);
        break;
      case 5:
        KernelRows<5>(x, x_stride, nonzero, count, panel, b, relu, out, y_stride);
        break;
      case 4:
        KernelRows<4>(x, x_stride, nonzero, count, panel, b, relu, out, y_stride);
        break;
      case 3:
        KernelRows<3>(x, x_stride, nonzero, count, panel, b, relu, out, y_stride);
        break;
      case 2:
        KernelRows<2>(x, x_stride, nonzero, count, panel, b, relu, out, y_stride);
        break;
      default:
        KernelRows<1>(x, x_stride, nonzero, count, panel, b, relu, out, y_stride);
        break;
    }
  }
}

using Rows512Kernel = void (*)(const float*, int, int, const int*, int, const float*, const float*,
                               bool, float*, int);

template <int P, int... S>
constexpr std::array<Rows512Kernel, sizeof...(S)> Rows512Table(std::integer_sequence<int, S...>) {
  return {&KernelRows512<S + 1, P>...};
}

// Samples in blocks of up to 6 over four panels at a time; block b's inputs are the `counts[b]`
// that `lists` lists from b * in.
void Rows512(int n, const float* x, int x_stride, int in, const int* lists, const int* counts,
             const float* packed, const float* bias, int panels, bool relu, float* y,
             int y_stride) {
  static constexpr auto kOne = Rows512Table<1>(std::make_integer_sequence<int, 6>());
  static constexpr auto kTwo = Rows512Table<2>(std::make_integer_sequence<int, 6>());
  static constexpr auto kThree = Rows512Table<3>(std::make_integer_sequence<int, 6>());
  static constexpr auto kFour = Rows512Table<4>(std::make_integer_sequence<int, 6>());
  const size_t panel_stride = static_cast<size_t>(in) * kPanel;
  for (int p = 0; p < panels; p += 4) {
    const int m = std::min(4, panels - p);
    const auto& kernels = m == 4 ? kFour : m == 3 ? kThree : m == 2 ? kTwo : kOne;
    for (int s = 0; s < n; s += 6) {
      const int block = s / 6;
      kernels[std::min(6, n - s) - 1](x + static_cast<size_t>(s) * x_stride, x_stride, in,
                                      lists + static_cast<size_t>(block) * in, counts[block],
                                      packed + p * panel_stride, bias + p * kPanel, relu,
                                      y + static_cast<size_t>(s) * y_stride + p * kPanel, y_stride);
    }
  }
}

using OneRow512Kernel = void (*)(const float*, const int*, int, const float*, const float*, bool,
                                 float*);

template <int... P>
constexpr std::array<OneRow512Kernel, sizeof...(P)> OneRow512Table(
    std::integer_sequence<int, P...>) {
  return {&KernelOneRowSparse512<P + 1>...};
}

// One sample over the inputs `nonzero` lists, a group of panels at a time.
void OneRowSparse512(const float* x, const int* nonzero, int count, int in, const float* by_input,
                     const float* bias, int panels, bool relu, float* y) {
  static constexpr auto kKernels = OneRow512Table(std::make_integer_sequence<int, kGroup>());
  for (int g = 0; g * kGroup < panels; ++g) {
    const int first = g * kGroup;
    kKernels[GroupWidth(panels, g) / kPanel - 1](
        x, nonzero, count, by_input + static_cast<size_t>(first) * kPanel * in,
        bias + first * kPanel, relu, y + first * kPanel);
  }
}

}  // namespace

void DenseForward::AddLayer(const float* weight, const float* bias, int in, int out) {
  Layer layer;
  layer.in = in;
  layer.out = out;
  layer.panels = (out + kPanel - 1) / kPanel;
  layer.packed.assign(static_cast<size_t>(layer.panels) * in * kPanel, 0.0f);
  layer.bias.assign(static_cast<size_t>(layer.panels) * kPanel, 0.0f);
  for (int o = 0; o < out; ++o) {
    const int panel = o / kPanel, lane = o % kPanel;
    for (int k = 0; k < in; ++k) {
      layer.packed[(static_cast<size_t>(panel) * in + k) * kPanel + lane] = weight[o * in + k];
    }
    layer.bias[o] = bias[o];
  }
  layer.by_input.assign(layer.packed.size(), 0.0f);
  for (int g = 0; g * kGroup < layer.panels; ++g) {
    const int first = g * kGroup, width = GroupWidth(layer.panels, g);
    float* group = layer.by_input.data() + static_cast<size_t>(first) * kPanel * in;
    for (int k = 0; k < in; ++k) {
      for (int c = 0; c < width; ++c) {
        const int panel = first + c / kPanel, lane = c % kPanel;
        group[static_cast<size_t>(k) * width + c] =
            layer.packed[(static_cast<size_t>(panel) * in + k) * kPanel + lane];
      }
    }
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

void DenseForward::Forward(const float* x, int n, float* y, Kernels kernels) const {
  if (layers_.empty() || n <= 0) return;
  thread_local std::vector<float> buffers[2];
  const Kernels isa = Available(kernels);
  const float* in_rows = x;
  int in_stride = layers_.front().in;
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& layer = layers_[l];
    const bool relu = l + 1 < layers_.size();
    const int out_stride = layer.panels * kPanel;
    std::vector<float>& out = buffers[l % 2];
    if (out.size() < static_cast<size_t>(n) * out_stride)
      out.resize(static_cast<size_t>(n) * out_stride);
    if (isa != Kernels::kPortable) {
      // In blocks of 6 samples, each over the inputs nonzero in some sample of it: a padding
      // slot's features are zero, and so is part of each hidden layer after its ReLU, and a
      // block of one pile's slides shares many of those zeros.
      thread_local std::vector<int> lists, counts;
      const int blocks = (n + 5) / 6;
      lists.resize(static_cast<size_t>(blocks) * layer.in);
      counts.resize(blocks);
      for (int b = 0; b < blocks; ++b) {
        counts[b] = NonzeroIndicesOfBlock(in_rows + static_cast<size_t>(6 * b) * in_stride,
                                          std::min(6, n - 6 * b), in_stride, layer.in,
                                          lists.data() + static_cast<size_t>(b) * layer.in);
      }
      if (n == 1) {
        // One sample (the planner's call): only the weights of its nonzero inputs, by input.
        if (isa == Kernels::kAvx512) {
          OneRowSparse512(in_rows, lists.data(), counts[0], layer.in, layer.by_input.data(),
                          layer.bias.data(), layer.panels, relu, out.data());
        } else {
          OneRowSparseAvx2(in_rows, lists.data(), counts[0], layer.in, layer.by_input.data(),
                           layer.bias.data(), 0, layer.panels, layer.panels, relu, out.data());
        }
      } else if (isa == Kernels::kAvx512) {
        Rows512(n, in_rows, in_stride, layer.in, lists.data(), counts.data(), layer.packed.data(),
                layer.bias.data(), layer.panels, relu, out.data(), out_stride);
      } else {
        // Four panels of weights (up to 52 kB of the first layer) per pass over the samples.
        for (int p = 0; p < layer.panels; p += 4) {
          const int p_end = std::min(layer.panels, p + 4);
          for (int s = 0; s < n; s += 6) {
            const size_t block = static_cast<size_t>(s / 6);
            Rows(std::min(6, n - s), in_rows + static_cast<size_t>(s) * in_stride, in_stride,
                 lists.data() + block * layer.in, counts[block], layer.in, layer.packed.data(),
                 layer.by_input.data(), layer.bias.data(), p, p_end, layer.panels, relu,
                 out.data() + static_cast<size_t>(s) * out_stride, out_stride);
          }
        }
      }
    } else {
      for (int p = 0; p < layer.panels; ++p) {
        KernelPortable(n, in_rows, in_stride, layer.in,
                       layer.packed.data() + static_cast<size_t>(p) * layer.in * kPanel,
                       layer.bias.data() + p * kPanel, relu, out.data() + p * kPanel, out_stride);
      }
    }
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
