#include "clutterpick/perception/box_names.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "clutterpick/cell/camera.h"

namespace clutterpick::perception {

BoxNames::BoxNames(std::vector<std::string> ids)
    : ids_(std::move(ids)), target_(ids_.empty() ? "target" : ids_.front()) {}

void BoxNames::Add(const core::Observation& observation) {
  for (int b = 0; b < static_cast<int>(observation.boxes.size()); ++b) {
    const core::Rgb& color = observation.boxes[b].color;
    if (b == observation.target) continue;
    if (std::any_of(named_.begin(), named_.end(),
                    [&](const auto& n) { return n.first == color; })) {
      continue;
    }
    // The scene's id of the box printed in this colour; never the target's, even for a red box
    // that is not the target.
    std::string name;
    for (size_t j = 1; j < ids_.size() && name.empty(); ++j) {
      if (cell::ObjectColor(static_cast<int>(j)) == color) name = ids_[j];
    }
    // A colour the scene does not account for: the next "seenK" no id of the scene takes.
    while (name.empty()) {
      name = fmt::format("seen{}", ++unknown_);
      if (std::find(ids_.begin(), ids_.end(), name) != ids_.end()) name.clear();
    }
    named_.emplace_back(color, std::move(name));
  }
}

const std::string& BoxNames::Of(const core::Rgb& color) const {
  for (const auto& [known, name] : named_) {
    if (known == color) return name;
  }
  throw std::logic_error(
      fmt::format("no box of colour {} {} {} was named", color[0], color[1], color[2]));
}

std::vector<std::string> BoxNames::OfBoxes(const core::Observation& observation) const {
  std::vector<std::string> names;
  for (int b = 0; b < static_cast<int>(observation.boxes.size()); ++b) {
    names.push_back(b == observation.target ? target_ : Of(observation.boxes[b].color));
  }
  return names;
}

std::vector<std::string> BoxNames::OfObjects(const std::vector<core::Rgb>& colors) const {
  std::vector<std::string> names;
  for (size_t i = 0; i < colors.size(); ++i) names.push_back(i == 0 ? target_ : Of(colors[i]));
  return names;
}

}  // namespace clutterpick::perception
