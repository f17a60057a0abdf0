#pragma once

#include <cstdint>
#include <vector>

#include "clutterpick/model/dataset.h"
#include "clutterpick/model/transition_model.h"

namespace clutterpick::model {

// Errors of a model's mean prediction of the final state against the recorded one.
struct ModelErrors {
  double pos_mae_mm = 0.0;            // all present objects: mean distance between centres
  double others_pos_mae_mm = 0.0;     // the boxes that were not slid
  double target_pos_mae_mm = 0.0;     // the slid box
  double yaw_mae_deg = 0.0;           // all present objects, modulo pi
  double others_pos_median_mm = 0.0;  // the median of the others' errors (robust to falls)
  // Share of the other boxes that truly moved more than 6 cm (fell or were pushed far): the
  // events that dominate the mean errors.
  double others_far_share = 0.0;
  // The held box (slot 1 of a held slide): the supporter keeps it still, unless the slid box's
  // drag turns it about the fingertip.
  double held_pos_mae_mm = 0.0;
  long held_boxes = 0;
  double seconds_per_sample = 0.0;
  // Per sample, in the samples' order: the sum of the others' errors (mm), for intervals over
  // samples.
  std::vector<double> others_error_sums_mm;
};

ModelErrors EvaluateModel(const TransitionModel& model, const std::vector<Sample>& samples,
                          int batch_size = 256);

// The ratio sum(a) / sum(b) of two models' per-sample error sums on the same samples, and its
// percentile bootstrap interval: `draws` resamplings of the samples with replacement, seeded.
// NaN where there is no ratio: sum(b) is 0 (a resampling whose sum(b) is 0 is left out).
// A few boxes that fall make about half of the others' mean error, so on a few hundred samples
// this ratio is uncertain by several hundredths, and a bar on it needs its interval.
struct RatioInterval {
  double ratio = 0.0;
  double low = 0.0;
  double high = 0.0;
};
RatioInterval BootstrapRatio(const std::vector<double>& a, const std::vector<double>& b,
                             double confidence, int draws, uint64_t seed);

}  // namespace clutterpick::model
