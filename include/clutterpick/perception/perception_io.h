#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/box_names.h"
#include "clutterpick/perception/segmentation.h"

namespace clutterpick::perception {

// `observation.json` and `belief.json` (docs/output-formats.md), lengths in metres, angles in
// radians. Each box carries its name in `names`, which must have met the boxes' colours.
nlohmann::ordered_json ObservationToJson(const core::Observation& observation,
                                         const BoxNames& names);
nlohmann::ordered_json BeliefToJson(const Belief& belief, const BoxNames& names);

// Depth as a 16-bit PNG in millimetres (0 where nothing was hit). Throws std::runtime_error
// when the file cannot be written.
void WriteDepthPng(const cell::RgbdImage& image, const std::filesystem::path& path);
// Each region in its own box colour, the table grey, everything else black.
void WriteSegmentsPng(const Segmentation& segmentation, int width, int height,
                      const std::filesystem::path& path);

}  // namespace clutterpick::perception
