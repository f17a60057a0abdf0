#pragma once

#include <limits>
#include <string>
#include <vector>

#include "clutterpick/core/action.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/dataset.h"
#include "clutterpick/model/encoding.h"
#include "clutterpick/model/workspace.h"

namespace clutterpick::model {

// The planner's model of how the pile moves when the target is slid (docs/model.md). A model is
// const while it predicts: what a prediction writes lives in the Workspace passed in, one per
// thread, so that threads may share one model.
class TransitionModel {
 public:
  virtual ~TransitionModel() = default;
  virtual std::string name() const = 0;

  // Required: predictions for states in slot order (the moved box in slot 0, the held one in
  // slot 1 when `actions[i].supported`) into `out`, whose states' buffers are reused. With
  // `noise`, draws the model's noise from it; with nullptr, the mean prediction.
  virtual void PredictSlotsInto(const std::vector<core::State>& slots,
                                const std::vector<SlideAction>& actions, core::Rng* noise,
                                Workspace& ws, std::vector<core::State>* out) const = 0;

  // The longest slide one prediction covers; a longer one is predicted as equal steps no longer
  // than this, one after another. Default: any length at once.
  virtual double max_step_m() const { return std::numeric_limits<double>::infinity(); }

  // The state (State order, target first) after `slide` of the target into `out`: nothing
  // allocated here once `ws` is warm, nor by a model whose PredictSlotsInto allocates nothing
  // of its own (the network's library aside).
  void PredictInto(const core::State& state, const core::Slide& slide, core::Rng* noise,
                   Workspace& ws, core::State* out) const;
  // Many at once: one batched call of the model per step.
  std::vector<core::State> PredictBatch(const std::vector<core::State>& states,
                                        const std::vector<core::Slide>& slides, core::Rng* noise,
                                        Workspace& ws) const;

  // The same, each with a workspace of its own (not for a hot loop).
  core::State Predict(const core::State& state, const core::Slide& slide, core::Rng* noise) const;
  std::vector<core::State> PredictBatch(const std::vector<core::State>& states,
                                        const std::vector<core::Slide>& slides,
                                        core::Rng* noise) const;
  std::vector<core::State> PredictSlots(const std::vector<core::State>& slots,
                                        const std::vector<SlideAction>& actions,
                                        core::Rng* noise) const;
};

// The naive baseline: only the target moves, by the commanded vector.
class StaticModel final : public TransitionModel {
 public:
  std::string name() const override { return "static"; }
  void PredictSlotsInto(const std::vector<core::State>& slots,
                        const std::vector<SlideAction>& actions, core::Rng* noise, Workspace& ws,
                        std::vector<core::State>* out) const override;
};

}  // namespace clutterpick::model
