#include "world_impl.h"

namespace clutterpick::world {

// Places a hand (free space only: the robot's approach moves are not the physics of interest).
void World::Impl::PlaceHand(const HandJoints& hand, const Vec3& position) {
  for (int a = 0; a < 3; ++a) {
    d->qpos[hand.qpos[a]] = position[a];
    d->qvel[hand.dof[a]] = 0.0;
    d->ctrl[hand.actuator[a]] = position[a];
  }
}

Vec3 World::Impl::HandPosition(const HandJoints& hand) const {
  return {d->qpos[hand.qpos[0]], d->qpos[hand.qpos[1]], d->qpos[hand.qpos[2]]};
}

void World::Impl::CommandHand(const HandJoints& hand, const Vec3& target) {
  for (int a = 0; a < 3; ++a) d->ctrl[hand.actuator[a]] = target[a];
}

void World::Impl::PlaceGripper(const Vec3& position, double yaw, double finger_offset) {
  for (int a = 0; a < 3; ++a) {
    d->qpos[gripper.qpos[a]] = position[a];
    d->ctrl[gripper.actuator[a]] = position[a];
  }
  d->qpos[gripper.qpos[3]] = yaw;
  d->ctrl[gripper.actuator[3]] = yaw;
  for (int a = 0; a < 4; ++a) d->qvel[gripper.dof[a]] = 0.0;
  const double sign[2] = {-1.0, 1.0};
  for (int s = 0; s < 2; ++s) {
    d->qpos[gripper.finger_qpos[s]] = sign[s] * finger_offset;
    d->ctrl[gripper.finger_actuator[s]] = sign[s] * finger_offset;
    d->qvel[gripper.finger_dof[s]] = 0.0;
  }
}

void World::Impl::ParkRobot() {
  PlaceHand(pusher, kPusherPark);
  PlaceHand(supporter, kSupporterPark);
  PlaceGripper(kGripperPark, 0.0, 0.5 * config.cell.hands.gripper.max_opening_m);
  for (int e = 0; e < m->neq; ++e) m->eq_active[e] = 0;
}

// Takes a lifted box out of the workspace: it is put down on the floor far from the table.
void World::Impl::ParkBox(int i) {
  removed[i] = true;
  mjtNum* q = d->qpos + qpos[i];
  q[0] = 3.0 + 0.5 * i;
  q[1] = 3.0;
  q[2] = -0.75 + 0.5 * boxes[i].size.z() + 1e-3;
  q[3] = 1.0;
  q[4] = q[5] = q[6] = 0.0;
  for (int k = 0; k < 6; ++k) d->qvel[dof[i] + k] = 0.0;
}

std::optional<std::pair<Vec3, Vec2>> World::Impl::SupportPoint(int k, const Vec2& direction) const {
  return SupportContact(State(), k, direction, config.cell.hands);
}

std::optional<Vec3> World::Impl::PressPoint(int s, const Vec2& direction, double distance,
                                            const std::optional<Vec3>& supporter) const {
  return PressContact(State(), s, direction, distance, supporter, config.cell.hands);
}

ActionResult World::Execute(const core::Action& action,
                            const std::optional<GraspPose>& grasp_pose) {
  if (const auto* slide = std::get_if<core::Slide>(&action)) return Slide(*slide);
  if (const auto* remove = std::get_if<core::Remove>(&action)) {
    return PickUp(remove->object, grasp_pose, false);
  }
  return PickUp(0, grasp_pose, true);
}

ActionResult World::Slide(const core::Slide& slide, int slid_object) {
  return SlideAlong(core::SlideDirectionAngle(slide.direction), slide.distance_m, slide.support,
                    slid_object);
}

ActionResult World::SlideAlong(double angle_rad, double distance_m, int support_object,
                               int slid_object) {
  const core::Slide slide{0, distance_m, support_object};
  Impl& w = *impl_;
  if (w.fault) return w.Rejected("the simulation has faulted");
  const int n = static_cast<int>(w.boxes.size());
  if (slid_object < 0 || slid_object >= n || w.removed[slid_object]) {
    return w.Rejected(fmt::format("object {} is not in the workspace", slid_object));
  }
  if (slide.support != core::kNoSupport &&
      (slide.support < 0 || slide.support >= n || slide.support == slid_object ||
       w.removed[slide.support])) {
    return w.Rejected("the supported object is not another box in the workspace");
  }
  const Vec2 direction(std::cos(angle_rad), std::sin(angle_rad));
  const double r = w.config.cell.hands.fingertip_radius_m;

  // Plan both contacts before anything moves.
  std::optional<std::pair<Vec3, Vec2>> support;
  if (slide.support != core::kNoSupport) {
    support = w.SupportPoint(slide.support, direction);
    if (!support) {
      return w.Rejected(fmt::format("no side face of \"{}\" is free for the supporting fingertip",
                                    w.ids[slide.support]));
    }
  }
  const std::optional<Vec3> press =
      w.PressPoint(slid_object, direction, slide.distance_m,
                   support ? std::optional<Vec3>(support->first) : std::nullopt);
  if (!press) {
    return w.Rejected(
        fmt::format("no visible point on top of \"{}\" lets the pusher slide it {:g} m "
                    "towards {:.1f} deg without hitting another box",
                    w.ids[slid_object], slide.distance_m, angle_rad * 180.0 / M_PI));
  }

  const core::State before = w.State();
  const double t0 = w.d->time;

  // 1. The supporter comes to rest against the chosen side face: it moves in until it touches.
  if (support) {
    const auto [start, normal] = *support;
    w.PlaceHand(w.supporter, start);
    const int box_geom = w.geom[slide.support];
    const double travel = 0.006;
    const double duration = travel / (0.4 * w.config.approach_speed_mps);
    Vec3 goal = start;
    goal.head<2>() -= travel * normal;
    if (!w.Run(
            duration,
            [&](double t) {
              w.CommandHand(w.supporter, start + Progress(t, duration) * (goal - start));
            },
            [&] { return w.ContactForce(w.supporter.geom, box_geom) > 0.2; })) {
      return w.Finish(before, t0, false, "");
    }
    // Hold here: the servo's stiffness resists the box being dragged along.
    w.CommandHand(w.supporter, w.HandPosition(w.supporter));
  }

  // 2. The pusher comes down onto the press point and presses with the bounded force.
  const double top = press->z();
  const Vec3 above(press->x(), press->y(), top + r + 0.01);
  const Vec3 below(press->x(), press->y(), top - 0.01);
  w.PlaceHand(w.pusher, above);
  const double descent = (above.z() - below.z()) / w.config.approach_speed_mps;
  if (!w.Run(descent + 0.15, [&](double t) {
        w.CommandHand(w.pusher, above + Progress(t, descent) * (below - above));
      })) {
    return w.Finish(before, t0, false, "");
  }
  const int touched = w.TouchedGeom(w.pusher.geom, 0.5 * w.config.press_force_n);
  if (touched != w.geom[slid_object]) {
    return w.Finish(before, t0, false,
                    touched < 0 ? "the pusher found no top face to press on"
                                : "the pusher landed on " + w.GeomLabel(touched));
  }

  // 3. The pad grips where it touches: anchor the pad constraint at the fingertip's lowest point.
  {
    const int e = w.pad[slid_object];
    mjtNum* data = w.m->eq_data + e * mjNEQDATA;
    const Vec3 fingertip = w.HandPosition(w.pusher);
    const Vec3 contact = fingertip - Vec3(0, 0, r);
    const Vec3 box_pos = w.BoxPos(slid_object);
    mjtNum rotation[9];
    w.BoxRotation(slid_object, rotation);
    const Vec3 offset = contact - box_pos;
    data[0] = 0.0;
    data[1] = 0.0;
    data[2] = -r;
    for (int row = 0; row < 3; ++row) {  // R^T * offset: the contact in the box's frame
      data[3 + row] =
          rotation[row] * offset[0] + rotation[3 + row] * offset[1] + rotation[6 + row] * offset[2];
    }
    w.m->eq_active[e] = 1;
  }

  // 4. Slide: the fingertip moves the commanded distance while pressing.
  // The arm tracks the fingertip's Cartesian path in closed loop: an integral term removes the
  // servo's lag under load, as a robot controller does.
  const Vec2 slide_start = w.HandPosition(w.pusher).head<2>();
  const double duration = slide.distance_m / w.config.slide_speed_mps;
  const double dt = w.m->opt.timestep;
  constexpr double kIntegralGain = 30.0;  // 1/s
  Vec2 integral = Vec2::Zero();
  if (!w.Run(duration + 0.3, [&](double t) {
        const Vec2 path = slide_start + Progress(t, duration) * slide.distance_m * direction;
        integral += kIntegralGain * dt * (path - w.HandPosition(w.pusher).head<2>());
        Vec3 target = below;
        target.head<2>() = path + integral;
        w.CommandHand(w.pusher, target);
      })) {
    return w.Finish(before, t0, false, "");
  }

  // 5. Let go, rise, withdraw the supporter.
  w.m->eq_active[w.pad[slid_object]] = 0;
  const Vec3 pusher_end = w.HandPosition(w.pusher);
  const Vec3 supporter_end = w.HandPosition(w.supporter);
  if (!w.Run(0.3, [&](double t) {
        const double s = Progress(t, 0.3);
        w.CommandHand(w.pusher, pusher_end + Vec3(0, 0, 0.03 * s));
        if (support) {
          Vec3 back = supporter_end;
          back.head<2>() += 0.02 * s * support->second;
          back.z() += 0.03 * s;
          w.CommandHand(w.supporter, back);
        }
      })) {
    return w.Finish(before, t0, false, "");
  }
  return w.Finish(before, t0, true, "");
}

ActionResult World::PickUp(int object, const std::optional<GraspPose>& grasp_pose, bool is_grasp) {
  Impl& w = *impl_;
  if (w.fault) return w.Rejected("the simulation has faulted");
  const int n = static_cast<int>(w.boxes.size());
  if (object < 0 || object >= n || w.removed[object]) {
    return w.Rejected(fmt::format("object {} is not in the workspace", object));
  }
  if (!is_grasp && object == 0) return w.Rejected("the target is grasped, not removed");
  const std::optional<GraspPose> pose = grasp_pose ? grasp_pose : NominalGraspPose(object);
  const GripperConfig& g = w.config.cell.hands.gripper;
  if (!pose) {
    return w.Rejected(fmt::format("\"{}\" is wider than the gripper opens ({:.2f} m) both ways",
                                  w.ids[object], g.max_opening_m));
  }
  if (pose->opening_m <= 0.0 || pose->opening_m > g.max_opening_m + 1e-9) {
    return w.Rejected(fmt::format("grasp opening {:.3f} m is outside (0, {:.2f}] m",
                                  pose->opening_m, g.max_opening_m));
  }

  const core::State before = w.State();
  const double t0 = w.d->time;
  const core::YawBox box = before.objects[object].Geometry();

  // Pads come down to the insertion depth below the box's top (less for a thin box).
  const double depth = cell::PadDepth(g, box.size.z());
  const double pad_bottom = std::max(box.Top() - depth, 0.001);
  const double z_goal = pad_bottom + 0.5 * g.pad_height_m;
  // Start just above everything under the open gripper's footprint.
  const double finger_offset = 0.5 * pose->opening_m + 0.5 * g.finger_thickness_m;
  const core::OrientedRect sweep{
      pose->center, pose->closing_yaw,
      core::Vec2(finger_offset + 0.5 * g.finger_thickness_m, 0.5 * g.pad_width_m)};
  double highest = box.Top();
  for (int j = 0; j < n; ++j) {
    if (!before.objects[j].present) continue;
    const core::YawBox other = before.objects[j].Geometry();
    if (core::RectOverlapArea(sweep, other.Footprint()) > 0.0)
      highest = std::max(highest, other.Top());
  }
  const Vec3 start(pose->center.x(), pose->center.y(), highest + 0.01 + 0.5 * g.pad_height_m);
  w.PlaceGripper(start, pose->closing_yaw, finger_offset);

  // 1. Come down; any touch of a finger on the way is a collision and the grasp fails.
  const double descent = std::max(0.0, start.z() - z_goal) / g.speed_mps;
  int collided = -1;
  auto finger_touch = [&] {
    for (int s = 0; s < 2 && collided < 0; ++s)
      collided = w.TouchedGeom(w.gripper.finger_geom[s], 0.05);
    return collided >= 0;
  };
  if (!w.Run(
          descent + 0.05,
          [&](double t) {
            w.d->ctrl[w.gripper.actuator[2]] =
                start.z() + Progress(t, descent) * (z_goal - start.z());
          },
          finger_touch)) {
    return w.Finish(before, t0, false, "");
  }
  if (collided >= 0) {
    return w.Finish(before, t0, false,
                    "a finger collided with " + w.GeomLabel(collided) + " on the way down");
  }

  // 2. Close until both pads squeeze the box.
  const double closed = 0.5 * g.finger_thickness_m - 0.002;
  if (!w.Run(0.4, [&](double) {
        w.d->ctrl[w.gripper.finger_actuator[0]] = -closed;
        w.d->ctrl[w.gripper.finger_actuator[1]] = closed;
      })) {
    return w.Finish(before, t0, false, "");
  }
  const int box_geom = w.geom[object];
  if (w.ContactForce(w.gripper.finger_geom[0], box_geom) < 1.0 ||
      w.ContactForce(w.gripper.finger_geom[1], box_geom) < 1.0) {
    return w.Finish(before, t0, false,
                    fmt::format("the fingers did not close on \"{}\"", w.ids[object]));
  }

  // 3. Lift.
  const double z_closed = w.d->qpos[w.gripper.qpos[2]];
  const double lift_time = g.lift_height_m / g.speed_mps;
  if (!w.Run(lift_time + 0.2, [&](double t) {
        w.d->ctrl[w.gripper.actuator[2]] = z_closed + Progress(t, lift_time) * g.lift_height_m;
      })) {
    return w.Finish(before, t0, false, "");
  }
  if (w.BoxPos(object).z() - box.center.z() < 0.66 * g.lift_height_m) {
    return w.Finish(before, t0, false,
                    fmt::format("\"{}\" slipped out of the gripper", w.ids[object]));
  }

  // 4. Carry it out of the workspace; the rest of the pile settles without it.
  w.ParkBox(object);
  return w.Finish(before, t0, true, "");
}

}  // namespace clutterpick::world
