#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/core/state.h"

namespace clutterpick::report {

// A top-down picture of a pile in the style of the paper's figures: the target red, the other
// boxes grey and darker the higher they are, a supported box blue, ids written on the boxes, a
// slide drawn as an arrow, the gripper's pads of a remove or grasp, and (dashed) what perception
// made of the image.
struct PictureBox {
  core::OrientedRect footprint;
  core::Vec2 label_at = core::Vec2::Zero();  // where the label goes (on the visible part)
  double top_z = 0.0;
  std::string label;
  bool is_target = false;
  bool supported = false;
};

struct PictureArrow {
  core::Vec2 from = core::Vec2::Zero();
  core::Vec2 to = core::Vec2::Zero();
};

// The gripper of a remove or grasp: its two finger pads, open, either side of `center` along
// the closing direction.
struct PictureGripper {
  core::Vec2 center = core::Vec2::Zero();
  double closing_yaw = 0.0;          // rad
  double opening_m = 0.0;            // between the pads
  double finger_thickness_m = 0.01;  // along the closing direction
  double pad_width_m = 0.02;         // across it
};

struct TopDownPicture {
  core::Vec2 table_size{0.60, 0.50};
  std::vector<PictureBox> boxes;
  std::vector<core::OrientedRect> outlines;  // perceived boxes, dashed
  std::optional<PictureArrow> arrow;
  std::optional<PictureGripper> gripper;
  std::string caption;
};

// The boxes of a state (present ones), labelled with the given ids (State order).
TopDownPicture PictureOfState(const core::State& state, const std::vector<std::string>& ids,
                              const core::Table& table);

// Writes the picture as a PNG, `pixels_per_m` pixels to the metre. Throws std::runtime_error
// when the file cannot be written.
void WriteTopDownPng(const TopDownPicture& picture, const std::filesystem::path& path,
                     double pixels_per_m = 1000.0);
// The same picture as PNG bytes (for a self-contained HTML report).
std::string TopDownPngBytes(const TopDownPicture& picture, double pixels_per_m = 1000.0);
// A small greyscale PNG of a depth frame (every `every`-th pixel; near is bright, no return
// dark red), for reports.
std::string DepthPreviewPngBytes(const cell::RgbdImage& image, int every = 2);

}  // namespace clutterpick::report
