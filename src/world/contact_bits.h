#pragma once

// MuJoCo's contact bits of the robot cell, shared by the MJCF builder and the World. Two geoms
// touch when one's contype shares a bit with the other's conaffinity.
namespace clutterpick::world::contact_bits {

constexpr int kBoxes = 1;       // boxes, among themselves, and the floor (and a box table)
constexpr int kRobot = 2;       // the fingertips and the gripper: they touch boxes, not each other
constexpr int kTablePlane = 4;  // the table's plane, which a box accepts over the table only

// A box's conaffinity while its centre is over the table, and past its edge.
constexpr int kBoxOverTable = kBoxes | kTablePlane;
constexpr int kBoxOffTable = kBoxes;
// The robot accepts boxes, the floor and the table.
constexpr int kRobotAffinity = kBoxes | kTablePlane;

}  // namespace clutterpick::world::contact_bits
