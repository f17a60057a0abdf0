#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "clutterpick/core/action.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/scene.h"
#include "clutterpick/core/state.h"
#include "clutterpick/world/camera.h"

namespace clutterpick::world {

// The parallel gripper of Remove and Grasp, shaped like a Robotiq 2F-140.
struct GripperConfig {
  double max_opening_m = 0.14;
  double finger_thickness_m = 0.01;  // along the closing direction
  double pad_width_m = 0.02;         // across it
  double pad_height_m = 0.03;
  double finger_height_m = 0.08;    // pad plus the finger link above it
  double clearance_m = 0.015;       // between each open finger and the box it will grasp
  double insertion_depth_m = 0.02;  // pads reach this far below the box's top
  double grip_force_n = 20.0;
  double lift_height_m = 0.15;
  double speed_mps = 0.1;  // coming down and lifting
};

// What boxes rest on. MuJoCo 2.2's box-box collider throws boxes resting on a large box geom
// (docs/decisions.md, "The table top"), so the top is a plane by default.
enum class TableTop {
  // A plane at z = 0 that holds a box while the box's centre is over the table; past the edge
  // the box falls to the floor.
  kPlane,
  // One box geom 5 cm thick, as before 2026-12: kept to reproduce the comparison.
  kBox,
};

// Every physical parameter of the robot cell; defaults follow DESIGN.md section 4.2.
struct WorldConfig {
  TableTop table_top = TableTop::kPlane;
  double timestep_s = 0.002;
  // Contacts: solref's time constant (critically damped), the elliptic cones' friction-to-normal
  // impedance ratio and MuJoCo's no-slip passes; docs/decisions.md, "Contact stiffness".
  double contact_timeconst_s = 0.005;
  std::array<double, 2> contact_impedance = {0.95, 0.99};  // solimp's dmin and dmax
  double impratio = 10.0;
  int noslip_iterations = 0;
  // MuJoCo 2.2 preallocates its solver: dense matrices grow with the square of the row limit.
  int max_contacts = 500;
  int max_constraint_rows = 1500;
  double fingertip_radius_m = 0.01;
  double fingertip_friction = 1.0;
  double press_force_n = 5.0;              // the pusher's downward force on the target's top
  double hand_stiffness_n_per_m = 5000.0;  // position-servo gain of the fingertips and gripper
  double slide_speed_mps = 0.05;
  double approach_speed_mps = 0.05;
  double settle_speed_mps = 1e-3;  // boxes are settled when every one moves slower than this
  double settle_max_s = 4.0;
  double unstable_shift_m = 0.005;  // settling a scene may move boxes this much ...
  double unstable_tilt_deg = 5.0;   // ... and tilt them this much
  double collapse_tilt_deg = 15.0;
  double collapse_drop_m = 0.01;
  GripperConfig gripper;
  CameraConfig camera;
};

// `config` with MuJoCo's solver limits sized for `boxes` boxes settling with the hands parked.
// MuJoCo 2.2 zeroes solver memory that grows with the square of the row limit, so a world
// built only to check a small pile's stability is several times cheaper this way.
WorldConfig SizedForSettling(WorldConfig config, int boxes);

// Where and how the gripper closes on a box: jaw centre in the table plane, direction of the
// closing axis (rad), and the opening between the finger pads before closing (m).
struct GraspPose {
  core::Vec2 center = core::Vec2::Zero();
  double closing_yaw = 0.0;
  double opening_m = 0.0;
};

// Pose of one object after an action, as `simulate --json` prints it.
struct ObjectReport {
  core::Vec3 pos = core::Vec3::Zero();
  double yaw = 0.0;
  double tilt_deg = 0.0;
  bool lifted = false;  // taken out of the workspace by Remove or Grasp
};

struct ActionResult {
  bool ok = false;                   // the action was carried out as commanded
  bool rejected = false;             // refused before anything moved (no way to do it)
  std::string reason;                // why not, when !ok
  std::optional<std::string> fault;  // the simulation became invalid (the World is then unusable)
  bool collapse = false;             // a non-target box, not lifted, fell, tipped or left the table
  std::vector<int> collapsed;        // which ones (State indices)
  double moving_amount_m = 0.0;      // summed translation of non-target boxes not lifted
  std::vector<double> translation_m;  // per object (State order): centre displacement
  std::vector<ObjectReport> objects;  // per object (State order), after the action
  int lifted_object = -1;             // State index lifted out, or -1
  double sim_time_s = 0.0;            // simulated time the action took
};

struct SettleReport {
  bool settled = false;  // velocities fell below the threshold within the time limit
  bool stable = false;   // settled, and no box shifted or tilted beyond the thresholds
  double max_shift_m = 0.0;
  double max_tilt_deg = 0.0;
  int worst_object = -1;  // State index of the box that moved most
  std::optional<std::string> fault;
};

// What went wrong while settling, in one phrase, e.g. "unstable: \"b2\" moved 12.0 mm while
// settling (largest tilt 3.0 deg)"; empty when the pile is stable. `ids` in State order.
std::string DescribeInstability(const SettleReport& report, const std::vector<std::string>& ids);

// The robot cell: a MuJoCo simulation of the pile, two fingertips, a parallel gripper and an
// RGB-D camera. It is the planner's *world*; only its camera images may reach perception.
// Objects are indexed in State order (target first; see core::TargetFirstOrder).
class World {
 public:
  // Throws core::InputError when the scene cannot be turned into a valid MuJoCo model.
  explicit World(const core::Scene& scene, const WorldConfig& config = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  // Lets the pile come to rest under gravity and reports how much it moved from the scene's
  // poses. Call once before the first observation. With `stop_when_unstable`, stops as soon as
  // a box has moved or tilted beyond the instability thresholds (a quick stability check; the
  // pile is then left in motion).
  SettleReport Settle(bool stop_when_unstable = false);

  // Carries out an action and reports what happened. A Remove or Grasp uses the given pose,
  // or NominalGraspPose of the box when none is given.
  ActionResult Execute(const core::Action& action,
                       const std::optional<GraspPose>& grasp_pose = std::nullopt);
  // Slides object `slid_object` (the target unless told otherwise) as `slide` commands.
  ActionResult Slide(const core::Slide& slide, int slid_object = 0);
  // The same along any direction (rad from +x), e.g. the 12 directions of the datasets.
  ActionResult SlideAlong(double angle_rad, double distance_m, int support_object,
                          int slid_object = 0);
  ActionResult PickUp(int object, const std::optional<GraspPose>& grasp_pose, bool is_grasp);

  // Lets the world run with the hands parked; false on a simulation fault.
  bool Wait(double seconds);

  // The simulator's true state; for evaluation, datasets and tests, never for the planner.
  core::State TrueState() const;
  ObjectReport Report(int object) const;
  // A jaw pose across the box's narrower side that fits the gripper, from the true state.
  std::optional<GraspPose> NominalGraspPose(int object) const;

  // A camera frame, with noise drawn from `rng`; the hands are out of view.
  RgbdImage Render(core::Rng& rng) const;

  const std::vector<std::string>& ids() const;
  const WorldConfig& config() const;
  double sim_time_s() const;
  long steps() const;
  bool faulted() const;
  // The generated MJCF document, for inspection.
  const std::string& mjcf() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// How the hands would meet the pile for a slide, planned on a state (the world plans on its true
// state; the planner checks its own estimate with the same rules, so that it does not send a
// slide the world would refuse).
// The supporting fingertip's centre against the side face of box `k` whose outward normal is
// closest to `direction`, clear of every other box, and that face's normal; none when no such
// place is free.
std::optional<std::pair<core::Vec3, core::Vec2>> SupportContact(const core::State& state, int k,
                                                                const core::Vec2& direction,
                                                                const WorldConfig& config);
// The pusher's press point on box `s`'s uncovered top from which the fingertip can sweep
// `distance` along `direction` without running into a higher box or the supporter; none when
// there is none.
std::optional<core::Vec3> PressContact(const core::State& state, int s, const core::Vec2& direction,
                                       double distance, const std::optional<core::Vec3>& supporter,
                                       const WorldConfig& config);

// A jaw pose across the narrower side of `box` (else the wider) that fits the gripper: centred,
// opening the width plus the clearance on each side. None when neither side fits.
std::optional<GraspPose> NominalGraspPoseOf(const core::ObjectState& box,
                                            const GripperConfig& gripper);

// The MJCF document for boxes given in State order (target first).
std::string BuildMjcf(const std::vector<core::Box>& boxes, const core::Table& table,
                      const WorldConfig& config);

}  // namespace clutterpick::world
