#include "clutterpick/model/mlp_model.h"

#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/core/files.h"
#include "dense_forward.h"
#include "output_memo.h"

namespace clutterpick::model {

namespace {

// The model file's format; files of another are refused. 2: slide-frame features, statistics
// pooled over slot groups, a moved flag per box. 3: a rule-of-thumb carry and support margins.
// 4: where the hands touch (the supporting fingertip, the drag on the held box, the press point).
// 5: the fingerprint of the features and the hands they were computed with.
constexpr int64_t kFormatVersion = 5;

// What a prediction's outputs are a function of: every slot's pose, size and presence, and the
// slide (the features and hands are the network's own).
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

// Predictions memoised per thread (OutputMemo): 1024 piles and their outputs, 0.9 MB.
constexpr int kMemoSlots = 1024;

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

// Inputs, targets and the mask of the outputs learned from each row.
struct Tensors {
  torch::Tensor x, y, mask;
};

Tensors ToTensors(const std::vector<Sample>& samples, double max_translation_m,
                  const FeatureConfig& features) {
  const int64_t n = static_cast<int64_t>(samples.size());
  Tensors t{torch::zeros({n, kInputSize}), torch::zeros({n, kOutputSize}),
            torch::zeros({n, kOutputSize})};
  auto x = t.x.accessor<float, 2>();
  auto y = t.y.accessor<float, 2>();
  auto m = t.mask.accessor<float, 2>();
  float input[kInputSize];
  float output[kOutputSize];
  for (int64_t i = 0; i < n; ++i) {
    EncodeInput(samples[i].before, samples[i].action, input, features);
    EncodeOutput(samples[i], output, max_translation_m);
    for (int j = 0; j < kInputSize; ++j) x[i][j] = input[j];
    // The moved flag is learned for every box there is, the motion for the boxes that moved.
    for (int j = 0; j < kOutputSize; ++j) {
      const int slot = j / kOutputsPerSlot;
      const bool learned = j % kOutputsPerSlot == kMovedOutput
                               ? samples[i].before.objects[slot].present
                               : output[slot * kOutputsPerSlot + kMovedOutput] > 0.5f;
      y[i][j] = output[j];
      m[i][j] = learned ? 1.0f : 0.0f;
    }
  }
  return t;
}

// The slots whose columns share normalisation statistics: the slid box, the held box, and the
// others. Any other box can sit in any later slot, so one column's own statistics would come
// from the few piles that fill it, and a common move there would look like a huge one.
int SlotGroup(int slot) { return std::min(slot, 2); }

// Mean and scale of each column: per-slot columns pooled over the present slots of their group,
// the trailing (action) columns one by one; a constant column keeps scale 1. The presence flag
// (`presence_feature`, when set) is left as it is: mean 0, scale 1.
std::pair<torch::Tensor, torch::Tensor> PooledStatistics(const torch::Tensor& data,
                                                         const torch::Tensor& present, int per_slot,
                                                         int presence_feature) {
  const int64_t n = data.size(0), columns = data.size(1);
  auto d = data.accessor<float, 2>();
  auto p = present.accessor<float, 2>();
  constexpr int kGroups = 3;
  const int64_t slot_columns = static_cast<int64_t>(kSlots) * per_slot;
  std::vector<double> sum(kGroups * per_slot, 0.0), squares(kGroups * per_slot, 0.0),
      count(kGroups * per_slot, 0.0);
  std::vector<double> trailing_sum(columns - slot_columns, 0.0),
      trailing_squares(columns - slot_columns, 0.0);
  for (int64_t i = 0; i < n; ++i) {
    for (int k = 0; k < kSlots; ++k) {
      if (p[i][k] == 0.0f) continue;
      for (int j = 0; j < per_slot; ++j) {
        const double v = d[i][k * per_slot + j];
        const int g = SlotGroup(k) * per_slot + j;
        sum[g] += v;
        squares[g] += v * v;
        count[g] += 1.0;
      }
    }
    for (int64_t c = slot_columns; c < columns; ++c) {
      trailing_sum[c - slot_columns] += d[i][c];
      trailing_squares[c - slot_columns] += static_cast<double>(d[i][c]) * d[i][c];
    }
  }
  auto moments = [](double s, double q, double c) {
    const double mean = c > 0 ? s / c : 0.0;
    const double spread = c > 0 ? std::sqrt(std::max(0.0, q / c - mean * mean)) : 0.0;
    return std::pair{mean, spread < 1e-6 ? 1.0 : spread};
  };
  torch::Tensor mean = torch::zeros({columns}), scale = torch::ones({columns});
  for (int k = 0; k < kSlots; ++k) {
    for (int j = 0; j < per_slot; ++j) {
      if (j == presence_feature) continue;
      const int g = SlotGroup(k) * per_slot + j;
      const auto [m, sd] = moments(sum[g], squares[g], count[g]);
      mean[k * per_slot + j] = m;
      scale[k * per_slot + j] = sd;
    }
  }
  for (int64_t c = slot_columns; c < columns; ++c) {
    const auto [m, sd] = moments(trailing_sum[c - slot_columns], trailing_squares[c - slot_columns],
                                 static_cast<double>(n));
    mean[c] = m;
    scale[c] = sd;
  }
  return {mean, scale};
}

// Which slots hold a box, one row per input row (from the presence flags).
torch::Tensor Presence(const torch::Tensor& x) {
  return x.slice(1, 0, kSlots * kFeaturesPerSlot)
      .view({x.size(0), kSlots, kFeaturesPerSlot})
      .select(2, kPresenceFeature);
}

// The per-slot motion columns and the moved-flag column of an output batch.
torch::Tensor Motion(const torch::Tensor& y) {
  return y.view({y.size(0), kSlots, kOutputsPerSlot}).slice(2, 0, kMovedOutput);
}
torch::Tensor MovedFlag(const torch::Tensor& y) {
  return y.view({y.size(0), kSlots, kOutputsPerSlot}).select(2, kMovedOutput);
}

torch::Tensor MaskedMean(const torch::Tensor& loss, const torch::Tensor& mask) {
  return (loss * mask).sum() / mask.sum().clamp_min(1.0);
}

// The motion's loss (the paper's squared error, or Huber's: quadratic within one standard
// deviation, linear beyond) on the boxes that moved, plus the moved flag's cross-entropy on
// every box.
torch::Tensor Loss(const std::string& kind, const torch::Tensor& prediction,
                   const torch::Tensor& target, const torch::Tensor& mask) {
  const torch::Tensor e = Motion(prediction) - Motion(target);
  const torch::Tensor motion = kind == "huber"
                                   ? torch::where(e.abs() < 1.0, 0.5 * e.pow(2), e.abs() - 0.5)
                               : kind == "l1" ? e.abs()
                                              : e.pow(2);
  const torch::Tensor flag = torch::binary_cross_entropy_with_logits(
      MovedFlag(prediction), MovedFlag(target), {}, {}, at::Reduction::None);
  return MaskedMean(motion, Motion(mask)) + MaskedMean(flag, MovedFlag(mask));
}

}  // namespace

double RobustSigma(std::vector<double> magnitudes) {
  if (magnitudes.empty()) return 0.0;
  const auto middle = magnitudes.begin() + static_cast<std::ptrdiff_t>(magnitudes.size() / 2);
  std::nth_element(magnitudes.begin(), middle, magnitudes.end());
  return 1.4826 * *middle;
}

struct MlpModel::Impl {
  std::vector<int> hidden;
  FeatureConfig features;
  mutable torch::nn::Sequential net{nullptr};  // forward() is not const in LibTorch
  torch::Tensor in_mean, in_std, out_mean, out_std;
  double sigma_target = 0.0;
  double sigma_others = 0.0;
  // Tells this network's memoised outputs from another's and from its own before a Pack().
  uint64_t id = 0;

  // Normalised inputs; an absent slot's features are all zero, its presence flag included.
  torch::Tensor Normalise(const torch::Tensor& x) const {
    const torch::Tensor slot_mask = Presence(x).repeat_interleave(kFeaturesPerSlot, 1);
    const torch::Tensor mask =
        torch::cat({slot_mask, torch::ones({x.size(0), kActionFeatures})}, 1);
    return (x - in_mean) / in_std * mask;
  }

  // Motion in metres and radians, the moved flag as a probability.
  torch::Tensor Forward(const torch::Tensor& x) const {
    torch::NoGradGuard no_grad;
    const torch::Tensor y = net->forward(Normalise(x)) * out_std + out_mean;
    MovedFlag(y).sigmoid_();
    return y;
  }

  // Inference without LibTorch: the same network on packed weights (`dense`) and the same
  // normalisation, so that a call costs arithmetic rather than dispatch and packing.
  DenseForward dense;
  std::vector<float> in_mean_f, in_std_f, out_mean_f, out_std_f;

  void Pack() {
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

  // Rows of raw inputs in `x` (normalised in place) to rows of outputs in `y`, as Forward.
  void ForwardPacked(std::vector<float>& x, int n, std::vector<float>& y,
                     DenseForward::Kernels kernels = DenseForward::Kernels::kBest) const {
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
    dense.Forward(x.data(), n, y.data(), kernels);
    for (int i = 0; i < n; ++i) {
      float* row = y.data() + static_cast<size_t>(i) * kOutputSize;
      for (int j = 0; j < kOutputSize; ++j) {
        row[j] = row[j] * out_std_f[j] + out_mean_f[j];
        if (j % kOutputsPerSlot == kMovedOutput) row[j] = 1.0f / (1.0f + std::exp(-row[j]));
      }
    }
  }
};

MlpModel::MlpModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MlpModel::~MlpModel() = default;
MlpModel::MlpModel(MlpModel&&) noexcept = default;
MlpModel& MlpModel::operator=(MlpModel&&) noexcept = default;

double MlpModel::target_sigma_m() const { return impl_->sigma_target; }
double MlpModel::others_sigma_m() const { return impl_->sigma_others; }
const std::vector<int>& MlpModel::hidden() const { return impl_->hidden; }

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
  impl_->ForwardPacked(x, static_cast<int>(n), y, kernels);
  return y;
}

MlpModel MlpModel::Train(const std::vector<Sample>& samples, const TrainConfig& config,
                         std::vector<EpochLoss>* history,
                         const std::function<void(const EpochLoss&)>& progress) {
  if (samples.empty()) throw core::InputError("--data", "", "no samples to train on");
  if (config.loss != "mse" && config.loss != "huber" && config.loss != "l1") {
    throw core::InputError("--loss", "",
                           fmt::format("\"{}\" is not mse, huber or l1", config.loss));
  }
  torch::manual_seed(config.seed);
  core::Rng rng(config.seed);

  // The validation split: a seeded shuffle, the first share held out.
  std::vector<int64_t> order(samples.size());
  std::iota(order.begin(), order.end(), 0);
  for (size_t k = order.size(); k > 1; --k) {
    std::swap(order[k - 1], order[rng.UniformInt(static_cast<int>(k))]);
  }
  const int64_t n = static_cast<int64_t>(samples.size());
  const int64_t n_validation =
      n >= 2 ? std::clamp<int64_t>(std::llround(config.validation_fraction * n), 1, n - 1) : 0;
  std::vector<Sample> train_samples, validation_samples;
  for (int64_t i = 0; i < n; ++i) {
    (i < n_validation ? validation_samples : train_samples).push_back(samples[order[i]]);
  }
  if (config.mirror) {
    const size_t recorded = train_samples.size();
    for (size_t i = 0; i < recorded; ++i) train_samples.push_back(Mirrored(train_samples[i]));
  }
  const Tensors train = ToTensors(train_samples, config.max_target_translation_m, config.features);
  const Tensors validation =
      ToTensors(validation_samples, config.max_target_translation_m, config.features);

  auto impl = std::make_unique<Impl>();
  impl->features = config.features;
  impl->hidden = config.hidden;
  impl->net = BuildNetwork(config.hidden);
  std::tie(impl->in_mean, impl->in_std) =
      PooledStatistics(train.x, Presence(train.x), kFeaturesPerSlot, kPresenceFeature);
  std::tie(impl->out_mean, impl->out_std) = PooledStatistics(
      train.y, MovedFlag(train.mask * train.y).contiguous(), kOutputsPerSlot, kMovedOutput);
  const torch::Tensor x = impl->Normalise(train.x);
  const torch::Tensor y = (train.y - impl->out_mean) / impl->out_std;
  const torch::Tensor vx = impl->Normalise(validation.x);
  const torch::Tensor vy = (validation.y - impl->out_mean) / impl->out_std;

  torch::optim::Adam optimizer(impl->net->parameters(),
                               torch::optim::AdamOptions(config.learning_rate));
  const int64_t n_train = x.size(0);
  std::vector<int64_t> batch_order(n_train);
  std::iota(batch_order.begin(), batch_order.end(), 0);
  // The weights of the epoch with the lowest validation loss (config.keep_best).
  double best_validation = std::numeric_limits<double>::infinity();
  std::vector<torch::Tensor> best_weights;
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    for (size_t k = batch_order.size(); k > 1; --k) {
      std::swap(batch_order[k - 1], batch_order[rng.UniformInt(static_cast<int>(k))]);
    }
    const torch::Tensor permutation = torch::tensor(batch_order, torch::kLong);
    double total = 0.0;
    for (int64_t start = 0; start < n_train; start += config.batch_size) {
      const int64_t end = std::min<int64_t>(start + config.batch_size, n_train);
      const torch::Tensor index = permutation.slice(0, start, end);
      optimizer.zero_grad();
      const torch::Tensor loss = Loss(config.loss, impl->net->forward(x.index_select(0, index)),
                                      y.index_select(0, index), train.mask.index_select(0, index));
      loss.backward();
      optimizer.step();
      total += loss.item<double>() * static_cast<double>(end - start);
    }
    EpochLoss record{epoch, total / static_cast<double>(n_train), 0.0};
    if (n_validation > 0) {
      torch::NoGradGuard no_grad;
      record.validation =
          Loss(config.loss, impl->net->forward(vx), vy, validation.mask).item<double>();
    }
    if (history) history->push_back(record);
    if (progress) progress(record);
    if (config.keep_best && n_validation > 0 && record.validation < best_validation) {
      best_validation = record.validation;
      torch::NoGradGuard no_grad;
      best_weights.clear();
      for (const torch::Tensor& p : impl->net->parameters()) best_weights.push_back(p.clone());
    }
  }
  if (!best_weights.empty()) {
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> parameters = impl->net->parameters();
    for (size_t i = 0; i < parameters.size(); ++i) parameters[i].copy_(best_weights[i]);
  }

  // The translation noise: the robust spread (1.4826 × the median absolute residual, a normal
  // distribution's σ) of the validation residuals of the boxes that moved, per axis, target and
  // others. The network predicts the median outcome, and the rare outcomes far from it (a box
  // blocked, a fall) are the moved flag's and the median's to predict: their squares made the
  // root mean square 5–10 times the typical error (docs/decisions.md, "The model's noise").
  if (n_validation > 0) {
    const torch::Tensor residual = impl->Forward(validation.x) - validation.y;
    auto r = residual.accessor<float, 2>();
    auto m = validation.mask.accessor<float, 2>();
    std::vector<double> magnitudes[2];
    for (int64_t i = 0; i < residual.size(0); ++i) {
      for (int k = 0; k < kSlots; ++k) {
        if (m[i][k * kOutputsPerSlot] == 0.0f) continue;  // absent or did not move
        for (int axis = 0; axis < 2; ++axis) {
          magnitudes[k == 0 ? 0 : 1].push_back(std::abs(r[i][k * kOutputsPerSlot + axis]));
        }
      }
    }
    impl->sigma_target = RobustSigma(magnitudes[0]);
    impl->sigma_others = RobustSigma(magnitudes[1]);
  }
  impl->Pack();
  return MlpModel(std::move(impl));
}

std::vector<core::State> MlpModel::PredictSlots(const std::vector<core::State>& slots,
                                                const std::vector<SlideAction>& actions,
                                                core::Rng* noise) const {
  std::vector<core::State> out;
  PredictSlotsInto(slots, actions, noise, &out);
  return out;
}

void MlpModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                const std::vector<SlideAction>& actions, core::Rng* noise,
                                std::vector<core::State>* out) const {
  const int64_t n = static_cast<int64_t>(slots.size());
  out->resize(slots.size());
  if (n == 0) return;
  thread_local std::vector<float> x, y;
  if (n == 1) {
    // The planner's call, memoised: the same piles recur (the root belief's few distinct
    // particles, and what removes leave of them), and the outputs are a function of the pile and
    // the slide. Per thread, and per network (`id`).
    struct Memo {
      uint64_t owner = 0;
      OutputMemo outputs{kMemoKeys, kOutputSize, kMemoSlots};
    };
    thread_local Memo memo;
    if (memo.owner != impl_->id) {
      memo = Memo();
      memo.owner = impl_->id;
    }
    double key[kMemoKeys];
    MemoKey(slots[0], actions[0], key);
    bool hit = false;
    float* stored = memo.outputs.Lookup(key, &hit);
    if (hit) {
      y.assign(stored, stored + kOutputSize);
    } else {
      x.resize(kInputSize);
      EncodeInput(slots[0], actions[0], x.data(), impl_->features);
      impl_->ForwardPacked(x, 1, y);
      std::copy(y.begin(), y.begin() + kOutputSize, stored);
    }
  } else {
    x.resize(static_cast<size_t>(n) * kInputSize);
    for (int64_t i = 0; i < n; ++i) {
      EncodeInput(slots[i], actions[i], x.data() + i * kInputSize, impl_->features);
    }
    impl_->ForwardPacked(x, static_cast<int>(n), y);
  }
  for (int64_t i = 0; i < n; ++i) {
    float* row = y.data() + i * kOutputSize;  // this thread's own buffer: sampled in place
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

void MlpModel::Save(const std::filesystem::path& path) const {
  torch::serialize::OutputArchive archive;
  archive.write("clutterpick_format", torch::tensor({kFormatVersion}));
  archive.write("input_size", torch::tensor({static_cast<int64_t>(kInputSize)}));
  archive.write("output_size", torch::tensor({static_cast<int64_t>(kOutputSize)}));
  archive.write("features", torch::tensor({std::bit_cast<int64_t>(Fingerprint(impl_->features))}));
  std::vector<int64_t> hidden(impl_->hidden.begin(), impl_->hidden.end());
  archive.write("hidden", torch::tensor(hidden));
  archive.write("in_mean", impl_->in_mean);
  archive.write("in_std", impl_->in_std);
  archive.write("out_mean", impl_->out_mean);
  archive.write("out_std", impl_->out_std);
  archive.write("sigma", torch::tensor({impl_->sigma_target, impl_->sigma_others}, torch::kDouble));
  torch::serialize::OutputArchive weights;
  impl_->net->save(weights);
  archive.write("network", weights);
  core::WriteFileAtomically(
      path, [&](const std::filesystem::path& temporary) { archive.save_to(temporary.string()); });
}

MlpModel MlpModel::Load(const std::filesystem::path& path, const FeatureConfig& features) {
  const std::string name = path.string();
  if (!std::filesystem::exists(path)) throw core::InputError(name, "", "no such file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(name);
  } catch (const c10::Error&) {
    throw core::InputError(name, "",
                           "not a clutterpick model file (unreadable: truncated or another "
                           "format)");
  }
  auto read = [&](const std::string& key) {
    torch::Tensor value;
    if (!archive.try_read(key, value)) {
      throw core::InputError(name, key, "missing: not a clutterpick model file");
    }
    return value;
  };
  if (read("clutterpick_format").item<int64_t>() != kFormatVersion) {
    throw core::InputError(name, "clutterpick_format",
                           fmt::format("version {} is not the supported {}",
                                       read("clutterpick_format").item<int64_t>(), kFormatVersion));
  }
  const int64_t inputs = read("input_size").item<int64_t>();
  if (inputs != kInputSize) {
    throw core::InputError(
        name, "input_size",
        fmt::format("the model takes {} inputs; this program's features are "
                    "{} ({} slots of {}, {} action columns and {} of the hands' contacts)",
                    inputs, kInputSize, kSlots, kFeaturesPerSlot, kActionColumns,
                    kContactFeatures));
  }
  const int64_t outputs = read("output_size").item<int64_t>();
  if (outputs != kOutputSize) {
    throw core::InputError(
        name, "output_size",
        fmt::format("the model gives {} outputs, expected {}", outputs, kOutputSize));
  }
  const uint64_t fingerprint = std::bit_cast<uint64_t>(read("features").item<int64_t>());
  if (fingerprint != Fingerprint(features)) {
    throw core::InputError(
        name, "features",
        fmt::format("trained with features or hands {:016x}, but this program's are {:016x} "
                    "(the hands' geometry or the encoding changed: retrain the model)",
                    fingerprint, Fingerprint(features)));
  }
  auto impl = std::make_unique<Impl>();
  impl->features = features;
  const torch::Tensor hidden = read("hidden");
  for (int64_t i = 0; i < hidden.numel(); ++i) {
    const int64_t h = hidden[i].item<int64_t>();
    if (h <= 0 || h > 1 << 16) {
      throw core::InputError(name, "hidden", fmt::format("layer width {} is not sensible", h));
    }
    impl->hidden.push_back(static_cast<int>(h));
  }
  impl->net = BuildNetwork(impl->hidden);
  impl->in_mean = read("in_mean");
  impl->in_std = read("in_std");
  impl->out_mean = read("out_mean");
  impl->out_std = read("out_std");
  for (const auto& [key, tensor, size] : {std::tuple{"in_mean", impl->in_mean, kInputSize},
                                          std::tuple{"in_std", impl->in_std, kInputSize},
                                          std::tuple{"out_mean", impl->out_mean, kOutputSize},
                                          std::tuple{"out_std", impl->out_std, kOutputSize}}) {
    if (tensor.numel() != size) {
      throw core::InputError(name, key,
                             fmt::format("has {} values, expected {}", tensor.numel(), size));
    }
  }
  const torch::Tensor sigma = read("sigma");
  if (sigma.numel() != 2) throw core::InputError(name, "sigma", "expected 2 values");
  impl->sigma_target = sigma[0].item<double>();
  impl->sigma_others = sigma[1].item<double>();
  torch::serialize::InputArchive weights;
  if (!archive.try_read("network", weights)) {
    throw core::InputError(name, "network", "missing: not a clutterpick model file");
  }
  try {
    impl->net->load(weights);
  } catch (const c10::Error& e) {
    throw core::InputError(name, "network",
                           "weights do not fit the layers the file declares (a damaged file?)");
  }
  impl->net->eval();
  impl->Pack();
  return MlpModel(std::move(impl));
}

void SetInferenceThreads(int threads) { torch::set_num_threads(std::max(1, threads)); }

}  // namespace clutterpick::model
