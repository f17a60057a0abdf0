#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/segmentation.h"

namespace clutterpick::perception {

// `observation.json` and `belief.json` of DESIGN.md section 5 (each box also carries its
// colour, and the belief the colour of each of its objects, so that a reader can tell which box
// is which from one frame to the next).
nlohmann::ordered_json ObservationToJson(const core::Observation& observation);
nlohmann::ordered_json BeliefToJson(const Belief& belief);

// Depth as a 16-bit PNG in millimetres (0 where nothing was hit). Throws std::runtime_error
// when the file cannot be written.
void WriteDepthPng(const cell::RgbdImage& image, const std::filesystem::path& path);
// Each region in its own box colour, the table grey, everything else black.
void WriteSegmentsPng(const Segmentation& segmentation, int width, int height,
                      const std::filesystem::path& path);

}  // namespace clutterpick::perception
