#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "clutterpick/cell/cell.h"
#include "clutterpick/core/geometry.h"
#include "clutterpick/core/state.h"

namespace clutterpick::perception {

// Fast graspability evaluation after Domae et al. (ICRA 2014), docs/perception.md. The
// parallel gripper is a contact mask (the band between the pads, which must hold the object) and
// two collision masks (the finger footprints, which must be free down to the insertion depth).
// Both are slid over binarised maps for every orientation and opening; the binary "graspable
// here" map is blurred so that a grasp surrounded by graspable positions (robust to position
// error) scores near 1 and an isolated lucky fit scores low.
struct GraspabilityConfig {
  cell::GripperConfig gripper;
  cell::GraspRule rule;          // graspable: score above its threshold, occlusion below its limit
  int orientations = 12;         // fixed closing directions over pi
  double opening_step_m = 0.02;  // openings step, up to the gripper's maximum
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
  // AVX2 kernels where the CPU has them; false: one cell at a time, the same results bit for
  // bit (the tests compare the two).
  bool avx2 = true;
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
  explicit GraspabilityEvaluator(const GraspabilityConfig& config = {});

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

  const GraspabilityConfig& config() const { return config_; }

 private:
  // Whether the hand-written AVX2 paths run: configured so and the CPU has AVX2.
  bool UseAvx2() const;
  // The maps' geometry: an axis-aligned base map of (2 half_base + 1)^2 cells around `center`,
  // resampled per orientation into a rotated map of (2 half_rotated + 1)^2 cells.
  struct Layout {
    core::Vec2 center = core::Vec2::Zero();
    double cell_m = 0.0;
    int half_base = 0;
    int half_rotated = 0;
    // Every cell of the object lies within this many columns of the centre (a state's boxes
    // are exact rectangles; an image's segmentation is bounded only by the map).
    int object_reach = 0;
    int n_base() const { return 2 * half_base + 1; }
    int n() const { return 2 * half_rotated + 1; }
  };
  Layout MakeLayout(const core::Vec2& center, double radius_m, double cell_m) const;
  // How far the search reaches, in cells of `cell_m`: the blur's half-width, the window of
  // gripper centres around the map's centre (with the blur), half a finger's width (with its
  // margin), and so the band of rows above and below the centre row that the masks read.
  struct Reach {
    int blur_half = 0;
    int center_reach = 0;
    int finger_pad_half = 0;
    int band() const { return center_reach + finger_pad_half; }
  };
  Reach ReachCells(double cell_m) const;
  // How many columns either side of the rotated map's centre the search reads.
  int ColumnHalf(const Layout& layout) const;
  // Slides the masks over base_ at every orientation (around the object's own axes first, when
  // given, then the fixed fan) and opening; returns as soon as a score exceeds `stop_above`.
  GraspEvaluation Search(const Layout& layout, const core::OrientedRect& own_top, double stop_above,
                         std::optional<double> object_yaw);

  // Which base cell each rotated cell of the band samples at closing direction `yaw` (-1:
  // outside the base map), kept for the directions asked most: the fixed fan's are the same for
  // every state of a box.
  struct SampleTableEntry {
    double yaw = 0.0;
    double cell_m = 0.0;
    int half_base = 0, half_rotated = 0, row_lo = 0, row_hi = 0, col_lo = 0, col_hi = 0;
    long uses = 0;
    std::vector<int32_t> index;  // [row - row_lo][col - col_lo]
  };
  const int32_t* SampleTable(const Layout& layout, double yaw, int row_lo, int row_hi, int col_lo,
                             int col_hi);

  GraspabilityConfig config_;
  std::vector<SampleTableEntry> sample_tables_;
  long sample_table_misses_ = 0;
  std::vector<float> height_;       // height map of a state's boxes
  std::vector<int> top_box_;        // which box is highest in each cell
  std::vector<int> order_;          // boxes, lowest first
  std::vector<double> yaws_;        // the closing directions searched
  std::vector<double> slants_deg_;  // each one's angle from the nearest of the object's sides
  std::vector<uint8_t> base_;       // axis-aligned map around the object
  std::vector<uint8_t> rotated_;    // the same map in the gripper's frame
  std::vector<int> object_sum_;     // integral images of the rotated map
  std::vector<int> collision_sum_;
  std::vector<int> band_object_;  // per row of centres: the rows the masks span, summed
  std::vector<int> band_collision_;
  std::vector<double> own_lo_;  // per row of jaw centres: the object's span between the pads
  std::vector<double> own_hi_;
  std::vector<uint8_t> own_in_band_;  // ... when it reaches between them at all
  std::vector<float> graspable_;      // binary graspable map of one opening
  std::vector<uint8_t> pass_;         // a row of centres' mask tests, eight at a time
  std::vector<uint8_t> row_any_;      // rows of graspable_ with a graspable centre
  std::vector<float> row_blurred_;
  std::vector<float> blurred_;
  std::vector<float> kernel_;
};

}  // namespace clutterpick::perception
