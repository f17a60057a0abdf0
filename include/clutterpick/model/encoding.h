#pragma once

#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/core/action.h"
#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/state.h"
#include "clutterpick/model/dataset.h"

namespace clutterpick::model {

// The network's input encoding (docs/model.md): a pile in slot order and a slide as a row of
// floats, and the row of outputs as the pile after the slide.

// --- Slots -------------------------------------------------------------------------------------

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

// --- Inputs ------------------------------------------------------------------------------------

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
// support margin afterwards. "Resting on" is cell::RestsOn. Then the action: direction cos and
// sin (on the table), distance, and the supported box's position relative to slot 0 (x, y, in
// the slide's frame) and its z, zeros when nothing is held. Last, where the hands meet the pile,
// as the world plans it on the same state (cell::SupportContact, PressContact): the supporting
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

// A digest of the encoding: its layout, its constants and what it reads of the cell (the hands,
// whose contacts it plans as the world does, and the support tolerances). A model file records
// it and refuses to load against another cell.
uint64_t Fingerprint(const cell::CellConfig& cell);
// What the encoding reads of the cell, by name ("hands.gripper.max_opening_m", ...), in a fixed
// order: for a model file to say which of them another cell has otherwise.
struct CellValue {
  const char* name;
  double value;
};
std::vector<CellValue> EncodedCellValues(const cell::CellConfig& cell);

// input[kInputSize] for the slots (kSlots of them) and the slide, with the contacts of `cell`'s
// hands. Allocates nothing.
void EncodeInput(const core::State& slots, const SlideAction& action, float* input,
                 const cell::CellConfig& cell = {});

// --- Outputs -----------------------------------------------------------------------------------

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

// output[kOutputSize]: the recorded changes; a translation longer than `max_translation_m` (a
// box that fell) is shortened to it, keeping its direction.
void EncodeOutput(const Sample& sample, float* output,
                  double max_translation_m = std::numeric_limits<double>::infinity());
// The slots after applying predicted changes output[kOutputSize] of a slide `action`: a slot
// whose moved flag is below one half, and an absent slot, stay as they are.
core::State ApplyOutput(const core::State& slots, const SlideAction& action, const float* output);
void ApplyOutputInto(const core::State& slots, const SlideAction& action, const float* output,
                     core::State* after);

}  // namespace clutterpick::model
