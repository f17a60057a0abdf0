#include "clutterpick/perception/perception_io.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace clutterpick::perception {

using json = nlohmann::ordered_json;

namespace {

// Rounded for files that diff well (0.1 mm and 0.0001 rad are far below what perception
// resolves): the nearest double to the decimal, and never -0.
double Round(double value, double quantum) {
  const double scale = std::round(1.0 / quantum);
  const double rounded = std::round(value * scale) / scale;
  return rounded == 0.0 ? 0.0 : rounded;
}

json Color(const core::Rgb& c) { return json::array({c[0], c[1], c[2]}); }

void Write(const cv::Mat& image, const std::filesystem::path& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw std::runtime_error(fmt::format("{}: cannot write the image", path.string()));
}

}  // namespace

json ObservationToJson(const core::Observation& observation, const BoxNames& box_names) {
  const std::vector<std::string> names = box_names.OfBoxes(observation);
  json boxes = json::array();
  for (size_t k = 0; k < observation.boxes.size(); ++k) {
    const core::ObservedBox& b = observation.boxes[k];
    json box;
    box["id"] = names[k];
    box["is_target"] = b.is_target;
    box["color"] = Color(b.color);
    box["center_m"] = {Round(b.center.x(), 1e-4), Round(b.center.y(), 1e-4)};
    box["yaw_rad"] = Round(b.yaw, 1e-4);
    box["size_m"] = {Round(b.size.x(), 1e-4), Round(b.size.y(), 1e-4)};
    box["top_z_m"] = Round(b.top_z, 1e-4);
    box["visible_area_m2"] = Round(b.visible_area_m2, 1e-7);
    box["grid"] = {b.grid[0], b.grid[1]};
    box["yaw_bin"] = b.yaw_bin;
    boxes.push_back(box);
  }
  json document;
  document["boxes"] = boxes;
  document["target"]["occlusion"] = Round(observation.target_occlusion, 1e-4);
  document["target"]["graspability"] = Round(observation.target_graspability, 1e-4);
  return document;
}

json BeliefToJson(const Belief& belief, const BoxNames& names) {
  const json object_ids = names.OfObjects(belief.colors);
  json particles = json::array();
  for (const Particle& p : belief.particles) {
    json objects = json::array();
    for (size_t i = 0; i < p.state.objects.size(); ++i) {
      const core::ObjectState& o = p.state.objects[i];
      json object;
      object["id"] = object_ids[i];
      object["pos_m"] = {Round(o.pos.x(), 1e-4), Round(o.pos.y(), 1e-4), Round(o.pos.z(), 1e-4)};
      object["yaw_rad"] = Round(o.yaw, 1e-4);
      object["size_m"] = {Round(o.size.x(), 1e-4), Round(o.size.y(), 1e-4),
                          Round(o.size.z(), 1e-4)};
      objects.push_back(object);
    }
    json particle;
    particle["weight"] = p.weight;
    particle["objects"] = objects;
    particles.push_back(particle);
  }
  json colors = json::array();
  for (const core::Rgb& c : belief.colors) colors.push_back(Color(c));
  json counts = json::array();
  for (const auto& h : belief.hypotheses) counts.push_back(h.size());
  json document;
  document["object_ids"] = object_ids;
  document["object_colors"] = colors;
  document["hypotheses_per_object"] = counts;
  document["combinations"] = belief.combinations;
  document["particles"] = particles;
  return document;
}

void WriteDepthPng(const cell::RgbdImage& image, const std::filesystem::path& path) {
  cv::Mat depth(image.height(), image.width(), CV_16UC1);
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      const double mm = std::round(1000.0 * image.Depth(u, v));
      depth.at<uint16_t>(v, u) = static_cast<uint16_t>(std::clamp(mm, 0.0, 65535.0));
    }
  }
  Write(depth, path);
}

void WriteSegmentsPng(const Segmentation& segmentation, int width, int height,
                      const std::filesystem::path& path) {
  cv::Mat picture(height, width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const int label = segmentation.labels[static_cast<size_t>(v) * width + u];
      core::Rgb c{0, 0, 0};
      if (label == kLabelTable) c = {110, 110, 110};
      if (label >= 0) c = segmentation.regions[label].color;
      picture.at<cv::Vec3b>(v, u) = cv::Vec3b(c[2], c[1], c[0]);  // OpenCV stores BGR
    }
  }
  Write(picture, path);
}

}  // namespace clutterpick::perception
