#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/core/action.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/dataset.h"

namespace clutterpick::model {

// --- Slots and features (docs/model.md) ------------------------------------------------

// State indices in slot order for a slide of `moved` with `support` held (core::kNoSupport:
// none): the moved box, the supported box, then the other present boxes by distance to the moved
// one; at most kSlots of them.
std::vector<int> SlotOrder(const core::State& state, int moved, int support);
// The same into `order`, with `others` for the sort: no allocation once they have grown.
void SlotOrderInto(const core::State& state, int moved, int support, std::vector<int>* order,
                   std::vector<int>* others);
// The state rearranged into kSlots slots (absent padding after the objects).
core::State ToSlots(const core::State& state, const std::vector<int>& order);
void ToSlotsInto(const core::State& state, const std::vector<int>& order, core::State* slots);

// Horizontal vectors are expressed in the slide's frame (x along the commanded direction, y to
// its left), so that the same push in another direction looks the same to the network.
// Per slot: x, y (slot 0's absolute, on the table; the others' relative to slot 0, in the
// slide's frame), z, cos and sin of twice the yaw relative to the slide direction, the three
// edges and a presence flag, then the contact relations the paper's network had to learn from
// raw poses: the share of the box's footprint over slot 0's and over slot 1's, and the height of
// its bottom above each one's top (clamped to +-5 cm); and what the commanded slide does to the
// geometry if slot 0 simply moves by it: the share of the footprint over slot 0's new
// footprint, the share still resting on something, and the centre's support margin
// (core::SupportMargin, clamped to +-5 cm; a box on the table +5 cm); and under a rule-of-thumb
// carry (boxes resting on moving ones ride along, boxes in their way are pushed, the held box
// and whatever runs into it stay): whether the box is carried, whether it is blocked, and its
// support margin afterwards. Then the action: direction cos and sin
// (on the table), distance, and the supported box's position relative to slot 0 (x, y, in the
// slide's frame) and its z, zeros when nothing is held. Last, where the hands meet the pile, as
// the world plans it on the same state (cell::SupportContact, PressContact): the supporting
// fingertip relative to the held box's centre (x, y in the slide's frame, and its height above
// the box's bottom); the centre of the held box's contact with slot 0, where slot 0's drag acts
// on it, relative to the same centre (the drag's lever about the fingertip turns the held box,
// and it slides or falls off); and the pusher's press point relative to slot 0's centre.
// Zeros where there is no such point.
inline constexpr int kFeaturesPerSlot = 19;
inline constexpr int kPresenceFeature = 8;  // index of the presence flag within a slot
inline constexpr int kContactFeatures = 7;
inline constexpr int kActionFeatures = kActionColumns + kContactFeatures;
inline constexpr int kInputSize = kSlots * kFeaturesPerSlot + kActionFeatures;
// Per slot: the change of x, y (in the slide's frame), z and yaw (wrapped to [-pi/2, pi/2)), and
// whether the box moved at all (1 or 0): most boxes stay exactly where they are, and a model
// that must say so separately need not blur a few centimetres of "sometimes" over all of them.
inline constexpr int kOutputsPerSlot = 5;
inline constexpr int kMovedOutput = 4;  // index of the moved flag within a slot
inline constexpr int kOutputSize = kSlots * kOutputsPerSlot;
// A box moved when it translated or turned more than the stability limits (docs/scene-format.md).
inline constexpr double kMovedTranslationM = 0.005;
inline constexpr double kMovedTurnRad = 5.0 * std::numbers::pi / 180.0;
bool Moved(const core::ObjectState& before, const core::ObjectState& after);

// What the input encoding depends on besides the state: the hands, whose contacts it plans as
// the world does, and when one box rests on another. A model file records its fingerprint and
// refuses to load against another.
struct FeatureConfig {
  cell::HandsConfig hands;
  cell::SupportTolerances support;
};
// A digest of the encoding: its layout, its constants and the hands.
uint64_t Fingerprint(const FeatureConfig& features);

void EncodeInput(const core::State& slots, const SlideAction& action, float* input,
                 const FeatureConfig& features = {});
// The recorded changes; a translation longer than `max_translation_m` (a box that fell) is
// shortened to it, keeping its direction.
void EncodeOutput(const Sample& sample, float* output,
                  double max_translation_m = std::numeric_limits<double>::infinity());
// The slots after applying predicted changes of a slide `action`: a slot whose moved flag is
// below one half, and an absent slot, stay as they are.
core::State ApplyOutput(const core::State& slots, const SlideAction& action, const float* output);
void ApplyOutputInto(const core::State& slots, const SlideAction& action, const float* output,
                     core::State* after);

// --- Models ----------------------------------------------------------------------------------

// The planner's model of how the pile moves when the target is slid (docs/model.md).
class TransitionModel {
 public:
  virtual ~TransitionModel() = default;
  virtual std::string name() const = 0;

  // Required: predictions for states in slot order (the moved box in slot 0, the held one in
  // slot 1 when `actions[i].supported`). With `noise`, draws the model's noise from it; with
  // nullptr, the mean prediction.
  virtual std::vector<core::State> PredictSlots(const std::vector<core::State>& slots,
                                                const std::vector<SlideAction>& actions,
                                                core::Rng* noise) const = 0;
  // The same into `out`, whose states' buffers are reused: the form of the planner's hot loop.
  // Default: PredictSlots.
  virtual void PredictSlotsInto(const std::vector<core::State>& slots,
                                const std::vector<SlideAction>& actions, core::Rng* noise,
                                std::vector<core::State>* out) const;

  // The longest slide one prediction covers; a longer one is predicted as equal steps no longer
  // than this, one after another. Default: any length at once.
  virtual double max_step_m() const { return std::numeric_limits<double>::infinity(); }

  // The state (State order, target first) after `slide` of the target.
  core::State Predict(const core::State& state, const core::Slide& slide, core::Rng* noise) const;
  // The same into `out`: nothing allocated here once warm, nor by a model whose
  // PredictSlotsInto allocates nothing of its own (the network's library aside).
  void PredictInto(const core::State& state, const core::Slide& slide, core::Rng* noise,
                   core::State* out) const;
  // Many at once: one batched call of the network.
  std::vector<core::State> PredictBatch(const std::vector<core::State>& states,
                                        const std::vector<core::Slide>& slides,
                                        core::Rng* noise) const;
};

// The naive baseline: only the target moves, by the commanded vector.
class StaticModel final : public TransitionModel {
 public:
  std::string name() const override { return "static"; }
  std::vector<core::State> PredictSlots(const std::vector<core::State>& slots,
                                        const std::vector<SlideAction>& actions,
                                        core::Rng* noise) const override;
  void PredictSlotsInto(const std::vector<core::State>& slots,
                        const std::vector<SlideAction>& actions, core::Rng* noise,
                        std::vector<core::State>* out) const override;
};

}  // namespace clutterpick::model
