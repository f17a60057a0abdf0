#pragma once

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
  double seconds_per_sample = 0.0;
};

ModelErrors EvaluateModel(const TransitionModel& model, const std::vector<Sample>& samples,
                          int batch_size = 256);

}  // namespace clutterpick::model
