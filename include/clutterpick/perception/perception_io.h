#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/perception/belief.h"
#include "clutterpick/perception/segmentation.h"

namespace clutterpick::perception {

// The name of each box known by its colour: ids[j] for the box printed in cell::ObjectColor(j)
// (a scene's ids in State order, when the caller knows them), else "seenK", K its place in
// `colors` counted from 1.
std::vector<std::string> NamesByColor(const std::vector<core::Rgb>& colors,
                                      const std::vector<std::string>& ids);

// `observation.json` and `belief.json` (docs/output-formats.md), lengths in metres, angles in
// radians. Each box carries an id: ids[j] for the box printed in cell::ObjectColor(j) (a
// scene's ids in State order, when the caller knows them), else "seenK" by its place.
nlohmann::ordered_json ObservationToJson(const core::Observation& observation,
                                         const std::vector<std::string>& ids = {});
nlohmann::ordered_json BeliefToJson(const Belief& belief, const std::vector<std::string>& ids = {});

// Depth as a 16-bit PNG in millimetres (0 where nothing was hit). Throws std::runtime_error
// when the file cannot be written.
void WriteDepthPng(const cell::RgbdImage& image, const std::filesystem::path& path);
// Each region in its own box colour, the table grey, everything else black.
void WriteSegmentsPng(const Segmentation& segmentation, int width, int height,
                      const std::filesystem::path& path);

}  // namespace clutterpick::perception
