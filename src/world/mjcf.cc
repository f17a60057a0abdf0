// The MJCF document of the robot cell, built in memory from a scene.
#include <cmath>

#include <fmt/format.h>

#include "clutterpick/world/world.h"
#include "contact_bits.h"

namespace clutterpick::world {

using cell::GripperConfig;
using cell::kFloorColor;
using cell::kTableColor;
using cell::ObjectColor;
using cell::Rgb;
namespace {

// Position-servo joint with a force limit, critically damped for the moving inertia it drives.
struct Servo {
  double kp;
  double inertia;  // body mass (or rotational inertia) plus armature
  double force_lo;
  double force_hi;
};

std::string Joint(const std::string& name, const std::string& type, const std::string& axis,
                  const Servo& servo, double armature) {
  const double damping = 2.0 * std::sqrt(servo.kp * servo.inertia);
  return fmt::format(
      "<joint name=\"{}\" type=\"{}\" axis=\"{}\" armature=\"{}\" damping=\"{:.4f}\" "
      "limited=\"false\"/>",
      name, type, axis, armature, damping);
}

std::string Actuator(const std::string& joint, const Servo& servo) {
  return fmt::format(
      "    <position name=\"{0}\" joint=\"{0}\" kp=\"{1}\" ctrllimited=\"false\" "
      "forcelimited=\"true\" forcerange=\"{2} {3}\"/>\n",
      joint, servo.kp, servo.force_lo, servo.force_hi);
}

std::string Rgba(const Rgb& c) {
  return fmt::format("{:.3f} {:.3f} {:.3f} 1", c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
}

// The robot's servos, from the hands' configuration.
struct Servos {
  Servo hand_xy, pusher_z, supporter_z, gripper_xyz, gripper_yaw, finger;
};

constexpr double kTranslationArmature = 0.5;
constexpr double kFingertipMass = 0.05;
constexpr double kGripperMass = 0.3;
constexpr double kFingerMass = 0.05;

Servos MakeServos(const WorldConfig& config) {
  const double kp = config.hand_stiffness_n_per_m;
  const double fingertip = kFingertipMass + kTranslationArmature;
  const double gripper = kGripperMass + 2 * kFingerMass + kTranslationArmature;
  const double grip = config.cell.hands.gripper.grip_force_n;
  return {.hand_xy = {kp, fingertip, -40, 40},
          .pusher_z = {kp, fingertip, -config.press_force_n, 100},
          .supporter_z = {kp, fingertip, -40, 40},
          .gripper_xyz = {kp, gripper, -150, 150},
          .gripper_yaw = {50, 0.05, -20, 20},
          .finger = {2000, kFingerMass + 0.1, -grip, grip}};
}

// The compiler, the solver, the contacts' defaults and the preallocated sizes.
std::string OptionsXml(const WorldConfig& config) {
  std::string xml = "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n";
  xml += fmt::format(
      "  <option timestep=\"{}\" integrator=\"Euler\" cone=\"{}\" impratio=\"{}\" "
      "iterations=\"{}\" tolerance=\"{}\" noslip_iterations=\"{}\" jacobian=\"{}\"/>\n",
      config.timestep_s, config.elliptic_cones ? "elliptic" : "pyramidal", config.impratio,
      config.solver_iterations, config.solver_tolerance, config.noslip_iterations,
      config.sparse_solver ? "sparse" : "auto");
  xml += fmt::format("  <default><geom solref=\"{} 1\" solimp=\"{} {} 0.001\"/></default>\n",
                     config.contact_timeconst_s, config.contact_impedance[0],
                     config.contact_impedance[1]);
  xml += fmt::format("  <size nconmax=\"{}\" njmax=\"{}\"/>\n", config.max_contacts,
                     config.max_constraint_rows);
  return xml;
}

// The floor and the table top: a plane (contact bit 4, which the robot and only the boxes over
// the table accept: World::Impl::UpdateTableContacts), or one box geom.
std::string FloorAndTableXml(const core::Table& table, const WorldConfig& config) {
  std::string xml = fmt::format(
      "    <geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\" pos=\"0 0 -0.75\" group=\"1\" "
      "friction=\"0.8 0.005 0.0001\" rgba=\"{}\"/>\n",
      Rgba(kFloorColor));
  if (config.table_top == TableTop::kPlane) {
    xml += fmt::format(
        "    <geom name=\"table\" type=\"plane\" size=\"{} {} 0.1\" group=\"1\" contype=\"{}\" "
        "conaffinity=\"0\" friction=\"{} 0.005 0.0001\" rgba=\"{}\"/>\n",
        0.5 * table.size.x(), 0.5 * table.size.y(), contact_bits::kTablePlane, table.friction,
        Rgba(kTableColor));
  } else {
    xml += fmt::format(
        "    <geom name=\"table\" type=\"box\" size=\"{} {} 0.025\" pos=\"0 0 -0.025\" "
        "group=\"1\" friction=\"{} 0.005 0.0001\" rgba=\"{}\"/>\n",
        0.5 * table.size.x(), 0.5 * table.size.y(), table.friction, Rgba(kTableColor));
  }
  return xml;
}

// Each box a free body "obj<i>" (State order) with one box geom of the same name.
std::string BoxesXml(const std::vector<core::Box>& boxes) {
  const std::string bits = fmt::format("contype=\"{}\" conaffinity=\"{}\"", contact_bits::kBoxes,
                                       contact_bits::kBoxOverTable);
  std::string xml;
  for (size_t i = 0; i < boxes.size(); ++i) {
    const core::Box& b = boxes[i];
    xml += fmt::format(
        "    <body name=\"obj{0}\" pos=\"{1} {2} {3}\" euler=\"0 0 {4}\">\n"
        "      <freejoint name=\"obj{0}\"/>\n"
        "      <geom name=\"obj{0}\" type=\"box\" size=\"{5} {6} {7}\" mass=\"{8}\" "
        "friction=\"{9} 0.005 0.0001\" group=\"0\" {11} rgba=\"{10}\"/>\n"
        "    </body>\n",
        i, b.pos.x(), b.pos.y(), b.pos.z(), b.yaw, 0.5 * b.size.x(), 0.5 * b.size.y(),
        0.5 * b.size.z(), b.mass, b.friction, Rgba(ObjectColor(static_cast<int>(i))), bits);
  }
  return xml;
}

const std::string& RobotBits() {
  static const std::string bits = fmt::format("contype=\"{}\" conaffinity=\"{}\"",
                                              contact_bits::kRobot, contact_bits::kRobotAffinity);
  return bits;
}

// Two fingertips, each a sphere on three servoed slide joints (x, y, z); they differ only in
// the vertical servo (the pusher's presses with a bounded force).
std::string FingertipXml(const std::string& hand, const Servo& xy, const Servo& z,
                         const WorldConfig& config) {
  std::string xml = fmt::format("    <body name=\"{}\" pos=\"0 0 0\">\n", hand);
  xml += "      " + Joint(hand + "_x", "slide", "1 0 0", xy, kTranslationArmature) + "\n";
  xml += "      " + Joint(hand + "_y", "slide", "0 1 0", xy, kTranslationArmature) + "\n";
  xml += "      " + Joint(hand + "_z", "slide", "0 0 1", z, kTranslationArmature) + "\n";
  xml += fmt::format(
      "      <geom name=\"{}\" type=\"sphere\" size=\"{}\" mass=\"{}\" friction=\"{} 0.005 "
      "0.0001\" group=\"2\" {} rgba=\"0.9 0.9 0.9 1\"/>\n",
      hand, config.cell.hands.fingertip_radius_m, kFingertipMass, config.fingertip_friction,
      RobotBits());
  return xml + "    </body>\n";
}

// The parallel gripper: x, y, z, yaw, and two fingers sliding along the closing axis (local x).
// The body frame sits at the pads' centre height.
std::string GripperXml(const Servos& servos, const GripperConfig& g) {
  std::string xml = "    <body name=\"gripper\" pos=\"0 0 0\">\n";
  xml += fmt::format(
      "      <inertial pos=\"0 0 0.1\" mass=\"{}\" diaginertia=\"0.002 0.002 0.002\"/>\n",
      kGripperMass);
  const Servo& xyz = servos.gripper_xyz;
  xml += "      " + Joint("gripper_x", "slide", "1 0 0", xyz, kTranslationArmature) + "\n";
  xml += "      " + Joint("gripper_y", "slide", "0 1 0", xyz, kTranslationArmature) + "\n";
  xml += "      " + Joint("gripper_z", "slide", "0 0 1", xyz, kTranslationArmature) + "\n";
  xml += "      " + Joint("gripper_yaw", "hinge", "0 0 1", servos.gripper_yaw, 0.05) + "\n";
  const double finger_center_z = 0.5 * g.finger_height_m - 0.5 * g.pad_height_m;
  for (const char* side : {"a", "b"}) {
    xml += fmt::format("      <body name=\"finger_{}\" pos=\"0 0 0\">\n", side);
    xml += "        " +
           Joint(fmt::format("finger_{}", side), "slide", "1 0 0", servos.finger, 0.1) + "\n";
    xml += fmt::format(
        "        <geom name=\"finger_{}\" type=\"box\" size=\"{} {} {}\" pos=\"0 0 {}\" "
        "mass=\"{}\" friction=\"1.0 0.005 0.0001\" group=\"2\" {} rgba=\"0.3 0.3 0.3 1\"/>\n",
        side, 0.5 * g.finger_thickness_m, 0.5 * g.pad_width_m, 0.5 * g.finger_height_m,
        finger_center_z, kFingerMass, RobotBits());
    xml += "      </body>\n";
  }
  return xml + "    </body>\n";
}

// A soft "sticky pad" between the pusher and each box, off until a slide presses on it: it
// stands for a high-friction fingertip that does not slip (a soft weld is allowed:
// docs/decisions.md).
std::string PadsXml(size_t boxes) {
  std::string xml = "  <equality>\n";
  for (size_t i = 0; i < boxes; ++i) {
    xml += fmt::format(
        "    <connect name=\"pad{0}\" body1=\"pusher\" body2=\"obj{0}\" anchor=\"0 0 0\" "
        "active=\"false\" solref=\"0.005 1\"/>\n",
        i);
  }
  return xml + "  </equality>\n";
}

std::string ActuatorsXml(const Servos& servos) {
  std::string xml = "  <actuator>\n";
  for (const auto& [hand, z] :
       {std::pair{"pusher", servos.pusher_z}, std::pair{"supporter", servos.supporter_z}}) {
    xml += Actuator(std::string(hand) + "_x", servos.hand_xy);
    xml += Actuator(std::string(hand) + "_y", servos.hand_xy);
    xml += Actuator(std::string(hand) + "_z", z);
  }
  xml += Actuator("gripper_x", servos.gripper_xyz);
  xml += Actuator("gripper_y", servos.gripper_xyz);
  xml += Actuator("gripper_z", servos.gripper_xyz);
  xml += Actuator("gripper_yaw", servos.gripper_yaw);
  xml += Actuator("finger_a", servos.finger);
  xml += Actuator("finger_b", servos.finger);
  return xml + "  </actuator>\n";
}

}  // namespace

// Geom groups: 0 boxes, 1 table and floor (both seen by the camera), 2 robot (never seen).
// Collision bits: contact_bits.h.
std::string BuildMjcf(const std::vector<core::Box>& boxes, const core::Table& table,
                      const WorldConfig& config) {
  const Servos servos = MakeServos(config);
  std::string xml = "<mujoco model=\"clutterpick\">\n";
  xml += OptionsXml(config);
  xml += "  <worldbody>\n";
  xml += FloorAndTableXml(table, config);
  xml += BoxesXml(boxes);
  xml += FingertipXml("pusher", servos.hand_xy, servos.pusher_z, config);
  xml += FingertipXml("supporter", servos.hand_xy, servos.supporter_z, config);
  xml += GripperXml(servos, config.cell.hands.gripper);
  xml += "  </worldbody>\n";
  xml += PadsXml(boxes.size());
  xml += ActuatorsXml(servos);
  return xml + "</mujoco>\n";
}

}  // namespace clutterpick::world
