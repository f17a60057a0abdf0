#include "clutterpick/model/transition_model.h"

#include <algorithm>
#include <cmath>

namespace clutterpick::model {

namespace {

// How many equal steps a slide of `distance_m` takes for a model covering at most `max_step_m`.
int StepsFor(double distance_m, double max_step_m) {
  if (!(distance_m > max_step_m * (1.0 + 1e-9))) return 1;
  return static_cast<int>(std::ceil(distance_m / max_step_m - 1e-9));
}

SlideAction StepAction(const core::Slide& slide, int steps) {
  return {core::SlideDirectionAngle(slide.direction), slide.distance_m / steps,
          slide.support != core::kNoSupport};
}

}  // namespace

void TransitionModel::PredictInto(const core::State& state, const core::Slide& slide,
                                  core::Rng* noise, Workspace& ws, core::State* out) const {
  const int steps = StepsFor(slide.distance_m, max_step_m());
  ws.slots.resize(1);
  ws.actions.assign(1, StepAction(slide, steps));
  *out = state;
  for (int step = 0; step < steps; ++step) {
    ws.between = *out;
    SlotOrderInto(ws.between, 0, slide.support, &ws.order, &ws.others);
    ToSlotsInto(ws.between, ws.order, &ws.slots[0]);
    PredictSlotsInto(ws.slots, ws.actions, noise, ws, &ws.predicted);
    ws.predictions += static_cast<long>(ws.slots.size());
    for (size_t k = 0; k < ws.order.size(); ++k) {
      out->objects[ws.order[k]] = ws.predicted[0].objects[k];
    }
  }
}

std::vector<core::State> TransitionModel::PredictBatch(const std::vector<core::State>& states,
                                                       const std::vector<core::Slide>& slides,
                                                       core::Rng* noise, Workspace& ws) const {
  std::vector<core::State> out = states;
  int most_steps = 1;
  for (const core::Slide& slide : slides) {
    most_steps = std::max(most_steps, StepsFor(slide.distance_m, max_step_m()));
  }
  // Step by step, each call batching the slides that still have a step to go.
  for (int step = 0; step < most_steps; ++step) {
    ws.stepping.clear();
    for (size_t i = 0; i < states.size(); ++i) {
      if (step < StepsFor(slides[i].distance_m, max_step_m())) ws.stepping.push_back(i);
    }
    const size_t n = ws.stepping.size();
    ws.slots.resize(n);
    ws.actions.resize(n);
    if (ws.orders.size() < n) ws.orders.resize(n);
    for (size_t m = 0; m < n; ++m) {
      const size_t i = ws.stepping[m];
      SlotOrderInto(out[i], 0, slides[i].support, &ws.orders[m], &ws.others);
      ToSlotsInto(out[i], ws.orders[m], &ws.slots[m]);
      ws.actions[m] = StepAction(slides[i], StepsFor(slides[i].distance_m, max_step_m()));
    }
    PredictSlotsInto(ws.slots, ws.actions, noise, ws, &ws.predicted);
    ws.predictions += static_cast<long>(ws.slots.size());
    for (size_t m = 0; m < ws.stepping.size(); ++m) {
      for (size_t k = 0; k < ws.orders[m].size(); ++k) {
        out[ws.stepping[m]].objects[ws.orders[m][k]] = ws.predicted[m].objects[k];
      }
    }
  }
  return out;
}

core::State TransitionModel::Predict(const core::State& state, const core::Slide& slide,
                                     core::Rng* noise) const {
  Workspace ws;
  core::State out;
  PredictInto(state, slide, noise, ws, &out);
  return out;
}

std::vector<core::State> TransitionModel::PredictBatch(const std::vector<core::State>& states,
                                                       const std::vector<core::Slide>& slides,
                                                       core::Rng* noise) const {
  Workspace ws;
  return PredictBatch(states, slides, noise, ws);
}

std::vector<core::State> TransitionModel::PredictSlots(const std::vector<core::State>& slots,
                                                       const std::vector<SlideAction>& actions,
                                                       core::Rng* noise) const {
  Workspace ws;
  std::vector<core::State> out;
  PredictSlotsInto(slots, actions, noise, ws, &out);
  return out;
}

void StaticModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                   const std::vector<SlideAction>& actions, core::Rng*, Workspace&,
                                   std::vector<core::State>* out) const {
  out->resize(slots.size());
  for (size_t i = 0; i < slots.size(); ++i) {
    const SlideAction& a = actions[i];
    (*out)[i] = slots[i];
    (*out)[i].objects[0].pos +=
        a.distance_m * core::Vec3(std::cos(a.angle_rad), std::sin(a.angle_rad), 0.0);
  }
}

}  // namespace clutterpick::model
