#pragma once

#include <string>
#include <vector>

#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/scene.h"

namespace clutterpick::core {

// One box of a state: pose (x, y, z, yaw), full edge lengths, and whether it is still in the
// workspace (removed boxes stay in the vector, with present = false, so indices are stable).
struct ObjectState {
  Vec3 pos = Vec3::Zero();   // centre (m)
  double yaw = 0.0;          // rad, meaningful modulo pi
  Vec3 size = Vec3::Zero();  // full edge lengths (m)
  bool present = true;

  YawBox Geometry() const { return {pos, yaw, size}; }
  double Top() const { return pos.z() + 0.5 * size.z(); }
  bool operator==(const ObjectState&) const = default;  // exactly equal, member by member
};

// Room for the objects of any state, in the buffers that reasoning about a state keeps inline
// (a scene holds at most kMaxObjects boxes; perception may split a box into more regions). A
// state with more is a broken invariant and aborts there.
inline constexpr int kMaxStateObjects = 4 * kMaxObjects;

// The state of a pile. Object 0 is always the target (docs/architecture.md).
struct State {
  std::vector<ObjectState> objects;

  const ObjectState& target() const { return objects.front(); }
  int size() const { return static_cast<int>(objects.size()); }
  bool operator==(const State&) const = default;
};

// Scene object indices with the target first, then the others in file order: the order of every
// State, action index and report.
std::vector<int> TargetFirstOrder(const Scene& scene);
State StateFromScene(const Scene& scene);

// Boxes whose tops are higher than this above the target's top are said to lie above it.
inline constexpr double kAboveToleranceM = 1e-3;

// Fraction of the target's top face hidden from a top-down camera by higher boxes, in [0, 1]:
// exact polygon overlap of the target's top with the union of the footprints above it.
double OcclusionRatio(const State& state);
// The same for any present object of the state.
double OcclusionRatio(const State& state, int object);
// OcclusionRatio(moved, object) for each `shifts[i]`, where `moved` is `state` with only the
// object moved by it on the table.
void ShiftedOcclusionRatios(const State& state, int object, const Vec2* shifts, int count,
                            double* ratios);

}  // namespace clutterpick::core
