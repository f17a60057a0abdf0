#pragma once

#include <memory>
#include <vector>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/state.h"

namespace clutterpick::perception {

// What the camera would show of one box of a state: the paper's observation model Z, computed
// from geometry instead of a rendered image. The visible part of a top is its rectangle minus
// the perspective silhouettes of the higher boxes projected onto its plane through the camera
// centre, so a tall box hides what lies beyond it exactly as it does in the image.
struct PredictedBox {
  bool visible = false;
  core::Vec2 center = core::Vec2::Zero();  // bounding box of the visible part, in the box's frame
  double yaw = 0.0;
  core::Vec2 size = core::Vec2::Zero();
  double visible_area_m2 = 0.0;
  double visible_fraction = 0.0;
};

// The scratch of a prediction: grown by the first predictions, then reused without allocating.
// A caller that predicts often (the planner's search) keeps one per thread and passes it in.
class ObservationWorkspace {
 public:
  ObservationWorkspace();
  ~ObservationWorkspace();
  ObservationWorkspace(ObservationWorkspace&&) noexcept;
  ObservationWorkspace& operator=(ObservationWorkspace&&) noexcept;

  struct Buffers;  // observation_model.cc
  Buffers& buffers() { return *buffers_; }

 private:
  std::unique_ptr<Buffers> buffers_;
};

// One entry per object of the state (absent objects are not visible), into `predicted`. A top is
// visible when more than `min_visible_area_m2` of it can be seen (segmentation's smallest
// region).
void PredictObservationInto(const core::State& state, const cell::CameraIntrinsics& camera,
                            ObservationWorkspace& workspace, std::vector<PredictedBox>* predicted,
                            double min_visible_area_m2 = 1.0e-4);
// The same with a workspace of its own (allocates on every call).
std::vector<PredictedBox> PredictObservation(const core::State& state,
                                             const cell::CameraIntrinsics& camera,
                                             double min_visible_area_m2 = 1.0e-4);

// The belief update's test (docs/planner.md): the largest distance between a predicted
// and an observed centre over the boxes both show, matched by colour (`colors[i]` is object i's);
// infinity when a box is seen where the prediction hides it or the other way round. Tops too
// small to be certain of either way (less than `marginal_area_m2` visible) are not compared.
double ObservationError(const std::vector<PredictedBox>& predicted,
                        const std::vector<core::Rgb>& colors, const core::Observation& observed,
                        double marginal_area_m2 = 3.0e-4);

}  // namespace clutterpick::perception
