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

}  // namespace

std::string BuildMjcf(const std::vector<core::Box>& boxes, const core::Table& table,
                      const WorldConfig& config) {
  // Geom groups: 0 boxes, 1 table and floor (both seen by the camera), 2 robot (never seen).
  // Collision bits: contact_bits.h.
  using namespace contact_bits;
  const std::string box_bits =
      fmt::format("contype=\"{}\" conaffinity=\"{}\"", kBoxes, kBoxOverTable);
  const std::string robot_bits =
      fmt::format("contype=\"{}\" conaffinity=\"{}\"", kRobot, kRobotAffinity);
  constexpr double kTranslationArmature = 0.5;
  constexpr double kFingertipMass = 0.05;
  constexpr double kGripperMass = 0.3;
  constexpr double kFingerMass = 0.05;
  const double r = config.cell.hands.fingertip_radius_m;
  const GripperConfig& g = config.cell.hands.gripper;

  const double kp = config.hand_stiffness_n_per_m;
  const Servo hand_xy{kp, kFingertipMass + kTranslationArmature, -40, 40};
  const Servo pusher_z{kp, kFingertipMass + kTranslationArmature, -config.press_force_n, 100};
  const Servo supporter_z{kp, kFingertipMass + kTranslationArmature, -40, 40};
  const double gripper_inertia = kGripperMass + 2 * kFingerMass + kTranslationArmature;
  const Servo gripper_xyz{kp, gripper_inertia, -150, 150};
  const Servo gripper_yaw{50, 0.05, -20, 20};
  const Servo finger{2000, kFingerMass + 0.1, -g.grip_force_n, g.grip_force_n};

  std::string xml;
  xml += "<mujoco model=\"clutterpick\">\n";
  xml += "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n";
  xml += fmt::format(
      "  <option timestep=\"{}\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"{}\" "
      "iterations=\"100\" tolerance=\"1e-10\" noslip_iterations=\"{}\"/>\n",
      config.timestep_s, config.impratio, config.noslip_iterations);
  xml += fmt::format("  <default><geom solref=\"{} 1\" solimp=\"{} {} 0.001\"/></default>\n",
                     config.contact_timeconst_s, config.contact_impedance[0],
                     config.contact_impedance[1]);
  xml += fmt::format("  <size nconmax=\"{}\" njmax=\"{}\"/>\n", config.max_contacts,
                     config.max_constraint_rows);
  xml += "  <worldbody>\n";
  xml += fmt::format(
      "    <geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\" pos=\"0 0 -0.75\" group=\"1\" "
      "friction=\"0.8 0.005 0.0001\" rgba=\"{}\"/>\n",
      Rgba(kFloorColor));
  // The table top: a plane (contact bit 4, which the robot and only the boxes over the table
  // accept: World::Impl::UpdateTableContacts), or one box geom.
  if (config.table_top == TableTop::kPlane) {
    xml += fmt::format(
        "    <geom name=\"table\" type=\"plane\" size=\"{} {} 0.1\" group=\"1\" contype=\"{}\" "
        "conaffinity=\"0\" friction=\"{} 0.005 0.0001\" rgba=\"{}\"/>\n",
        0.5 * table.size.x(), 0.5 * table.size.y(), kTablePlane, table.friction, Rgba(kTableColor));
  } else {
    xml += fmt::format(
        "    <geom name=\"table\" type=\"box\" size=\"{} {} 0.025\" pos=\"0 0 -0.025\" "
        "group=\"1\" friction=\"{} 0.005 0.0001\" rgba=\"{}\"/>\n",
        0.5 * table.size.x(), 0.5 * table.size.y(), table.friction, Rgba(kTableColor));
  }

  for (size_t i = 0; i < boxes.size(); ++i) {
    const core::Box& b = boxes[i];
    xml += fmt::format(
        "    <body name=\"obj{0}\" pos=\"{1} {2} {3}\" euler=\"0 0 {4}\">\n"
        "      <freejoint name=\"obj{0}\"/>\n"
        "      <geom name=\"obj{0}\" type=\"box\" size=\"{5} {6} {7}\" mass=\"{8}\" "
        "friction=\"{9} 0.005 0.0001\" group=\"0\" {11} rgba=\"{10}\"/>\n"
        "    </body>\n",
        i, b.pos.x(), b.pos.y(), b.pos.z(), b.yaw, 0.5 * b.size.x(), 0.5 * b.size.y(),
        0.5 * b.size.z(), b.mass, b.friction, Rgba(ObjectColor(static_cast<int>(i))), box_bits);
  }

  // Two fingertips, each a sphere on three servoed slide joints (x, y, z); they differ only in
  // the vertical servo (the pusher's presses with a bounded force).
  const std::pair<std::string, Servo> fingertips[] = {{"pusher", pusher_z},
                                                      {"supporter", supporter_z}};
  for (const auto& [hand, z] : fingertips) {
    xml += fmt::format("    <body name=\"{}\" pos=\"0 0 0\">\n", hand);
    xml += "      " + Joint(hand + "_x", "slide", "1 0 0", hand_xy, kTranslationArmature) + "\n";
    xml += "      " + Joint(hand + "_y", "slide", "0 1 0", hand_xy, kTranslationArmature) + "\n";
    xml += "      " + Joint(hand + "_z", "slide", "0 0 1", z, kTranslationArmature) + "\n";
    xml += fmt::format(
        "      <geom name=\"{}\" type=\"sphere\" size=\"{}\" mass=\"{}\" friction=\"{} 0.005 "
        "0.0001\" group=\"2\" {} rgba=\"0.9 0.9 0.9 1\"/>\n",
        hand, r, kFingertipMass, config.fingertip_friction, robot_bits);
    xml += "    </body>\n";
  }

  // The parallel gripper: x, y, z, yaw, and two fingers sliding along the closing axis (local x).
  // The body frame sits at the pads' centre height.
  xml += "    <body name=\"gripper\" pos=\"0 0 0\">\n";
  xml += fmt::format(
      "      <inertial pos=\"0 0 0.1\" mass=\"{}\" diaginertia=\"0.002 0.002 0.002\"/>\n",
      kGripperMass);
  xml += "      " + Joint("gripper_x", "slide", "1 0 0", gripper_xyz, kTranslationArmature) + "\n";
  xml += "      " + Joint("gripper_y", "slide", "0 1 0", gripper_xyz, kTranslationArmature) + "\n";
  xml += "      " + Joint("gripper_z", "slide", "0 0 1", gripper_xyz, kTranslationArmature) + "\n";
  xml += "      " + Joint("gripper_yaw", "hinge", "0 0 1", gripper_yaw, 0.05) + "\n";
  const double finger_center_z = 0.5 * g.finger_height_m - 0.5 * g.pad_height_m;
  for (const char* side : {"a", "b"}) {
    xml += fmt::format("      <body name=\"finger_{}\" pos=\"0 0 0\">\n", side);
    xml += "        " + Joint(fmt::format("finger_{}", side), "slide", "1 0 0", finger, 0.1) + "\n";
    xml += fmt::format(
        "        <geom name=\"finger_{}\" type=\"box\" size=\"{} {} {}\" pos=\"0 0 {}\" "
        "mass=\"{}\" friction=\"1.0 0.005 0.0001\" group=\"2\" {} rgba=\"0.3 0.3 0.3 1\"/>\n",
        side, 0.5 * g.finger_thickness_m, 0.5 * g.pad_width_m, 0.5 * g.finger_height_m,
        finger_center_z, kFingerMass, robot_bits);
    xml += "      </body>\n";
  }
  xml += "    </body>\n";
  xml += "  </worldbody>\n";

  // A soft "sticky pad" between the pusher and each box, off until a slide presses on it: it
  // stands for a high-friction fingertip that does not slip (a soft weld is allowed:
  // docs/decisions.md).
  xml += "  <equality>\n";
  for (size_t i = 0; i < boxes.size(); ++i) {
    xml += fmt::format(
        "    <connect name=\"pad{0}\" body1=\"pusher\" body2=\"obj{0}\" anchor=\"0 0 0\" "
        "active=\"false\" solref=\"0.005 1\"/>\n",
        i);
  }
  xml += "  </equality>\n";

  xml += "  <actuator>\n";
  for (const auto& [hand, z] : fingertips) {
    xml += Actuator(hand + "_x", hand_xy);
    xml += Actuator(hand + "_y", hand_xy);
    xml += Actuator(hand + "_z", z);
  }
  xml += Actuator("gripper_x", gripper_xyz);
  xml += Actuator("gripper_y", gripper_xyz);
  xml += Actuator("gripper_z", gripper_xyz);
  xml += Actuator("gripper_yaw", gripper_yaw);
  xml += Actuator("finger_a", finger);
  xml += Actuator("finger_b", finger);
  xml += "  </actuator>\n";
  xml += "</mujoco>\n";
  return xml;
}

}  // namespace clutterpick::world
