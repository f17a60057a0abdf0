#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/state.h"

namespace clutterpick::perception {

// Fast graspability evaluation after Domae et al. (ICRA 2014), docs/perception.md. The
// parallel gripper is a contact mask (the band between the pads, which must hold the object) and
// two collision masks (the finger footprints, which must be free down to the insertion depth).
// Both are slid over binarised maps for every orientation and opening; the binary "graspable
// here" map is blurred so that a grasp surrounded by graspable positions (robust to position
// error) scores near 1 and an isolated lucky fit scores low. These are the search's own
// parameters; the gripper and the grasp rule are the cell's (GraspabilityEvaluator).
struct GraspabilityConfig {
  int orientations = 12;               // fixed closing directions over pi
  double opening_step_m = 0.02;        // openings step, up to the gripper's maximum
  double finger_margin_m = 0.003;      // the finger footprints are grown by this much
  double min_contact_m = 0.01;         // the object fills the pads' width over at least this
  double blur_sigma_m = 0.004;         // Gaussian blur of the graspable map (position error)
  double max_center_offset_m = 0.015;  // the jaw's centre from the centre of the object's top
  // When the object's orientation is known, the jaw's directions start across its own sides,
  // and slanted from them by up to max_slant_deg in slant_step_deg steps, before the fixed
  // fan; every degree of slant costs a grasp 0.01 of its rank (not its score): a jaw at a steep
  // slant meets a box at two corners and turns it as it closes (docs/decisions.md).
  double max_slant_deg = 10.0;
  double slant_step_deg = 5.0;
  double image_cell_m = 0.002;  // map resolution on a camera image (about one pixel)
  double state_cell_m = 0.004;  // on a predicted state (the planner's hot loop)
};

struct GraspEvaluation {
  double score = 0.0;                   // in [0, 1]
  std::optional<cell::GraspPose> pose;  // the best grasp, when the score is positive
  double occlusion = 0.0;
  bool graspable = false;  // by the grasp rule
};

// Cell classes of the binarised maps.
inline constexpr uint8_t kCellObject = 1;  // the object's own visible top
// Something else above the insertion level. The object's own body is not a cell class: the
// fingers are tested against its top rectangle exactly (see Evaluate), without the margin kept
// from a neighbour's edge, which the image places to a pixel or two, while the jaw is centred on
// the object's own fitted pose; and a box that only just fits the open gripper (1 to 2 mm a
// side) could never be grasped if its own edges were grown by 3 mm or rounded to a cell.
inline constexpr uint8_t kCellCollision = 2;

// The evaluation itself, on maps filled by a caller-supplied classifier of table-plane points.
// An evaluator owns its buffers so that repeated calls (thousands per planning decision) do not
// allocate once they have grown to size.
class GraspabilityEvaluator {
 public:
  // The search for `cell`'s gripper, judged by `cell`'s grasp rule, with `search`'s parameters.
  // The evaluator keeps its own copy of the two (a few numbers), so that it may outlive `cell`
  // and be copied and moved with the workspace that holds it.
  explicit GraspabilityEvaluator(const cell::CellConfig& cell,
                                 const GraspabilityConfig& search = {});
  ~GraspabilityEvaluator();
  GraspabilityEvaluator(const GraspabilityEvaluator& other);
  GraspabilityEvaluator& operator=(const GraspabilityEvaluator& other);
  GraspabilityEvaluator(GraspabilityEvaluator&&) noexcept;
  GraspabilityEvaluator& operator=(GraspabilityEvaluator&&) noexcept;

  // `classify(xy)` returns kCellObject and/or kCellCollision bits for a table-plane point.
  // `own_top` is the object's top (the fingers close outside it); `center` is the centre of
  // the object's top and `radius_m` bounds it; `cell_m` is the map
  // resolution. `object_yaw`, when known, adds the jaw orientations across the object's own
  // sides (and slightly slanted from them) before the fixed fan, and grasps are ranked by how
  // square they are: a box that only just fits the open gripper fits it only square.
  GraspEvaluation Evaluate(const std::function<uint8_t(const core::Vec2&)>& classify,
                           const core::OrientedRect& own_top, const core::Vec2& center,
                           double radius_m, double cell_m,
                           std::optional<double> object_yaw = std::nullopt);

  // The same test on a state (a predicted state inside the planner): a height map of the boxes
  // rasterised directly around `object`, never a rendered image. Includes the occlusion rule.
  // With `decide_only` it answers just "graspable?" as fast as it can: the occlusion rule
  // first, and the search stops at the first grasp above the threshold (score and pose are
  // then that grasp's, not the best one's).
  // `occlusion`, when given, is core::OcclusionRatio(state, object), already known to the caller.
  GraspEvaluation EvaluateOnState(const core::State& state, int object, bool decide_only = false,
                                  std::optional<double> occlusion = std::nullopt);

  const cell::GripperConfig& gripper() const { return gripper_; }
  const cell::GraspRule& rule() const { return rule_; }
  const GraspabilityConfig& config() const { return config_; }

 private:
  // The search's maps and tables (graspability.cc): scratch, grown by the first evaluations and
  // reused; a copied evaluator starts with its own.
  struct Buffers;

  cell::GripperConfig gripper_;
  cell::GraspRule rule_;  // graspable: score above its threshold, occlusion below its limit
  GraspabilityConfig config_;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace clutterpick::perception
