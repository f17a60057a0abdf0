#include "clutterpick/world/world.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include "clutterpick/core/error.h"
#include "contact_bits.h"

namespace clutterpick::world {
namespace {

using core::Vec2;
using core::Vec3;

constexpr double kGravity = 9.81;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Where the hands wait between actions: above and beside the camera, out of its view.
const Vec3 kPusherPark(-1.5, 0.0, 1.5);
const Vec3 kSupporterPark(1.5, 0.0, 1.5);
const Vec3 kGripperPark(0.0, 1.5, 1.5);

// Fraction of a timed move done after `t_s` of `duration_s`, in [0, 1]; 1 for a zero duration.
double Progress(double t_s, double duration_s) {
  return std::min(1.0, t_s / std::max(duration_s, 1e-9));
}

// MuJoCo reports problems through global callbacks. Route them into exceptions and counters
// instead of its defaults (write MUJOCO_LOG.TXT; exit() on errors). Installed once.
void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = [](const char*) {};  // counted through mjData::warning instead
    mju_user_error = [](const char* message) { throw std::runtime_error(message); };
  });
}

struct HandJoints {
  int qpos[3];  // x, y, z qpos addresses
  int dof[3];
  int actuator[3];
  int geom = -1;
};

struct GripperJoints {
  int qpos[4];  // x, y, z, yaw
  int dof[4];
  int actuator[4];
  int finger_qpos[2];
  int finger_dof[2];
  int finger_actuator[2];
  int finger_geom[2];
  int body = -1;
};

}  // namespace

// Where the supporter rests: against the side face of box k whose outward normal is closest to
// the slide direction, clear of every other box (and of the column above it). Returns the
// fingertip centre and the face's outward normal. When two faces are about equally aligned (a
// slide along the box's diagonal) either holds the box as well, so the second is tried when
// the first is not free: otherwise a yaw differing by a hundredth of a degree would decide
// between a free face and a blocked one.
std::optional<std::pair<Vec3, Vec2>> SupportContact(const core::State& state, int k,
                                                    const Vec2& direction,
                                                    const WorldConfig& config) {
  const core::YawBox box = state.objects[k].Geometry();
  const core::OrientedRect rect = box.Footprint();
  const Vec2 normals[4] = {rect.AxisX(), rect.AxisY(), -rect.AxisX(), -rect.AxisY()};
  const double depth[4] = {rect.half_extent.x(), rect.half_extent.y(), rect.half_extent.x(),
                           rect.half_extent.y()};
  int order[4] = {0, 1, 2, 3};
  std::stable_sort(order, order + 4, [&](int a, int b) {
    return normals[a].dot(direction) > normals[b].dot(direction) + 1e-9;
  });
  constexpr double kEquallyAligned = 0.05;  // cosines: faces within about 4 degrees of a tie
  const double r = config.fingertip_radius_m;
  const double height = std::max(box.center.z(), box.Bottom() + r + 0.002);
  for (int rank = 0; rank < 2; ++rank) {
    const int face = order[rank];
    if (rank > 0 &&
        normals[face].dot(direction) < normals[order[0]].dot(direction) - kEquallyAligned) {
      break;
    }
    const Vec2 n = normals[face];
    const Vec2 tangent(-n.y(), n.x());
    const double half_length = depth[(face + 1) % 4];
    const double reach = std::max(0.0, half_length - r);
    // Best is where the drag's line of action (through the box's centre along the slide) meets
    // the face: there the contact force has no moment about the box, which would otherwise
    // pivot around the fingertip and slip off it.
    const double aligned = std::clamp(
        depth[face] * direction.dot(tangent) / std::max(direction.dot(n), 1e-6), -reach, reach);
    for (double shift : {0.0, 0.01, -0.01, 0.02, -0.02, 0.04, -0.04}) {
      const double offset = aligned + shift;
      if (std::abs(offset) > reach + 1e-9) continue;
      const Vec2 xy = rect.center + n * (depth[face] + r + 0.002) + tangent * offset;
      const Vec3 point(xy.x(), xy.y(), height);
      bool clear = true;
      for (int j = 0; j < state.size() && clear; ++j) {
        if (j == k || !state.objects[j].present) continue;
        const core::YawBox other = state.objects[j].Geometry();
        if (core::PointBoxDistance(point, other) <= r + 0.001) clear = false;
        // The column the fingertip comes down through.
        if (other.Top() > height - r && other.Footprint().Contains(xy, r + 0.001)) clear = false;
      }
      if (clear) return std::pair{point, n};
    }
  }
  return std::nullopt;
}

// Where the pusher presses: a point of box s's top face that no higher box covers, from which
// the fingertip can sweep `distance` along `direction` without running into another box or the
// supporter. Of those, the one whose push line passes closest to the face's centre.
std::optional<Vec3> PressContact(const core::State& state, int s, const Vec2& direction,
                                 double distance, const std::optional<Vec3>& supporter,
                                 const WorldConfig& config) {
  const core::YawBox box = state.objects[s].Geometry();
  const core::OrientedRect rect = box.Footprint();
  const double r = config.fingertip_radius_m;
  const double top = box.Top();
  constexpr double kStep = 0.005;
  constexpr double kMargin = 0.003;
  // Only boxes higher than the top face can cover it or stand in the sweep's way.
  struct Obstacle {
    core::OrientedRect footprint;
    bool in_sweep;  // its bottom is below the fingertip's height
  };
  std::vector<Obstacle> obstacles;
  for (int j = 0; j < state.size(); ++j) {
    if (j == s || !state.objects[j].present) continue;
    const core::YawBox other = state.objects[j].Geometry();
    if (other.Top() <= top + core::kAboveToleranceM) continue;
    obstacles.push_back({other.Footprint(), other.Bottom() < top + 2 * r + kMargin});
  }
  const bool supporter_in_sweep =
      supporter && std::abs(supporter->z() - (top + r)) < 2 * r + kMargin;
  auto clear = [&](const Vec2& p, const Vec2& end) {
    for (const Obstacle& o : obstacles) {
      // Covered from above, so the fingertip cannot come down here.
      if (o.footprint.Contains(p, r + kMargin)) return false;
      // In the way of the sweep at the fingertip's height.
      if (o.in_sweep && core::SegmentIntersectsRect(p, end, o.footprint, r + kMargin)) return false;
    }
    return !(supporter_in_sweep &&
             core::PointSegmentDistance(supporter->head<2>(), p, end) < 2 * r + kMargin);
  };
  const double ax = std::max(0.0, rect.half_extent.x() - r);
  const double ay = std::max(0.0, rect.half_extent.y() - r);
  // A grid of at most kStep spacing, edges and centre lines included (an even count of steps;
  // the tolerance keeps 0.14 / 0.005 from rounding up to 29).
  const int nx = 2 * static_cast<int>(std::ceil(ax / kStep - 1e-9));
  const int ny = 2 * static_cast<int>(std::ceil(ay / kStep - 1e-9));
  auto grid_point = [&](int ix, int iy) {
    const double a = nx > 0 ? -ax + 2.0 * ax * ix / nx : 0.0;
    const double b = ny > 0 ? -ay + 2.0 * ay * iy / ny : 0.0;
    return Vec2(rect.center + a * rect.AxisX() + b * rect.AxisY());
  };
  // The centre is the only point of score 0, and most presses find it clear.
  const Vec2 centre = grid_point(nx / 2, ny / 2);
  if (clear(centre, centre + distance * direction)) return Vec3(centre.x(), centre.y(), top);
  std::optional<Vec3> best;
  double best_score = 1e9;
  for (int ix = 0; ix <= nx; ++ix) {
    for (int iy = 0; iy <= ny; ++iy) {
      const Vec2 p = grid_point(ix, iy);
      // The push's moment arm about the centre turns the box; distance along the push matters
      // less. So rank by the perpendicular offset first.
      const Vec2 offset = p - rect.center;
      const double score = std::abs(offset.x() * direction.y() - offset.y() * direction.x()) +
                           0.25 * std::abs(offset.dot(direction));
      if (score >= best_score || !clear(p, p + distance * direction)) continue;
      best = Vec3(p.x(), p.y(), top);
      best_score = score;
    }
  }
  return best;
}

struct World::Impl {
  WorldConfig config;
  core::Table table;
  std::vector<core::Box> boxes;  // State order
  std::vector<std::string> ids;
  std::string mjcf;
  mjModel* m = nullptr;
  mjData* d = nullptr;

  std::vector<int> geom;
  std::vector<int> qpos;
  std::vector<int> dof;
  std::vector<int> pad;  // equality id of each box's sticky pad
  std::vector<bool> removed;
  HandJoints pusher;
  HandJoints supporter;
  GripperJoints gripper;
  int warnings_seen = 0;
  std::optional<std::string> fault;

  ~Impl() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }

  void Joint(const std::string& name, int* qpos_adr, int* dof_adr) const {
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (id < 0) throw std::logic_error("MJCF lacks joint " + name);
    *qpos_adr = m->jnt_qposadr[id];
    *dof_adr = m->jnt_dofadr[id];
  }
  int Actuator(const std::string& name) const {
    const int id = mj_name2id(m, mjOBJ_ACTUATOR, name.c_str());
    if (id < 0) throw std::logic_error("MJCF lacks actuator " + name);
    return id;
  }

  void BindHand(const std::string& name, HandJoints* hand) {
    const char* axes[] = {"_x", "_y", "_z"};
    for (int a = 0; a < 3; ++a) {
      Joint(name + axes[a], &hand->qpos[a], &hand->dof[a]);
      hand->actuator[a] = Actuator(name + axes[a]);
    }
    hand->geom = mj_name2id(m, mjOBJ_GEOM, name.c_str());
  }

  void BindGripper() {
    const char* axes[] = {"_x", "_y", "_z", "_yaw"};
    for (int a = 0; a < 4; ++a) {
      Joint(std::string("gripper") + axes[a], &gripper.qpos[a], &gripper.dof[a]);
      gripper.actuator[a] = Actuator(std::string("gripper") + axes[a]);
    }
    const char* sides[] = {"finger_a", "finger_b"};
    for (int s = 0; s < 2; ++s) {
      Joint(sides[s], &gripper.finger_qpos[s], &gripper.finger_dof[s]);
      gripper.finger_actuator[s] = Actuator(sides[s]);
      gripper.finger_geom[s] = mj_name2id(m, mjOBJ_GEOM, sides[s]);
    }
    gripper.body = mj_name2id(m, mjOBJ_BODY, "gripper");
  }

  // Gravity compensation of the robot's vertical joints (MuJoCo 2.2 has no gravcomp).
  void CompensateRobotGravity() {
    const int pusher_body = mj_name2id(m, mjOBJ_BODY, "pusher");
    const int supporter_body = mj_name2id(m, mjOBJ_BODY, "supporter");
    d->qfrc_applied[pusher.dof[2]] = m->body_subtreemass[pusher_body] * kGravity;
    d->qfrc_applied[supporter.dof[2]] = m->body_subtreemass[supporter_body] * kGravity;
    d->qfrc_applied[gripper.dof[2]] = m->body_subtreemass[gripper.body] * kGravity;
  }

  // --- simulation ------------------------------------------------------------------------------

  // A box takes the table plane's contacts while its centre is over the table, where a real
  // table would hold it up; past the edge it falls.
  void UpdateTableContacts() {
    if (config.table_top != TableTop::kPlane) return;
    const Vec2 half = 0.5 * table.size;
    for (size_t i = 0; i < boxes.size(); ++i) {
      const mjtNum* q = d->qpos + qpos[i];
      const bool over = std::abs(q[0]) <= half.x() && std::abs(q[1]) <= half.y();
      m->geom_conaffinity[geom[i]] =
          over ? contact_bits::kBoxOverTable : contact_bits::kBoxOffTable;
    }
  }

  bool Step() {
    if (fault) return false;
    UpdateTableContacts();
    try {
      mj_step(m, d);
    } catch (const std::runtime_error& error) {
      fault = fmt::format("MuJoCo error at t = {:.3f} s: {}", d->time, error.what());
      return false;
    }
    int warnings = 0;
    for (int w = 0; w < mjNWARNING; ++w) warnings += d->warning[w].number;
    if (warnings != warnings_seen) {
      for (int w = 0; w < mjNWARNING; ++w) {
        if (d->warning[w].number > 0) {
          static const char* kNames[] = {"near-singular inertia",
                                         "contact list full",
                                         "constraint list full",
                                         "visual geom list full",
                                         "bad qpos",
                                         "bad qvel",
                                         "bad qacc",
                                         "bad ctrl"};
          fault = fmt::format("MuJoCo warning at t = {:.3f} s: {}", d->time,
                              w < 8 ? kNames[w] : "unknown");
          break;
        }
      }
      warnings_seen = warnings;
      return false;
    }
    for (int i = 0; i < m->nq; ++i) {
      if (!std::isfinite(d->qpos[i])) {
        fault = fmt::format("non-finite state at t = {:.3f} s", d->time);
        return false;
      }
    }
    // Nothing in this cell moves this fast unless the integration has blown up.
    constexpr double kRunawaySpeedMps = 5.0;
    for (size_t i = 0; i < boxes.size(); ++i) {
      const double speed = LinearSpeed(i);
      if (!removed[i] && speed > kRunawaySpeedMps) {
        fault =
            fmt::format("\"{}\" moves at {:.1f} m/s at t = {:.3f} s: the simulation went unstable",
                        ids[i], speed, d->time);
        return false;
      }
    }
    return true;
  }

  // Runs `duration_s` of simulation, calling `control(t)` before every step with the time since
  // the phase began; stops early when `done()` holds. False on a fault.
  bool Run(double duration_s, const std::function<void(double)>& control,
           const std::function<bool()>& done = nullptr) {
    const int steps = static_cast<int>(std::ceil(duration_s / m->opt.timestep));
    for (int k = 0; k < steps; ++k) {
      if (control) control(k * m->opt.timestep);
      if (!Step()) return false;
      if (done && done()) break;
    }
    return true;
  }

  // Kinematics of the current qpos, so positions read from mjData are up to date.
  void Sync() {
    UpdateTableContacts();
    mj_forward(m, d);
  }

  // Speeds of box i from its free joint's velocity (linear m/s, angular rad/s).
  double LinearSpeed(int i) const {
    const mjtNum* v = d->qvel + dof[i];
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  double AngularSpeed(int i) const {
    const mjtNum* v = d->qvel + dof[i] + 3;
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }

  // Runs until every box is slower than the threshold for 50 ms (at least `min_s`, at most the
  // configured limit). Returns whether it came to rest; false also on a fault.
  // Steps until every box is at rest (true) or the time limit passes (false); `give_up`, when
  // set, is asked every few steps and ends the settling early (false) when it says so.
  bool SettleBoxes(double min_s, const std::function<bool()>& give_up = {}) {
    const int needed = static_cast<int>(std::ceil(0.05 / m->opt.timestep));
    const double angular_limit = 0.02;  // rad/s
    int quiet = 0;
    const int steps = static_cast<int>(std::ceil(config.settle_max_s / m->opt.timestep));
    const int min_steps = static_cast<int>(std::ceil(min_s / m->opt.timestep));
    for (int k = 0; k < steps; ++k) {
      if (!Step()) return false;
      bool at_rest = true;
      for (size_t i = 0; i < boxes.size() && at_rest; ++i) {
        at_rest = removed[i] ||
                  (LinearSpeed(i) < config.settle_speed_mps && AngularSpeed(i) < angular_limit);
      }
      quiet = at_rest ? quiet + 1 : 0;
      if (quiet >= needed && k >= min_steps) return true;
      if (give_up && k % 10 == 0 && give_up()) return false;
    }
    return false;
  }

  // --- reading the state -------------------------------------------------------------------------

  Vec3 BoxPos(int i) const {
    return {d->qpos[qpos[i]], d->qpos[qpos[i] + 1], d->qpos[qpos[i] + 2]};
  }

  // Rotation matrix (row-major) of box i from its quaternion.
  void BoxRotation(int i, mjtNum rotation[9]) const {
    mju_quat2Mat(rotation, d->qpos + qpos[i] + 3);
  }

  double BoxYaw(int i) const {
    mjtNum rotation[9];
    BoxRotation(i, rotation);
    return core::WrapHalfTurn(std::atan2(rotation[3], rotation[0]));
  }

  double BoxTiltDeg(int i) const {
    mjtNum rotation[9];
    BoxRotation(i, rotation);
    return std::acos(std::clamp(static_cast<double>(rotation[8]), -1.0, 1.0)) * kRadToDeg;
  }

  core::State State() const {
    core::State state;
    for (size_t i = 0; i < boxes.size(); ++i) {
      state.objects.push_back({BoxPos(i), BoxYaw(i), boxes[i].size, !removed[i]});
    }
    return state;
  }

  // Normal force of the contacts between geoms `a` and `b` (either order), summed.
  double ContactForce(int a, int b) const {
    double total = 0.0;
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& contact = d->contact[c];
      if ((contact.geom1 == a && contact.geom2 == b) ||
          (contact.geom1 == b && contact.geom2 == a)) {
        mjtNum force[6];
        mj_contactForce(m, d, c, force);
        total += std::abs(force[0]);
      }
    }
    return total;
  }

  // The geom that geom `a` touches hardest with more than `threshold_n`, or -1.
  int TouchedGeom(int a, double threshold_n) const {
    int touched = -1;
    double best = threshold_n;
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& contact = d->contact[c];
      if (contact.geom1 != a && contact.geom2 != a) continue;
      mjtNum force[6];
      mj_contactForce(m, d, c, force);
      if (std::abs(force[0]) > best) {
        best = std::abs(force[0]);
        touched = contact.geom1 == a ? contact.geom2 : contact.geom1;
      }
    }
    return touched;
  }

  std::string GeomLabel(int g) const {
    for (size_t i = 0; i < boxes.size(); ++i) {
      if (geom[i] == g) return "\"" + ids[i] + "\"";
    }
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    return name ? name : "an unnamed geom";
  }

  // --- moving the hands
  // ----------------------------------------------------------------------------

  // Places a hand (free space only: the robot's approach moves are not the physics of interest).
  void PlaceHand(const HandJoints& hand, const Vec3& position) {
    for (int a = 0; a < 3; ++a) {
      d->qpos[hand.qpos[a]] = position[a];
      d->qvel[hand.dof[a]] = 0.0;
      d->ctrl[hand.actuator[a]] = position[a];
    }
  }
  Vec3 HandPosition(const HandJoints& hand) const {
    return {d->qpos[hand.qpos[0]], d->qpos[hand.qpos[1]], d->qpos[hand.qpos[2]]};
  }
  void CommandHand(const HandJoints& hand, const Vec3& target) {
    for (int a = 0; a < 3; ++a) d->ctrl[hand.actuator[a]] = target[a];
  }

  void PlaceGripper(const Vec3& position, double yaw, double finger_offset) {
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

  void ParkRobot() {
    PlaceHand(pusher, kPusherPark);
    PlaceHand(supporter, kSupporterPark);
    PlaceGripper(kGripperPark, 0.0, 0.5 * config.gripper.max_opening_m);
    for (int e = 0; e < m->neq; ++e) m->eq_active[e] = 0;
  }

  // Takes a lifted box out of the workspace: it is put down on the floor far from the table.
  void ParkBox(int i) {
    removed[i] = true;
    mjtNum* q = d->qpos + qpos[i];
    q[0] = 3.0 + 0.5 * i;
    q[1] = 3.0;
    q[2] = -0.75 + 0.5 * boxes[i].size.z() + 1e-3;
    q[3] = 1.0;
    q[4] = q[5] = q[6] = 0.0;
    for (int k = 0; k < 6; ++k) d->qvel[dof[i] + k] = 0.0;
  }

  // --- planning the hands' contact points --------------------------------------------------------

  std::optional<std::pair<Vec3, Vec2>> SupportPoint(int k, const Vec2& direction) const {
    return SupportContact(State(), k, direction, config);
  }
  std::optional<Vec3> PressPoint(int s, const Vec2& direction, double distance,
                                 const std::optional<Vec3>& supporter) const {
    return PressContact(State(), s, direction, distance, supporter, config);
  }

  // --- the outcome of an action ---------------------------------------------------------------

  ActionResult Outcome(const core::State& before) const {
    ActionResult result;
    const core::State after = State();
    const Vec2 half_table = 0.5 * table.size;
    result.translation_m.resize(boxes.size(), 0.0);
    for (size_t i = 0; i < boxes.size(); ++i) {
      const bool lifted_now = removed[i] && before.objects[i].present;
      if (lifted_now) result.lifted_object = static_cast<int>(i);
      if (!before.objects[i].present) continue;
      if (!lifted_now) {
        result.translation_m[i] = (after.objects[i].pos - before.objects[i].pos).norm();
        if (i == 0) continue;
        result.moving_amount_m += result.translation_m[i];
        const Vec3& p = after.objects[i].pos;
        const bool tipped = BoxTiltDeg(i) > config.collapse_tilt_deg;
        const bool dropped = before.objects[i].pos.z() - p.z() > config.collapse_drop_m;
        const bool off_table =
            std::abs(p.x()) > half_table.x() || std::abs(p.y()) > half_table.y() || p.z() < 0.0;
        if (tipped || dropped || off_table) result.collapsed.push_back(static_cast<int>(i));
      }
    }
    result.collapse = !result.collapsed.empty();
    for (size_t i = 0; i < boxes.size(); ++i) result.objects.push_back(Report(i));
    result.fault = fault;
    return result;
  }

  ObjectReport Report(int i) const {
    return {BoxPos(i), BoxYaw(i), BoxTiltDeg(i), static_cast<bool>(removed[i])};
  }

  ActionResult Rejected(const std::string& reason) const {
    ActionResult result = Outcome(State());
    result.ok = false;
    result.rejected = true;
    result.reason = reason;
    return result;
  }

  ActionResult Finish(const core::State& before, double t0, bool ok, const std::string& reason) {
    ParkRobot();
    if (!fault) SettleBoxes(0.2);
    Sync();
    ActionResult result = Outcome(before);
    result.ok = ok && !fault;
    result.reason = fault ? "simulation fault" : reason;
    result.sim_time_s = d->time - t0;
    return result;
  }
};

// --- World ---------------------------------------------------------------------------------------

World::World(const core::Scene& scene, const WorldConfig& config)
    : impl_(std::make_unique<Impl>()) {
  InstallMujocoHandlers();
  Impl& w = *impl_;
  w.config = config;
  w.table = scene.table;
  for (int index : core::TargetFirstOrder(scene)) {
    w.boxes.push_back(scene.objects[index]);
    w.ids.push_back(scene.objects[index].id);
  }
  if (w.boxes.empty() || scene.TargetIndex() < 0) {
    throw core::InputError(scene.name, "target", "the scene has no target object");
  }
  w.mjcf = BuildMjcf(w.boxes, w.table, config);

  // Compile from memory through MuJoCo's virtual file system (a large struct: on the heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kFile = "clutterpick.xml";
  mj_makeEmptyFileVFS(vfs.get(), kFile, static_cast<int>(w.mjcf.size()));
  const int file = mj_findFileVFS(vfs.get(), kFile);
  std::memcpy(vfs->filedata[file], w.mjcf.data(), w.mjcf.size());
  char error[1000] = "";
  try {
    // Worlds are built on several threads at once (dataset generation); MuJoCo 2.2 does not
    // promise that its XML compiler is reentrant, so one compiles at a time.
    static std::mutex compile_mutex;
    const std::lock_guard<std::mutex> lock(compile_mutex);
    w.m = mj_loadXML(kFile, vfs.get(), error, sizeof(error));
  } catch (const std::runtime_error& e) {
    std::snprintf(error, sizeof(error), "%s", e.what());
  }
  mj_deleteVFS(vfs.get());
  if (!w.m)
    throw core::InputError(scene.name, "", std::string("MuJoCo rejected the scene: ") + error);
  w.d = mj_makeData(w.m);

  for (size_t i = 0; i < w.boxes.size(); ++i) {
    const std::string name = fmt::format("obj{}", i);
    w.geom.push_back(mj_name2id(w.m, mjOBJ_GEOM, name.c_str()));
    int q = 0, v = 0;
    w.Joint(name, &q, &v);
    w.qpos.push_back(q);
    w.dof.push_back(v);
    w.pad.push_back(mj_name2id(w.m, mjOBJ_EQUALITY, fmt::format("pad{}", i).c_str()));
  }
  w.removed.assign(w.boxes.size(), false);
  w.BindHand("pusher", &w.pusher);
  w.BindHand("supporter", &w.supporter);
  w.BindGripper();
  w.CompensateRobotGravity();
  w.ParkRobot();
  w.Sync();
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

SettleReport World::Settle(bool stop_when_unstable) {
  Impl& w = *impl_;
  const core::State before = w.State();
  SettleReport report;
  std::function<bool()> unstable;
  if (stop_when_unstable) {
    unstable = [&w, &before] {
      for (size_t i = 0; i < w.boxes.size(); ++i) {
        const double shift = (w.BoxPos(static_cast<int>(i)) - before.objects[i].pos).norm();
        if (shift > w.config.unstable_shift_m ||
            w.BoxTiltDeg(static_cast<int>(i)) > w.config.unstable_tilt_deg) {
          return true;
        }
      }
      return false;
    };
  }
  report.settled = w.SettleBoxes(0.3, unstable);
  w.Sync();
  report.fault = w.fault;
  const core::State after = w.State();
  for (int i = 0; i < after.size(); ++i) {
    const double shift = (after.objects[i].pos - before.objects[i].pos).norm();
    const double tilt = w.BoxTiltDeg(i);
    if (report.worst_object < 0 || shift > report.max_shift_m) {
      report.max_shift_m = shift;
      report.worst_object = i;
    }
    report.max_tilt_deg = std::max(report.max_tilt_deg, tilt);
  }
  report.stable = report.settled && !report.fault &&
                  report.max_shift_m <= w.config.unstable_shift_m &&
                  report.max_tilt_deg <= w.config.unstable_tilt_deg;
  return report;
}

std::string DescribeInstability(const SettleReport& report, const std::vector<std::string>& ids) {
  if (report.fault) return "simulation fault while settling: " + *report.fault;
  if (report.stable) return "";
  return fmt::format("unstable: \"{}\" moved {:.1f} mm while settling (largest tilt {:.1f} deg){}",
                     ids[report.worst_object], report.max_shift_m * 1e3, report.max_tilt_deg,
                     report.settled ? "" : "; it did not come to rest");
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
  const double r = w.config.fingertip_radius_m;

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
  const GripperConfig& g = w.config.gripper;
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
  const double depth = std::min(g.insertion_depth_m, 0.8 * box.size.z());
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

bool World::Wait(double seconds) {
  Impl& w = *impl_;
  const bool ok = w.Run(seconds, nullptr);
  w.Sync();
  return ok;
}

core::State World::TrueState() const { return impl_->State(); }

ObjectReport World::Report(int object) const { return impl_->Report(object); }

std::optional<GraspPose> World::NominalGraspPose(int object) const {
  return NominalGraspPoseOf(impl_->State().objects.at(object), impl_->config.gripper);
}

std::optional<GraspPose> NominalGraspPoseOf(const core::ObjectState& box, const GripperConfig& g) {
  // Close across the narrower side when it fits, else across the wider one.
  const bool x_narrower = box.size.x() <= box.size.y();
  for (const bool across_x : {x_narrower, !x_narrower}) {
    const double width = across_x ? box.size.x() : box.size.y();
    const double opening = width + 2.0 * g.clearance_m;
    if (opening <= g.max_opening_m) {
      const double yaw = box.yaw + (across_x ? 0.0 : 0.5 * std::numbers::pi);
      return GraspPose{box.pos.head<2>(), yaw, opening};
    }
  }
  return std::nullopt;
}

WorldConfig SizedForSettling(WorldConfig config, int boxes) {
  config.max_constraint_rows = std::min(config.max_constraint_rows, 300 + 100 * boxes);
  config.max_contacts = std::min(config.max_contacts, 100 + 40 * boxes);
  return config;
}

RgbdImage World::Render(core::Rng& rng) const {
  const Impl& w = *impl_;
  RgbdImage image;
  image.intrinsics = CameraIntrinsics::FromConfig(w.config.camera);
  const int width = image.width();
  const int height = image.height();
  image.depth_m.assign(static_cast<size_t>(width) * height, 0.0f);
  image.rgb.assign(static_cast<size_t>(width) * height * 3, 0);

  // Colour of every geom the camera can see.
  std::vector<Rgb> geom_color(w.m->ngeom, kFloorColor);
  for (int g = 0; g < w.m->ngeom; ++g) {
    for (int c = 0; c < 3; ++c) {
      geom_color[g][c] = static_cast<uint8_t>(std::lround(255.0 * w.m->geom_rgba[4 * g + c]));
    }
  }
  const mjtByte visible_groups[mjNGROUP] = {1, 1, 0, 0, 0, 0};  // boxes, table and floor
  const mjtNum origin[3] = {0.0, 0.0, w.config.camera.height_m};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Vec3 ray = image.intrinsics.RayDirection(u + 0.5, v + 0.5);
      const double length = ray.norm();
      const mjtNum direction[3] = {ray.x() / length, ray.y() / length, ray.z() / length};
      int hit = -1;
      const mjtNum distance = mj_ray(w.m, w.d, origin, direction, visible_groups, 1, -1, &hit);
      const size_t pixel = static_cast<size_t>(v) * width + u;
      if (hit < 0 || distance < 0) continue;
      double depth = distance / length;  // along the optical axis
      depth += rng.Normal(0.0, DepthNoiseSigma(w.config.camera, depth));
      depth = std::round(depth / w.config.camera.quantum_m) * w.config.camera.quantum_m;
      image.depth_m[pixel] = static_cast<float>(depth);
      for (int c = 0; c < 3; ++c) image.rgb[3 * pixel + c] = geom_color[hit][c];
    }
  }
  return image;
}

const std::vector<std::string>& World::ids() const { return impl_->ids; }
const WorldConfig& World::config() const { return impl_->config; }
double World::sim_time_s() const { return impl_->d->time; }
long World::steps() const { return std::lround(impl_->d->time / impl_->m->opt.timestep); }
bool World::faulted() const { return impl_->fault.has_value(); }
const std::string& World::mjcf() const { return impl_->mjcf; }

}  // namespace clutterpick::world
