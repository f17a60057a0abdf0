#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/model/workspace.h"
#include "dense_forward.h"

namespace clutterpick::model {

// The network's layers as LibTorch builds them: Linear and ReLU, then a Linear to the outputs.
torch::nn::Sequential BuildNetwork(const std::vector<int>& hidden);

// Which slots hold a box, one row per input row (from the presence flags): [n][kSlots].
torch::Tensor Presence(const torch::Tensor& x);
// The moved-flag columns of an output batch: [n][kSlots].
torch::Tensor MovedFlag(const torch::Tensor& y);

// The learned network: its LibTorch layers and normalisation (training, files), the same weights
// packed for inference without LibTorch, and the translation noise.
struct MlpModel::Impl {
  std::vector<int> hidden;
  cell::CellConfig cell;  // the cell whose hands' contacts and supports the inputs encode
  // LibTorch's forward() is not const, and a const model runs it (the weights do not change
  // once trained or loaded).
  mutable torch::nn::Sequential net{nullptr};
  torch::Tensor in_mean, in_std, out_mean, out_std;  // [kInputSize], [kOutputSize]
  double sigma_target = 0.0;
  double sigma_others = 0.0;
  // Tells this network's memoised outputs from another's and from its own before a Pack().
  uint64_t id = 0;

  // Inference without LibTorch: the same network on packed weights (`dense`) and the same
  // normalisation, so that a call costs arithmetic rather than dispatch and packing.
  DenseForward dense;
  std::vector<float> in_mean_f, in_std_f, out_mean_f, out_std_f;

  // Normalised inputs; an absent slot's features are all zero, its presence flag included.
  torch::Tensor Normalise(const torch::Tensor& x) const;
  // LibTorch's pass: motion in metres and radians, the moved flag as a probability.
  torch::Tensor Forward(const torch::Tensor& x) const;
  // Packs the weights of `net` for ForwardPacked and gives the network a new id.
  void Pack();
  // Rows of raw inputs x[n][kInputSize] (normalised in place) to rows of outputs
  // y[n][kOutputSize], as Forward computes them.
  void ForwardPacked(std::vector<float>& x, int n, std::vector<float>& y, DenseBuffers& buffers,
                     DenseForward::Kernels kernels = DenseForward::Kernels::kBest) const;
};

}  // namespace clutterpick::model
