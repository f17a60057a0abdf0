#pragma once

#include <string>
#include <utility>
#include <vector>

#include "clutterpick/core/observation.h"

namespace clutterpick::perception {

// The names boxes go by in every output: the observation, the belief and the agent's actions.
// A box is known by its colour, so it keeps one name whatever order a list holds the boxes in
// and from one frame to the next. The target is named by its role: ids[0] (the scene's target
// id), else "target". Another box is ids[j] when it is printed in cell::ObjectColor(j), j >= 1,
// else "seenK", K counting such colours in the order Add first met them.
class BoxNames {
 public:
  // `ids`: a scene's ids in State order (the target first), when the caller knows them.
  explicit BoxNames(std::vector<std::string> ids = {});

  // Names the boxes of a frame that have no name yet, in the frame's order.
  void Add(const core::Observation& observation);

  const std::string& target() const { return target_; }
  // A box other than the target, by its colour. A colour Add never met is the caller's bug
  // (std::logic_error).
  const std::string& Of(const core::Rgb& color) const;
  // An observation's boxes, in its order.
  std::vector<std::string> OfBoxes(const core::Observation& observation) const;
  // A belief's objects by their colours (the target first, whatever its colour), in its order.
  std::vector<std::string> OfObjects(const std::vector<core::Rgb>& colors) const;

 private:
  std::vector<std::string> ids_;
  std::string target_;
  std::vector<std::pair<core::Rgb, std::string>> named_;  // the other boxes met so far
  int unknown_ = 0;                                       // "seenK" names given
};

}  // namespace clutterpick::perception
