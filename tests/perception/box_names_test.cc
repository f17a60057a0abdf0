// Box names: one box, one name, whatever order a list holds the boxes in.
#include "clutterpick/perception/box_names.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "clutterpick/cell/camera.h"

namespace clutterpick::perception {
namespace {

using Names = std::vector<std::string>;

const core::Rgb kRed = cell::kTargetColor;
const core::Rgb kBlue = cell::ObjectColor(1);
const core::Rgb kGreen = cell::ObjectColor(2);
const core::Rgb kOrange = cell::ObjectColor(3);
const core::Rgb kOwnColour{77, 77, 77};  // a box the scene does not print

// A frame's boxes by their colours; `target` the one perception recognised, or -1.
core::Observation Frame(const std::vector<core::Rgb>& colors, int target) {
  core::Observation observation;
  for (const core::Rgb& color : colors) {
    core::ObservedBox box;
    box.color = color;
    observation.boxes.push_back(box);
  }
  observation.target = target;
  if (target >= 0) observation.boxes[target].is_target = true;
  return observation;
}

TEST(BoxNamesTest, TheTargetGoesByItsRoleWhereverAListHoldsIt) {
  // Perception lists the target second; a belief holds it first, the others in the
  // observation's order. Both name each box alike.
  BoxNames names;
  const core::Observation frame = Frame({kBlue, kRed, kGreen}, 1);
  names.Add(frame);
  EXPECT_EQ(names.OfBoxes(frame), (Names{"seen1", "target", "seen2"}));
  EXPECT_EQ(names.OfObjects({kRed, kBlue, kGreen}), (Names{"target", "seen1", "seen2"}));
  EXPECT_EQ(names.OfObjects({kRed, kGreen, kBlue}), (Names{"target", "seen2", "seen1"}));
}

TEST(BoxNamesTest, ABoxKeepsItsNameFromOneFrameToTheNext) {
  BoxNames names;
  names.Add(Frame({kBlue, kRed, kGreen}, 1));
  // The next frame lists the boxes in another order, the target hidden, a new box in view.
  const core::Observation next = Frame({kOrange, kGreen, kBlue}, -1);
  names.Add(next);
  EXPECT_EQ(names.OfBoxes(next), (Names{"seen3", "seen2", "seen1"}));
  EXPECT_EQ(names.OfObjects({kRed, kBlue, kGreen, kOrange}),
            (Names{"target", "seen1", "seen2", "seen3"}));
}

TEST(BoxNamesTest, TheScenesIdsNameTheBoxesByTheColoursTheyArePrintedIn) {
  BoxNames names({"t", "a", "b", "c"});
  const core::Observation frame = Frame({kOrange, kRed, kBlue}, 1);
  names.Add(frame);
  EXPECT_EQ(names.target(), "t");
  EXPECT_EQ(names.OfBoxes(frame), (Names{"c", "t", "a"}));
  EXPECT_EQ(names.OfObjects({kRed, kBlue, kOrange}), (Names{"t", "a", "c"}));
}

TEST(BoxNamesTest, OnlyTheTargetIsNamedTheTarget) {
  // A red box perception did not take for the target is another box, and a colour the scene
  // does not print takes the first "seenK" that is no id of the scene.
  BoxNames names({"t", "seen1"});
  const core::Observation frame = Frame({kOwnColour, kRed, kBlue}, -1);
  names.Add(frame);
  EXPECT_EQ(names.OfBoxes(frame), (Names{"seen2", "seen3", "seen1"}));
  EXPECT_EQ(names.OfObjects({kRed, kRed, kOwnColour}), (Names{"t", "seen3", "seen2"}));
}

TEST(BoxNamesTest, AColourNeverMetIsRefused) {
  BoxNames names;
  names.Add(Frame({kBlue, kRed}, 1));
  EXPECT_THROW(names.Of(kGreen), std::logic_error);
  EXPECT_THROW(names.OfObjects({kRed, kGreen}), std::logic_error);
}

}  // namespace
}  // namespace clutterpick::perception
