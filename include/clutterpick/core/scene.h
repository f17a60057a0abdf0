#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "clutterpick/core/rectangle.h"

namespace clutterpick::core {

inline constexpr char kSceneFormat[] = "clutterpick.scene/1";
inline constexpr int kMaxObjects = 16;
inline constexpr double kMinEdgeM = 0.01;
inline constexpr double kMaxEdgeM = 0.40;
// Poses in a file are approximate; boxes may overlap this much before it is an error.
inline constexpr double kMaxInterpenetrationM = 0.002;

// One rectangular box as a scene file describes it.
struct Box {
  std::string id;
  Vec3 size = Vec3::Zero();  // full edge lengths [sx, sy, sz] (m)
  Vec3 pos = Vec3::Zero();   // centre [x, y, z] in the table frame (m)
  double yaw = 0.0;          // rotation about z (rad)
  double mass = 0.2;         // kg
  double friction = 0.5;     // Coulomb coefficient

  YawBox Geometry() const { return {pos, yaw, size}; }
  bool operator==(const Box&) const = default;
};

struct Table {
  Vec2 size{0.60, 0.50};  // full extent in x and y (m), centred at the origin
  double friction = 0.5;

  // Whether `footprint` lies on the table, at least `margin_m` inside its edges (a negative
  // margin lets it reach as far over them).
  bool Holds(const OrientedRect& footprint, double margin_m = 0.0) const;
  bool operator==(const Table&) const = default;
};

// A pile on the table: the `clutterpick.scene/1` file format (docs/scene-format.md).
struct Scene {
  std::string name;
  Table table;
  std::string target;
  std::vector<Box> objects;  // in file order

  int TargetIndex() const;  // index of the target in `objects`; -1 when absent
  bool operator==(const Scene&) const = default;
};

// Parses and validates a scene document. `source` names the input in error messages.
// Throws InputError naming the JSON path and the problem.
Scene ParseScene(const std::string& text, const std::string& source);
// Reads, parses and validates a scene file.
Scene LoadScene(const std::filesystem::path& path);

// The physical checks of a scene (table bounds, table top, interpenetration), run by ParseScene
// and by anything that builds scenes in code. Throws InputError.
void ValidateSceneGeometry(const Scene& scene, const std::string& source);

// Canonical text of a scene; ParseScene(DumpScene(s)) == s.
std::string DumpScene(const Scene& scene);
// Writes the canonical text atomically (a temporary file renamed into place).
void SaveScene(const Scene& scene, const std::filesystem::path& path);

}  // namespace clutterpick::core
