#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "clutterpick/core/state.h"
#include "clutterpick/model/dataset.h"
#include "clutterpick/model/encoding.h"

namespace clutterpick::model {

class OutputMemo;

// What a model outside this module keeps between its calls in a workspace (the physics oracle's
// settled worlds): made by that model at its first call, and its own to cast back.
struct ModelScratch {
  virtual ~ModelScratch() = default;
};

// The dense pass's buffers: two layers' activations, [samples][layer width padded to 16], and
// each block of samples' nonzero inputs.
struct DenseBuffers {
  std::vector<float> activations[2];
  std::vector<int> nonzero;  // [block][inputs]: the indices nonzero in some sample of the block
  std::vector<int> counts;   // [block]: how many
};

// Everything a prediction writes, so that a model stays const and may be shared by threads
// (MuJoCo's mjData beside its mjModel): one workspace per thread, made once and passed to every
// call of the hot loop, in which nothing is then allocated once its buffers have grown. The
// members are the models' own scratch; a caller only owns it and passes it on.
struct Workspace {
  Workspace();
  ~Workspace();
  Workspace(Workspace&&) noexcept;
  Workspace& operator=(Workspace&&) noexcept;

  // TransitionModel::PredictInto and PredictBatch: slot orders and the piles in slot order.
  std::vector<int> order, others;
  std::vector<std::vector<int>> orders;
  std::vector<size_t> stepping;  // the slides of a batch with a step to go
  std::vector<core::State> slots, predicted;
  std::vector<SlideAction> actions;
  core::State between;
  // The network's rows: inputs [n][kInputSize] and outputs [n][kOutputSize].
  std::vector<float> inputs, outputs;
  DenseBuffers dense;
  // One-row outputs by pile, slide and network (OutputMemo), made at the first one-row call.
  std::unique_ptr<OutputMemo> memo;
  // Another model's own kept state (ModelScratch), made at its first call.
  std::unique_ptr<ModelScratch> scratch;
  // Piles predicted through this workspace (one per step of a slide longer than a model's
  // step): the cost a planner reports.
  long predictions = 0;
};

}  // namespace clutterpick::model
