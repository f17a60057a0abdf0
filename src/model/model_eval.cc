#include "clutterpick/model/model_eval.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "clutterpick/core/rng.h"

namespace clutterpick::model {

ModelErrors EvaluateModel(const TransitionModel& model, const std::vector<Sample>& samples,
                          int batch_size) {
  ModelErrors errors;
  double pos_sum = 0.0, others_sum = 0.0, target_sum = 0.0, yaw_sum = 0.0, held_sum = 0.0;
  long pos_count = 0, others_count = 0, target_count = 0, far = 0;
  std::vector<double> others_errors;
  const auto start = std::chrono::steady_clock::now();
  for (size_t first = 0; first < samples.size(); first += batch_size) {
    const size_t last = std::min(samples.size(), first + batch_size);
    std::vector<core::State> before;
    std::vector<SlideAction> actions;
    for (size_t i = first; i < last; ++i) {
      before.push_back(samples[i].before);
      actions.push_back(samples[i].action);
    }
    const std::vector<core::State> predicted = model.PredictSlots(before, actions, nullptr);
    for (size_t i = first; i < last; ++i) {
      double& others_error_sum = errors.others_error_sums_mm.emplace_back(0.0);
      const core::State& truth = samples[i].after;
      const core::State& guess = predicted[i - first];
      for (int k = 0; k < kSlots; ++k) {
        if (!samples[i].before.objects[k].present) continue;
        const double error_mm = 1e3 * (guess.objects[k].pos - truth.objects[k].pos).norm();
        pos_sum += error_mm;
        ++pos_count;
        (k == 0 ? target_sum : others_sum) += error_mm;
        if (k == 1 && samples[i].action.supported) {
          held_sum += error_mm;
          ++errors.held_boxes;
        }
        if (k > 0) {
          others_errors.push_back(error_mm);
          others_error_sum += error_mm;
          far += (truth.objects[k].pos - samples[i].before.objects[k].pos).norm() > 0.06;
        }
        ++(k == 0 ? target_count : others_count);
        yaw_sum += core::YawDistance(guess.objects[k].yaw, truth.objects[k].yaw) * 180.0 /
                   std::numbers::pi;
      }
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  errors.pos_mae_mm = pos_count ? pos_sum / pos_count : 0.0;
  errors.others_pos_mae_mm = others_count ? others_sum / others_count : 0.0;
  errors.target_pos_mae_mm = target_count ? target_sum / target_count : 0.0;
  errors.yaw_mae_deg = pos_count ? yaw_sum / pos_count : 0.0;
  errors.held_pos_mae_mm = errors.held_boxes ? held_sum / errors.held_boxes : 0.0;
  if (!others_errors.empty()) {
    std::nth_element(others_errors.begin(), others_errors.begin() + others_errors.size() / 2,
                     others_errors.end());
    errors.others_pos_median_mm = others_errors[others_errors.size() / 2];
    errors.others_far_share = static_cast<double>(far) / others_errors.size();
  }
  errors.seconds_per_sample = samples.empty() ? 0.0 : seconds / samples.size();
  return errors;
}

RatioInterval BootstrapRatio(const std::vector<double>& a, const std::vector<double>& b,
                             double confidence, int draws, uint64_t seed) {
  if (a.size() != b.size() || a.empty() || draws < 1 || !(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument(
        "BootstrapRatio: equal, non-empty samples and a confidence in (0, 1)");
  }
  RatioInterval out;
  const double total_b = std::accumulate(b.begin(), b.end(), 0.0);
  out.ratio = total_b > 0.0 ? std::accumulate(a.begin(), a.end(), 0.0) / total_b
                            : std::numeric_limits<double>::quiet_NaN();
  core::Rng rng(seed);
  const int n = static_cast<int>(a.size());
  std::vector<double> resampled;
  resampled.reserve(draws);
  for (int d = 0; d < draws; ++d) {
    double sum_a = 0.0, sum_b = 0.0;
    for (int j = 0; j < n; ++j) {
      const int i = rng.UniformInt(n);
      sum_a += a[i];
      sum_b += b[i];
    }
    // A resampling with nothing in the denominator has no ratio (and NaN cannot be sorted).
    if (sum_b > 0.0) resampled.push_back(sum_a / sum_b);
  }
  if (resampled.empty()) {
    out.low = out.high = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  std::sort(resampled.begin(), resampled.end());
  // The percentiles' nearest ranks.
  const long last = static_cast<long>(resampled.size()) - 1;
  auto rank = [&](double q) { return resampled[std::clamp<long>(std::lround(q * last), 0, last)]; };
  out.low = rank(0.5 * (1.0 - confidence));
  out.high = rank(0.5 * (1.0 + confidence));
  return out;
}

}  // namespace clutterpick::model
