#include "common/piles.h"

#include <algorithm>
#include <utility>

namespace clutterpick::test_piles {

core::Box Box(const std::string& id, const core::Vec3& size, const core::Vec3& center, double yaw) {
  core::Box box;
  box.id = id;
  box.size = size;
  box.pos = center;
  box.yaw = yaw;
  return box;
}

core::Box BoxOn(const std::string& id, const core::Vec3& size, const core::Vec2& xy, double yaw,
                double z_bottom_m) {
  return Box(id, size, {xy.x(), xy.y(), z_bottom_m + 0.5 * size.z()}, yaw);
}

core::ObjectState Object(double x, double y, double z, double sx, double sy, double sz,
                         double yaw) {
  core::ObjectState o;
  o.pos = core::Vec3(x, y, z);
  o.size = core::Vec3(sx, sy, sz);
  o.yaw = yaw;
  return o;
}

core::Scene Pile(const std::string& name, std::vector<core::Box> boxes) {
  core::Scene scene;
  scene.name = name;
  scene.target = "t";
  scene.objects = std::move(boxes);
  core::ValidateSceneGeometry(scene, name);
  return scene;
}

core::Scene LoneTarget(const core::Vec2& xy, double yaw) {
  return Pile("lone_target", {BoxOn("t", {0.12, 0.08, 0.04}, xy, yaw)});
}

core::Scene BoxOnTarget(double x) {
  core::Scene scene;
  scene.name = "box_on_target";
  scene.target = "t";
  scene.table.size = {2.5, 2.0};
  scene.objects = {Box("t", {0.12, 0.08, 0.04}, {x, 0.0, 0.02}),
                   Box("b", {0.06, 0.06, 0.04}, {x + 0.03, 0.0, 0.06})};
  core::ValidateSceneGeometry(scene, scene.name);
  return scene;
}

core::Scene TargetUnderBoard() {
  core::Scene scene = Pile("target_under_board", {Box("t", {0.10, 0.10, 0.04}, {-0.06, 0, 0.02}),
                                                  Box("n", {0.10, 0.10, 0.04}, {0.05, 0, 0.02}),
                                                  Box("b", {0.20, 0.17, 0.03}, {0.04, 0, 0.055})});
  scene.objects[2].mass = 0.3;
  return scene;
}

core::Scene BlockUnderLid() {
  return Pile("block_under_lid", {Box("t", {0.12, 0.08, 0.03}, {0.0, 0.0, 0.015}),
                                  Box("block", {0.04, 0.04, 0.02}, {0.0, 0.0, 0.04}),
                                  Box("lid", {0.10, 0.10, 0.02}, {0.0, 0.0, 0.06})});
}

core::Scene Column197() {
  auto box = [](const std::string& id, const core::Vec3& size, const core::Vec3& pos, double yaw) {
    core::Box b = Box(id, size, pos, yaw);
    b.mass = std::clamp(600.0 * size.prod(), 0.05, 1.0);  // the generator's density
    return b;
  };
  return Pile("column197", {box("t", {0.093, 0.128, 0.032}, {-0.0678, 0.0402, 0.016}, 0.542),
                            box("b1", {0.138, 0.116, 0.038}, {-0.0777, 0.078, 0.051}, 1.4903),
                            box("b2", {0.079, 0.119, 0.049}, {-0.0313, 0.0698, 0.0945}, 0.2169),
                            box("b3", {0.136, 0.095, 0.054}, {-0.0355, 0.0536, 0.146}, -0.3582)});
}

core::State CounterweightedBoard() {
  return core::State{{Object(0.20, 0.0, 0.02, 0.08, 0.08, 0.04),    // the target, apart
                      Object(0.0, 0.0, 0.02, 0.06, 0.10, 0.04),     // the block
                      Object(0.0, 0.0, 0.05, 0.20, 0.10, 0.02),     // the board
                      Object(-0.07, 0.0, 0.11, 0.06, 0.06, 0.10),   // the -x counterweight
                      Object(0.07, 0.0, 0.11, 0.06, 0.06, 0.10)}};  // the +x counterweight
}

}  // namespace clutterpick::test_piles
