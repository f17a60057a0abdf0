#include "clutterpick/perception/graspability.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grasp_maps.h"
#include "grasp_masks.h"
#include "grasp_rotation.h"
#include "grasp_score.h"

namespace clutterpick::perception {

using core::Vec2;
using namespace grasp;

namespace {

// Scores closer than this are a tie.
constexpr double kScoreTie = 0.02;
// What a degree of slant from square costs a grasp's rank (not its score): 0.1 at 10 degrees.
constexpr double kSlantCostPerDeg = 0.01;
// Closing directions closer than this are one (half a degree).
constexpr double kSameDirectionRad = 0.5 * std::numbers::pi / 180.0;

// The search's buffers, one set per evaluator.
struct Workspace {
  StateMap state_map;         // a state's boxes painted around the object
  std::vector<uint8_t> base;  // the axis-aligned map of cell classes around the object
  SampleTables tables;
  RotatedMap rotated;
  ScoreMaps score;
  std::vector<double> yaws;        // the closing directions searched
  std::vector<double> slants_deg;  // each one's angle from the nearest of the object's sides
};

// Closing directions over [0, pi): across the object's own sides and slightly slanted from
// them, square first (a decision can stop there); then the fixed fan, without a direction
// already there. Each direction's slant is its angle from the nearest of the object's sides
// (none without an orientation).
void ClosingDirections(const GraspabilityConfig& config, std::optional<double> object_yaw,
                       std::vector<double>* yaws, std::vector<double>* slants_deg) {
  yaws->clear();
  slants_deg->clear();
  const double degree = std::numbers::pi / 180.0;
  auto add = [&](double yaw) {
    yaw = std::fmod(yaw, std::numbers::pi);
    if (yaw < 0.0) yaw += std::numbers::pi;
    for (const double y : *yaws) {
      const double apart = std::abs(y - yaw);
      if (std::min(apart, std::numbers::pi - apart) < kSameDirectionRad) return;
    }
    yaws->push_back(yaw);
    slants_deg->push_back(
        object_yaw ? std::abs(std::remainder(yaw - *object_yaw, 0.5 * std::numbers::pi)) / degree
                   : 0.0);
  };
  if (object_yaw && config.slant_step_deg > 0.0) {
    const int slants = static_cast<int>(config.max_slant_deg / config.slant_step_deg + 1e-9);
    for (int k = 0; k <= slants; ++k) {
      for (const double sign : {1.0, -1.0}) {
        for (const double side : {0.0, 0.5 * std::numbers::pi}) {
          add(*object_yaw + side + sign * k * config.slant_step_deg * degree);
        }
      }
    }
  }
  for (int k = 0; k < config.orientations; ++k) add(std::numbers::pi * k / config.orientations);
}

// The best grasp so far and its rank: its score less a cost of slant, so that a slanted grasp
// wins only where the square one is blocked or far less robust.
struct Ranked {
  GraspEvaluation best;
  double rank = -1.0;

  // Whether a grasp of `rank` at `opening_m` takes the best's place. Among nearly equal ranks,
  // the smaller opening wins (the gripper then closes across the box's narrower side and sweeps
  // less of the clutter).
  bool Beaten(double new_rank, double opening_m) const {
    if (new_rank > rank + kScoreTie) return true;
    if (!best.pose || new_rank <= rank - kScoreTie) return false;
    const double best_opening = best.pose->opening_m;
    return opening_m < best_opening - 1e-9 ||
           (opening_m < best_opening + 1e-9 && new_rank > rank + 1e-9);
  }
};

// What the search of one closing direction found.
enum class DirectionOutcome { kSearched, kNoTop, kStop };

// `gripper`'s masks slid over the map turned to closing direction `yaw`, at every opening;
// updates `ranked` and stops once a score exceeds `stop_above`.
DirectionOutcome SearchDirection(const cell::GripperConfig& gripper,
                                 const GraspabilityConfig& config, const Layout& layout,
                                 const core::OrientedRect& own_top, double yaw, double slant_deg,
                                 double stop_above, Workspace& w, Ranked* ranked) {
  const double cell_m = layout.cell_m;
  const Reach reach = ReachCells(gripper, config, cell_m);
  const MaskCells masks = MakeMaskCells(gripper, config, cell_m);
  // Only the band of rows the masks can reach from the window of centres is filled and read,
  // and of it only the columns within ColumnHalf.
  const int n = layout.n(), half = layout.half_rotated,
            col_half = ColumnHalf(gripper, config, layout);
  const Band band{std::max(0, half - reach.band()), std::min(n - 1, half + reach.band()),
                  std::max(0, half - col_half), std::min(n - 1, half + col_half)};
  const Vec2 ax(std::cos(yaw), std::sin(yaw));
  const Vec2 ay(-ax.y(), ax.x());
  const CellBounds object =
      RotateBand(w.base, w.tables.Get(layout, yaw, band), n, band, &w.rotated);
  if (object.i_hi < 0) return DirectionOutcome::kNoTop;
  // Steeper than the slants searched around the box's own sides (a direction of the fixed
  // fan), the jaw meets the box at two corners and turns it as it closes; the fingers must
  // then clear the whole box, not only its span between the pads (Scene B, 9: a jaw 34
  // degrees off a 10 x 14 cm target fitted between the pads, turned it into a neighbour 1 cm
  // away, and the grasp failed).
  OwnTopSpans(own_top, layout, ax, ay, gripper.pad_width_m, slant_deg > config.max_slant_deg + 1e-9,
              band, &w.rotated);
  const Window window = MakeWindow(config, layout, reach, object);
  if (window.empty()) return DirectionOutcome::kSearched;
  SumMasks(n, band, window, masks, &w.rotated);

  for (double opening = config.opening_step_m; opening <= gripper.max_opening_m + 1e-9;
       opening += config.opening_step_m) {
    if (!MarkGraspable(w.rotated, layout, window, masks,
                       MakeOpeningCells(gripper, config, opening, cell_m), &w.score.graspable,
                       &w.score.row_any)) {
      continue;
    }
    BlurScored(window, reach.blur_half, &w.score);
    const Centre centre = BestCentre(w.score, window, layout, config.max_center_offset_m);
    const double rank = centre.score - kSlantCostPerDeg * slant_deg;
    if (centre.cell < 0 || !ranked->Beaten(rank, opening)) continue;
    ranked->best.score = centre.score;
    ranked->rank = rank;
    const int i = centre.cell % window.ww();
    const int j = centre.cell / window.ww();
    const Vec2 offset = cell_m * ((i + window.wi0 - half) * ax + (j + window.wj0 - half) * ay);
    ranked->best.pose = cell::GraspPose{layout.center + offset, yaw, opening};
    if (ranked->best.score > stop_above) return DirectionOutcome::kStop;
  }
  return DirectionOutcome::kSearched;
}

// Slides `gripper`'s masks over w.base at every closing direction (around the object's own axes
// first, when given, then the fixed fan) and opening; returns as soon as a score exceeds
// `stop_above`.
GraspEvaluation Search(const cell::GripperConfig& gripper, const GraspabilityConfig& config,
                       const Layout& layout, const core::OrientedRect& own_top, double stop_above,
                       std::optional<double> object_yaw, Workspace& w) {
  MakeKernel(ReachCells(gripper, config, layout.cell_m).blur_half, layout.cell_m,
             config.blur_sigma_m, &w.score.kernel);
  ClosingDirections(config, object_yaw, &w.yaws, &w.slants_deg);
  Ranked ranked;
  for (size_t d = 0; d < w.yaws.size(); ++d) {
    const DirectionOutcome outcome = SearchDirection(gripper, config, layout, own_top, w.yaws[d],
                                                     w.slants_deg[d], stop_above, w, &ranked);
    if (outcome != DirectionOutcome::kSearched) break;  // a grasp good enough, or no top at all
  }
  return ranked.best;
}

}  // namespace

struct GraspabilityEvaluator::Buffers : Workspace {};

GraspabilityEvaluator::GraspabilityEvaluator(const cell::CellConfig& cell,
                                             const GraspabilityConfig& search)
    : gripper_(cell.hands.gripper),
      rule_(cell.grasp),
      config_(search),
      buffers_(std::make_unique<Buffers>()) {}
GraspabilityEvaluator::~GraspabilityEvaluator() = default;
GraspabilityEvaluator::GraspabilityEvaluator(const GraspabilityEvaluator& other)
    : gripper_(other.gripper_),
      rule_(other.rule_),
      config_(other.config_),
      buffers_(std::make_unique<Buffers>()) {}
GraspabilityEvaluator& GraspabilityEvaluator::operator=(const GraspabilityEvaluator& other) {
  gripper_ = other.gripper_;
  rule_ = other.rule_;
  config_ = other.config_;
  return *this;
}
GraspabilityEvaluator::GraspabilityEvaluator(GraspabilityEvaluator&&) noexcept = default;
GraspabilityEvaluator& GraspabilityEvaluator::operator=(GraspabilityEvaluator&&) noexcept = default;

GraspEvaluation GraspabilityEvaluator::Evaluate(const std::function<uint8_t(const Vec2&)>& classify,
                                                const core::OrientedRect& own_top,
                                                const Vec2& center, double radius_m, double cell_m,
                                                std::optional<double> object_yaw) {
  const Layout layout = MakeLayout(gripper_, config_, center, radius_m, cell_m);
  ClassifyInto(classify, layout, &buffers_->base);
  return Search(gripper_, config_, layout, own_top, 2.0, object_yaw, *buffers_);
}

GraspEvaluation GraspabilityEvaluator::EvaluateOnState(const core::State& state, int object,
                                                       bool decide_only,
                                                       std::optional<double> occlusion) {
  const core::ObjectState& box = state.objects[object];
  if (!box.present) return {};
  GraspEvaluation result;
  result.occlusion = occlusion ? *occlusion : core::OcclusionRatio(state, object);
  // The occlusion rule is cheap and decides most states of a pile alone.
  if (decide_only && result.occlusion >= rule_.max_occlusion) return result;

  const core::OrientedRect footprint = box.Geometry().Footprint();
  const double radius_m = footprint.half_extent.norm();
  Layout layout = MakeLayout(gripper_, config_, footprint.center, radius_m, config_.state_cell_m);
  // A cell of the object has its centre in the footprint, and a rotated cell samples a base
  // cell within a cell of it.
  layout.object_reach = std::min(layout.half_rotated,
                                 static_cast<int>(std::ceil(radius_m / config_.state_cell_m)) + 2);
  // Only the square of base cells the search samples is painted: its band of rows and columns,
  // at any orientation, lies within hypot(columns, band) cells of the centre, and the rounding
  // adds one.
  const int painted = std::min(
      layout.half_base,
      static_cast<int>(std::ceil(std::hypot(ColumnHalf(gripper_, config_, layout),
                                            ReachCells(gripper_, config_, layout.cell_m).band()))) +
          1);
  const int lo_cell = layout.half_base - painted, hi_cell = layout.half_base + painted;
  PaintBoxes(state, layout, lo_cell, hi_cell, &buffers_->state_map);
  // Pads reach the insertion depth below the top, less for a thin box (as the world's gripper).
  const double level = box.Top() - cell::PadDepth(gripper_, box.size.z());
  Binarise(buffers_->state_map, layout, object, level, lo_cell, hi_cell, &buffers_->base);

  const GraspEvaluation found =
      Search(gripper_, config_, layout, footprint, decide_only ? rule_.threshold + kScoreTie : 2.0,
             box.yaw, *buffers_);
  result.score = found.score;
  result.pose = found.pose;
  result.graspable = rule_.Graspable(result.score, result.occlusion);
  return result;
}

}  // namespace clutterpick::perception
