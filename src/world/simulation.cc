#include <mutex>

#include "world_impl.h"

namespace clutterpick::world {

World::Impl::~Impl() {
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
}

void World::Impl::Joint(const std::string& name, int* qpos_adr, int* dof_adr) const {
  const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  if (id < 0) throw std::logic_error("MJCF lacks joint " + name);
  *qpos_adr = m->jnt_qposadr[id];
  *dof_adr = m->jnt_dofadr[id];
}

int World::Impl::Actuator(const std::string& name) const {
  const int id = mj_name2id(m, mjOBJ_ACTUATOR, name.c_str());
  if (id < 0) throw std::logic_error("MJCF lacks actuator " + name);
  return id;
}

void World::Impl::BindHand(const std::string& name, HandJoints* hand) {
  const char* axes[] = {"_x", "_y", "_z"};
  for (int a = 0; a < 3; ++a) {
    Joint(name + axes[a], &hand->qpos[a], &hand->dof[a]);
    hand->actuator[a] = Actuator(name + axes[a]);
  }
  hand->geom = mj_name2id(m, mjOBJ_GEOM, name.c_str());
}

void World::Impl::BindGripper() {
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
void World::Impl::CompensateRobotGravity() {
  const int pusher_body = mj_name2id(m, mjOBJ_BODY, "pusher");
  const int supporter_body = mj_name2id(m, mjOBJ_BODY, "supporter");
  d->qfrc_applied[pusher.dof[2]] = m->body_subtreemass[pusher_body] * kGravity;
  d->qfrc_applied[supporter.dof[2]] = m->body_subtreemass[supporter_body] * kGravity;
  d->qfrc_applied[gripper.dof[2]] = m->body_subtreemass[gripper.body] * kGravity;
}

// A box takes the table plane's contacts while its centre is over the table, where a real
// table would hold it up; past the edge it falls.
void World::Impl::UpdateTableContacts() {
  if (config.table_top != TableTop::kPlane) return;
  const Vec2 half = 0.5 * table.size;
  for (size_t i = 0; i < boxes.size(); ++i) {
    const mjtNum* q = d->qpos + qpos[i];
    const bool over = std::abs(q[0]) <= half.x() && std::abs(q[1]) <= half.y();
    m->geom_conaffinity[geom[i]] = over ? contact_bits::kBoxOverTable : contact_bits::kBoxOffTable;
  }
}

bool World::Impl::Step() {
  if (fault) return false;
  UpdateTableContacts();
  if (const auto error = GuardMujoco([this] { mj_step(m, d); })) {
    fault = fmt::format("MuJoCo error at t = {:.3f} s: {}", d->time, *error);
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
bool World::Impl::Run(double duration_s, const std::function<void(double)>& control,
                      const std::function<bool()>& done) {
  const int steps = static_cast<int>(std::ceil(duration_s / m->opt.timestep));
  for (int k = 0; k < steps; ++k) {
    if (control) control(k * m->opt.timestep);
    if (!Step()) return false;
    if (done && done()) break;
  }
  return true;
}

// Kinematics of the current qpos, so positions read from mjData are up to date.
void World::Impl::Sync() {
  if (fault) return;
  UpdateTableContacts();
  if (const auto error = GuardMujoco([this] { mj_forward(m, d); })) {
    fault = fmt::format("MuJoCo error at t = {:.3f} s: {}", d->time, *error);
  }
}

// Speeds of box i from its free joint's velocity (linear m/s, angular rad/s).
double World::Impl::LinearSpeed(int i) const {
  const mjtNum* v = d->qvel + dof[i];
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double World::Impl::AngularSpeed(int i) const {
  const mjtNum* v = d->qvel + dof[i] + 3;
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// Steps until every box is at rest (true) or the time limit passes (false); `give_up`, when
// set, is asked every few steps and ends the settling early (false) when it says so.
bool World::Impl::SettleBoxes(double min_s, const std::function<bool()>& give_up) {
  const int steps = static_cast<int>(std::ceil(config.settle_max_s / m->opt.timestep));
  const int min_steps = static_cast<int>(std::ceil(min_s / m->opt.timestep));
  int quiet = 0;
  for (int k = 0; k < steps; ++k) {
    if (!Step()) return false;
    quiet = BoxesAtRest() ? quiet + 1 : 0;
    if (quiet >= QuietSteps() && k >= min_steps) return true;
    if (give_up && k % 10 == 0 && give_up()) return false;
  }
  return false;
}

// Every box in the workspace slower than the settling thresholds.
bool World::Impl::BoxesAtRest() const {
  for (size_t i = 0; i < boxes.size(); ++i) {
    if (removed[i]) continue;
    if (LinearSpeed(i) >= config.settle_speed_mps || AngularSpeed(i) >= config.settle_turn_rad_s)
      return false;
  }
  return true;
}

int World::Impl::QuietSteps() const {
  return static_cast<int>(std::ceil(config.settle_quiet_s / m->opt.timestep));
}

Vec3 World::Impl::BoxPos(int i) const {
  return {d->qpos[qpos[i]], d->qpos[qpos[i] + 1], d->qpos[qpos[i] + 2]};
}

// Rotation matrix (row-major) of box i from its quaternion.
void World::Impl::BoxRotation(int i, mjtNum rotation[9]) const {
  mju_quat2Mat(rotation, d->qpos + qpos[i] + 3);
}

double World::Impl::BoxYaw(int i) const {
  mjtNum rotation[9];
  BoxRotation(i, rotation);
  return core::WrapHalfTurn(std::atan2(rotation[3], rotation[0]));
}

double World::Impl::BoxTiltDeg(int i) const {
  mjtNum rotation[9];
  BoxRotation(i, rotation);
  return std::acos(std::clamp(static_cast<double>(rotation[8]), -1.0, 1.0)) * kRadToDeg;
}

core::State World::Impl::State() const {
  core::State state;
  for (size_t i = 0; i < boxes.size(); ++i) {
    state.objects.push_back({BoxPos(i), BoxYaw(i), boxes[i].size, !removed[i]});
  }
  return state;
}

// Normal force of the contacts between geoms `a` and `b` (either order), summed.
double World::Impl::ContactForce(int a, int b) const {
  double total = 0.0;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& contact = d->contact[c];
    if ((contact.geom1 == a && contact.geom2 == b) || (contact.geom1 == b && contact.geom2 == a)) {
      mjtNum force[6];
      mj_contactForce(m, d, c, force);
      total += std::abs(force[0]);
    }
  }
  return total;
}

// The geom that geom `a` touches hardest with more than `threshold_n`, or -1.
int World::Impl::TouchedGeom(int a, double threshold_n) const {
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

std::string World::Impl::GeomLabel(int g) const {
  for (size_t i = 0; i < boxes.size(); ++i) {
    if (geom[i] == g) return "\"" + ids[i] + "\"";
  }
  const char* name = mj_id2name(m, mjOBJ_GEOM, g);
  return name ? name : "an unnamed geom";
}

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
  // MuJoCo's compiler catches its engine's errors itself (a handler of its own thread) and
  // reports them in `error`, as its parser does.
  char error[1000] = "";
  {
    // Worlds are built on several threads at once (dataset generation); MuJoCo 2.2 does not
    // promise that its XML compiler is reentrant, so one compiles at a time.
    static std::mutex compile_mutex;
    const std::lock_guard<std::mutex> lock(compile_mutex);
    w.m = mj_loadXML(kFile, vfs.get(), error, sizeof(error));
  }
  mj_deleteVFS(vfs.get());
  if (!w.m)
    throw core::InputError(scene.name, "", std::string("MuJoCo rejected the scene: ") + error);
  if (config.stack_mjtnums > 0) w.m->nstack = config.stack_mjtnums;
  const auto make_error = GuardMujoco([&w] { w.d = mj_makeData(w.m); });
  if (make_error || !w.d) {
    throw core::InputError(scene.name, "",
                           "MuJoCo could not make the simulation's data: " +
                               make_error.value_or("its buffers are too large"));
  }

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
  report.settled = w.SettleBoxes(w.config.scene_settle_min_s, unstable);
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

bool World::Wait(double seconds) {
  Impl& w = *impl_;
  const bool ok = w.Run(seconds, nullptr);
  w.Sync();
  return ok;
}

namespace {

template <typename T>
std::vector<T> Copied(const T* data, int n) {
  return std::vector<T>(data, data + n);
}

template <typename T>
void CopyBack(const std::vector<T>& from, T* to) {
  std::copy(from.begin(), from.end(), to);
}

}  // namespace

WorldCheckpoint World::Save() const {
  const Impl& w = *impl_;
  const mjModel* m = w.m;
  const mjData* d = w.d;
  WorldCheckpoint c;
  c.time = d->time;
  c.qpos = Copied(d->qpos, m->nq);
  c.qvel = Copied(d->qvel, m->nv);
  c.act = Copied(d->act, m->na);
  c.ctrl = Copied(d->ctrl, m->nu);
  c.qacc_warmstart = Copied(d->qacc_warmstart, m->nv);
  c.qfrc_applied = Copied(d->qfrc_applied, m->nv);
  c.xfrc_applied = Copied(d->xfrc_applied, 6 * m->nbody);
  // MuJoCo 2.2 keeps the pads' switches and anchors in the model.
  c.eq_data = Copied(m->eq_data, mjNEQDATA * m->neq);
  c.eq_active = Copied(m->eq_active, m->neq);
  for (int k = 0; k < mjNWARNING; ++k) c.warnings.push_back(d->warning[k].number);
  c.removed = w.removed;
  c.fault = w.fault;
  return c;
}

void World::Restore(const WorldCheckpoint& c) {
  Impl& w = *impl_;
  mjData* d = w.d;
  if (c.qpos.size() != static_cast<size_t>(w.m->nq) || c.removed.size() != w.boxes.size()) {
    throw std::logic_error("World::Restore: a checkpoint of another world");
  }
  d->time = c.time;
  CopyBack(c.qpos, d->qpos);
  CopyBack(c.qvel, d->qvel);
  CopyBack(c.act, d->act);
  CopyBack(c.ctrl, d->ctrl);
  CopyBack(c.qacc_warmstart, d->qacc_warmstart);
  CopyBack(c.qfrc_applied, d->qfrc_applied);
  CopyBack(c.xfrc_applied, d->xfrc_applied);
  CopyBack(c.eq_data, w.m->eq_data);
  CopyBack(c.eq_active, w.m->eq_active);
  for (int k = 0; k < mjNWARNING; ++k) d->warning[k].number = c.warnings[k];
  w.warnings_seen = 0;
  for (int number : c.warnings) w.warnings_seen += number;
  w.removed = c.removed;
  w.fault = c.fault;
  w.Sync();
}

core::State World::TrueState() const { return impl_->State(); }

ObjectReport World::Report(int object) const { return impl_->Report(object); }

std::optional<GraspPose> World::NominalGraspPose(int object) const {
  return NominalGraspPoseOf(impl_->State().objects.at(object), impl_->config.cell.hands.gripper);
}

WorldConfig SizedForPile(WorldConfig config, int boxes) {
  config.max_constraint_rows = std::min(config.max_constraint_rows, 100 + 40 * boxes);
  config.max_contacts = std::min(config.max_contacts, 100 + 40 * boxes);
  return config;
}

WorldConfig FixedPhaseWorld(WorldConfig config) {
  config.sparse_solver = false;
  config.scene_settle_min_s = 0.3;
  config.action_settle_min_s = 0.2;
  config.phases_end_at_rest = false;
  return config;
}

const std::vector<std::string>& World::ids() const { return impl_->ids; }
const WorldConfig& World::config() const { return impl_->config; }
double World::sim_time_s() const { return impl_->d->time; }
long World::steps() const { return std::lround(impl_->d->time / impl_->m->opt.timestep); }
bool World::faulted() const { return impl_->fault.has_value(); }
const std::string& World::mjcf() const { return impl_->mjcf; }

}  // namespace clutterpick::world
