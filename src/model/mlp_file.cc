// The learned model's file: a LibTorch archive of the layout, the cell the inputs encode, the
// normalisation, the noise and the weights.
#include <torch/torch.h>

#include <bit>
#include <cmath>
#include <tuple>

#include <fmt/format.h>

#include "clutterpick/core/error.h"
#include "clutterpick/core/files.h"
#include "clutterpick/model/mlp_model.h"
#include "mlp_network.h"

namespace clutterpick::model {

namespace {

// The model file's format; files of another are refused. 2: slide-frame features, statistics
// pooled over slot groups, a moved flag per box. 3: a rule-of-thumb carry and support margins.
// 4: where the hands touch (the supporting fingertip, the drag on the held box, the press point).
// 5: the fingerprint of the features and the hands they were computed with. 6: "resting on" is
// cell::RestsOn (an overlap of more than the support tolerance), and the cell's values the
// inputs encode, by name.
constexpr int64_t kFormatVersion = 6;

// An archive's entries, each read or refused with the file's name.
class Reader {
 public:
  explicit Reader(const std::filesystem::path& path) : name_(path.string()) {
    if (!std::filesystem::exists(path)) throw core::InputError(name_, "", "no such file");
    try {
      archive_.load_from(name_);
    } catch (const c10::Error&) {
      throw core::InputError(name_, "",
                             "not a clutterpick model file (unreadable: truncated or another "
                             "format)");
    }
  }
  const std::string& name() const { return name_; }
  torch::Tensor Read(const std::string& key) {
    torch::Tensor value;
    if (!archive_.try_read(key, value)) Missing(key);
    return value;
  }
  // A tensor of `size` values.
  torch::Tensor Read(const std::string& key, int64_t size) {
    torch::Tensor value = Read(key);
    if (value.numel() != size) {
      throw core::InputError(name_, key,
                             fmt::format("has {} values, expected {}", value.numel(), size));
    }
    return value;
  }
  void ReadArchive(const std::string& key, torch::serialize::InputArchive& out) {
    if (!archive_.try_read(key, out)) Missing(key);
  }

 private:
  [[noreturn]] void Missing(const std::string& key) const {
    throw core::InputError(name_, key, "missing: not a clutterpick model file");
  }
  std::string name_;
  torch::serialize::InputArchive archive_;
};

// The format and the sizes of the inputs and outputs.
void CheckLayout(Reader& file) {
  const int64_t version = file.Read("clutterpick_format").item<int64_t>();
  if (version != kFormatVersion) {
    throw core::InputError(
        file.name(), "clutterpick_format",
        fmt::format("version {} is not the supported {}", version, kFormatVersion));
  }
  const int64_t inputs = file.Read("input_size").item<int64_t>();
  if (inputs != kInputSize) {
    throw core::InputError(
        file.name(), "input_size",
        fmt::format("the model takes {} inputs; this program's features are "
                    "{} ({} slots of {}, {} action columns and {} of the hands' contacts)",
                    inputs, kInputSize, kSlots, kFeaturesPerSlot, kActionColumns,
                    kContactFeatures));
  }
  const int64_t outputs = file.Read("output_size").item<int64_t>();
  if (outputs != kOutputSize) {
    throw core::InputError(
        file.name(), "output_size",
        fmt::format("the model gives {} outputs, expected {}", outputs, kOutputSize));
  }
}

// The cell the inputs were encoded for against the one in use: each value it records, then the
// fingerprint (the encoding's own layout and constants).
void CheckCell(Reader& file, const cell::CellConfig& cell) {
  const std::vector<CellValue> in_use = EncodedCellValues(cell);
  const torch::Tensor trained =
      file.Read("cell", static_cast<int64_t>(in_use.size())).to(torch::kDouble);
  for (size_t i = 0; i < in_use.size(); ++i) {
    const double value = trained[static_cast<int64_t>(i)].item<double>();
    if (std::bit_cast<uint64_t>(value) != std::bit_cast<uint64_t>(in_use[i].value)) {
      throw core::InputError(
          file.name(), "cell",
          fmt::format("trained for {} = {}, but the cell in use has {} (retrain the model for "
                      "this cell)",
                      in_use[i].name, value, in_use[i].value));
    }
  }
  const uint64_t fingerprint = std::bit_cast<uint64_t>(file.Read("features").item<int64_t>());
  if (fingerprint != Fingerprint(cell)) {
    throw core::InputError(
        file.name(), "features",
        fmt::format("trained with input features {:016x}, but this program's are {:016x} (the "
                    "encoding changed: retrain the model)",
                    fingerprint, Fingerprint(cell)));
  }
}

// The hidden layers' widths.
std::vector<int> ReadHidden(Reader& file) {
  std::vector<int> widths;
  const torch::Tensor hidden = file.Read("hidden");
  for (int64_t i = 0; i < hidden.numel(); ++i) {
    const int64_t h = hidden[i].item<int64_t>();
    if (h <= 0 || h > 1 << 16) {
      throw core::InputError(file.name(), "hidden",
                             fmt::format("layer width {} is not sensible", h));
    }
    widths.push_back(static_cast<int>(h));
  }
  return widths;
}

}  // namespace

void MlpModel::Save(const std::filesystem::path& path) const {
  torch::serialize::OutputArchive archive;
  archive.write("clutterpick_format", torch::tensor({kFormatVersion}));
  archive.write("input_size", torch::tensor({static_cast<int64_t>(kInputSize)}));
  archive.write("output_size", torch::tensor({static_cast<int64_t>(kOutputSize)}));
  archive.write("features", torch::tensor({std::bit_cast<int64_t>(Fingerprint(impl_->cell))}));
  std::vector<double> cell;
  for (const CellValue& v : EncodedCellValues(impl_->cell)) cell.push_back(v.value);
  archive.write("cell", torch::tensor(cell, torch::kDouble));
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

MlpModel MlpModel::Load(const std::filesystem::path& path, const cell::CellConfig& cell) {
  Reader file(path);
  CheckLayout(file);
  CheckCell(file, cell);
  auto impl = std::make_unique<Impl>();
  impl->cell = cell;
  impl->hidden = ReadHidden(file);
  impl->net = BuildNetwork(impl->hidden);
  impl->in_mean = file.Read("in_mean", kInputSize);
  impl->in_std = file.Read("in_std", kInputSize);
  impl->out_mean = file.Read("out_mean", kOutputSize);
  impl->out_std = file.Read("out_std", kOutputSize);
  const torch::Tensor sigma = file.Read("sigma", 2);
  impl->sigma_target = sigma[0].item<double>();
  impl->sigma_others = sigma[1].item<double>();
  torch::serialize::InputArchive weights;
  file.ReadArchive("network", weights);
  try {
    impl->net->load(weights);
  } catch (const c10::Error&) {
    throw core::InputError(file.name(), "network",
                           "weights do not fit the layers the file declares (a damaged file?)");
  }
  impl->net->eval();
  impl->Pack();
  return MlpModel(std::move(impl));
}

}  // namespace clutterpick::model
