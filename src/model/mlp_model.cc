// The learned model's inference: the packed pass, the one-row memo, the noise. Training is in
// mlp_training.cc, the model file in mlp_file.cc.
#include "clutterpick/model/mlp_model.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "mlp_network.h"
#include "output_memo.h"

namespace clutterpick::model {

namespace {

// What a prediction's outputs are a function of besides the network: every slot's pose, size
// and presence, and the slide.
constexpr int kMemoKeys = kSlots * 8 + 3;
void MemoKey(const core::State& slots, const SlideAction& action, double* key) {
  for (int k = 0; k < kSlots; ++k) {
    const core::ObjectState& o = slots.objects[k];
    const double values[8] = {o.pos.x(),  o.pos.y(),  o.pos.z(),  o.yaw,
                              o.size.x(), o.size.y(), o.size.z(), o.present ? 1.0 : 0.0};
    std::copy(values, values + 8, key + 8 * k);
  }
  key[8 * kSlots] = action.angle_rad;
  key[8 * kSlots + 1] = action.distance_m;
  key[8 * kSlots + 2] = action.supported ? 1.0 : 0.0;
}

// One-row outputs memoised per workspace: 1024 piles and their outputs, 0.9 MB.
constexpr int kMemoSlots = 1024;

}  // namespace

torch::nn::Sequential BuildNetwork(const std::vector<int>& hidden) {
  torch::nn::Sequential net;
  int64_t width = kInputSize;
  for (int h : hidden) {
    net->push_back(torch::nn::Linear(width, h));
    net->push_back(torch::nn::ReLU());
    width = h;
  }
  net->push_back(torch::nn::Linear(width, kOutputSize));
  return net;
}

torch::Tensor Presence(const torch::Tensor& x) {
  return x.slice(1, 0, kSlots * kFeaturesPerSlot)
      .view({x.size(0), kSlots, kFeaturesPerSlot})
      .select(2, kPresenceFeature);
}

torch::Tensor MovedFlag(const torch::Tensor& y) {
  return y.view({y.size(0), kSlots, kOutputsPerSlot}).select(2, kMovedOutput);
}

torch::Tensor MlpModel::Impl::Normalise(const torch::Tensor& x) const {
  const torch::Tensor slot_mask = Presence(x).repeat_interleave(kFeaturesPerSlot, 1);
  const torch::Tensor mask = torch::cat({slot_mask, torch::ones({x.size(0), kActionFeatures})}, 1);
  return (x - in_mean) / in_std * mask;
}

torch::Tensor MlpModel::Impl::Forward(const torch::Tensor& x) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor y = net->forward(Normalise(x)) * out_std + out_mean;
  MovedFlag(y).sigmoid_();
  return y;
}

void MlpModel::Impl::Pack() {
  static std::atomic<uint64_t> packed{0};
  id = ++packed;
  dense = DenseForward();
  for (const auto& module : net->children()) {
    const auto* linear = module->as<torch::nn::Linear>();
    if (!linear) continue;
    const torch::Tensor w = linear->weight.detach().contiguous();
    const torch::Tensor b = linear->bias.detach().contiguous();
    dense.AddLayer(w.data_ptr<float>(), b.data_ptr<float>(), static_cast<int>(w.size(1)),
                   static_cast<int>(w.size(0)));
  }
  auto values = [](const torch::Tensor& t) {
    const torch::Tensor c = t.to(torch::kFloat).contiguous();
    return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  };
  in_mean_f = values(in_mean);
  in_std_f = values(in_std);
  out_mean_f = values(out_mean);
  out_std_f = values(out_std);
}

void MlpModel::Impl::ForwardPacked(std::vector<float>& x, int n, std::vector<float>& y,
                                   DenseBuffers& buffers, DenseForward::Kernels kernels) const {
  for (int i = 0; i < n; ++i) {
    float* row = x.data() + static_cast<size_t>(i) * kInputSize;
    for (int k = 0; k < kSlots; ++k) {
      const float mask = row[k * kFeaturesPerSlot + kPresenceFeature];
      for (int j = k * kFeaturesPerSlot; j < (k + 1) * kFeaturesPerSlot; ++j) {
        row[j] = (row[j] - in_mean_f[j]) / in_std_f[j] * mask;
      }
    }
    for (int j = kSlots * kFeaturesPerSlot; j < kInputSize; ++j) {
      row[j] = (row[j] - in_mean_f[j]) / in_std_f[j];
    }
  }
  y.resize(static_cast<size_t>(n) * kOutputSize);
  dense.Forward(x.data(), n, y.data(), buffers, kernels);
  for (int i = 0; i < n; ++i) {
    float* row = y.data() + static_cast<size_t>(i) * kOutputSize;
    for (int j = 0; j < kOutputSize; ++j) {
      row[j] = row[j] * out_std_f[j] + out_mean_f[j];
      if (j % kOutputsPerSlot == kMovedOutput) row[j] = 1.0f / (1.0f + std::exp(-row[j]));
    }
  }
}

MlpModel::MlpModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MlpModel::~MlpModel() = default;
MlpModel::MlpModel(MlpModel&&) noexcept = default;
MlpModel& MlpModel::operator=(MlpModel&&) noexcept = default;

double MlpModel::target_sigma_m() const { return impl_->sigma_target; }
double MlpModel::others_sigma_m() const { return impl_->sigma_others; }
const std::vector<int>& MlpModel::hidden() const { return impl_->hidden; }
const cell::CellConfig& MlpModel::cell() const { return impl_->cell; }

double MlpModel::FlopsPerSample() const {
  double flops = 0.0;
  int width = kInputSize;
  for (int h : impl_->hidden) {
    flops += 2.0 * width * h;
    width = h;
  }
  return flops + 2.0 * width * kOutputSize;
}

std::vector<float> MlpModel::Outputs(const std::vector<float>& inputs, Pass pass) const {
  const int64_t n = static_cast<int64_t>(inputs.size()) / kInputSize;
  if (pass == Pass::kLibTorch) {
    const torch::Tensor x = torch::from_blob(const_cast<float*>(inputs.data()), {n, kInputSize});
    const torch::Tensor y = impl_->Forward(x).contiguous();
    return std::vector<float>(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
  }
  using Kernels = DenseForward::Kernels;
  const Kernels kernels = pass == Pass::kPackedAvx512     ? Kernels::kAvx512
                          : pass == Pass::kPackedAvx2     ? Kernels::kAvx2
                          : pass == Pass::kPackedPortable ? Kernels::kPortable
                                                          : Kernels::kBest;
  std::vector<float> x = inputs, y;
  DenseBuffers buffers;
  impl_->ForwardPacked(x, static_cast<int>(n), y, buffers, kernels);
  return y;
}

void MlpModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                const std::vector<SlideAction>& actions, core::Rng* noise,
                                Workspace& ws, std::vector<core::State>* out) const {
  const size_t n = slots.size();
  out->resize(n);
  if (n == 0) return;
  std::vector<float>& y = ws.outputs;
  if (n == 1) {
    // The planner's call, memoised: the root belief's few distinct particles and what removes
    // leave of them recur.
    if (!ws.memo) ws.memo = std::make_unique<OutputMemo>(kMemoKeys, kOutputSize, kMemoSlots);
    double key[kMemoKeys];
    MemoKey(slots[0], actions[0], key);
    bool hit = false;
    float* stored = ws.memo->Lookup(impl_->id, key, &hit);
    if (hit) {
      y.assign(stored, stored + kOutputSize);
    } else {
      ws.inputs.resize(kInputSize);
      EncodeInput(slots[0], actions[0], ws.inputs.data(), impl_->cell);
      impl_->ForwardPacked(ws.inputs, 1, y, ws.dense);
      std::copy(y.begin(), y.begin() + kOutputSize, stored);
    }
  } else {
    ws.inputs.resize(n * kInputSize);
    for (size_t i = 0; i < n; ++i) {
      EncodeInput(slots[i], actions[i], ws.inputs.data() + i * kInputSize, impl_->cell);
    }
    impl_->ForwardPacked(ws.inputs, static_cast<int>(n), y, ws.dense);
  }
  for (size_t i = 0; i < n; ++i) {
    float* row = y.data() + i * kOutputSize;  // the workspace's own rows: sampled in place
    if (noise) {
      // A sampled outcome: each box moves with its predicted probability, by the predicted
      // motion plus the residual noise.
      for (int k = 0; k < kSlots; ++k) {
        if (!slots[i].objects[k].present) continue;
        float* slot = row + k * kOutputsPerSlot;
        slot[kMovedOutput] = noise->Bernoulli(slot[kMovedOutput]) ? 1.0f : 0.0f;
        const double sigma = k == 0 ? impl_->sigma_target : impl_->sigma_others;
        slot[0] += static_cast<float>(noise->Normal(0.0, sigma));
        slot[1] += static_cast<float>(noise->Normal(0.0, sigma));
      }
    }
    ApplyOutputInto(slots[i], actions[i], row, &(*out)[i]);
  }
}

void SetInferenceThreads(int threads) { torch::set_num_threads(std::max(1, threads)); }

}  // namespace clutterpick::model
