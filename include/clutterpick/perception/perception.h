#pragma once

#include <optional>
#include <vector>

#include "clutterpick/cell/camera.h"
#include "clutterpick/core/observation.h"
#include "clutterpick/core/rectangle.h"
#include "clutterpick/perception/depth_view.h"
#include "clutterpick/perception/graspability.h"
#include "clutterpick/perception/segmentation.h"

namespace clutterpick::perception {

// How the prior belief's hypotheses are searched (docs/perception.md, paper section III-B).
struct HypothesisConfig {
  double step_m = 0.01;                // hidden extents grow in these steps
  double sample_m = 0.003;             // spacing of the points tested against the image
  double inner_margin_m = 0.003;       // edge points closer than this to a boundary are not tested
  double max_row_contradiction = 0.2;  // of one row of points along a growing edge
  double max_contradiction = 0.03;     // of the points of a whole target pose
  double max_edge_m = 0.40;            // no box is larger (the scene format's limit)
  // Nor smaller than this (the smallest product the cell handles; the scene format allows
  // 0.01): a sliver seen beside a box over it is the edge of a box reaching under that one,
  // not a strip 1 cm wide standing free. A box seen whole and smaller is kept as seen.
  double min_edge_m = 0.03;
  int max_per_object = 256;
  double hidden_target_yaw_step_deg = 15.0;  // yaws tried for a target nobody can see
  // A visible target with fewer true-edge points than this has its yaw searched around the
  // measured one (+-4.5 degrees); when no edge fixed its yaw at all, over every yaw.
  int uncertain_yaw_true_edges = 150;
};

struct PerceptionConfig {
  double surface_tolerance_m = 0.003;
  SegmentationConfig segmentation;
  core::ObservationGrid grid;
  // The target is a known product: its printed colour and its size.
  core::Rgb target_color = cell::kTargetColor;
  int target_color_tolerance = 40;
  double target_size_tolerance_m = 0.01;
  int min_true_edge_points = 12;  // fewer visible true edges: take the region's own orientation
  HypothesisConfig hypotheses;
  GraspabilityConfig graspability;  // the search's parameters on the image
};

// A point on a region's outline, half-way between a region pixel and a neighbour outside it.
struct EdgePoint {
  core::Vec2 xy = core::Vec2::Zero();
  bool occluded = false;  // the neighbour is higher: this is where something hides the top
};

// Smallest and largest coordinate of outline points along two axes (unit vectors).
struct OutlineExtents {
  double lo[2] = {1e9, 1e9};
  double hi[2] = {-1e9, -1e9};
};
OutlineExtents ExtentsAlong(const std::vector<EdgePoint>& outline, const core::Vec2& ax,
                            const core::Vec2& ay);

// A visible top with its oriented bounding box.
struct RegionBox {
  int region = -1;
  core::OrientedRect rect;         // visible part, in the box's own orientation
  std::vector<core::Vec2> points;  // every pixel's ray on the top plane
  std::vector<EdgePoint> outline;
  int true_edge_points = 0;     // outline points that are the box's own edge
  bool yaw_from_edges = false;  // enough true edges fixed the orientation
  double pixel_pitch_m = 0.0;   // size of a pixel on the top
  // What the hidden part may be (ExtentHypotheses; for the target, its poses), and the largest
  // footprint the image allows, every side grown as far as it stays hidden.
  std::vector<core::OrientedRect> extents;
  core::OrientedRect largest_extent;
};

// Everything one frame yields.
struct Perception {
  Segmentation segmentation;
  std::vector<RegionBox> boxes;  // one per region, in the order of observation.boxes
  core::Observation observation;
  core::Vec3 target_size = core::Vec3::Zero();
  core::Rgb target_color{0, 0, 0};
  double target_top_z = 0.0;  // measured top of the target (or its size when hidden)
  // Footprints the known target may have, consistent with the image (the prior's hypotheses).
  std::vector<core::OrientedRect> target_poses;
  std::optional<cell::GraspPose> target_grasp;  // best grasp on the target, if any
};

// Segments the frame, fits boxes, recognises the target (by colour and known size), estimates
// its occlusion ratio and graspability for `cell`'s gripper by its grasp rule. `target_size`
// is the target's [sx, sy, sz] (m).
Perception Perceive(const DepthView& view, const core::Vec3& target_size,
                    const cell::CellConfig& cell, const PerceptionConfig& config = {});

// Graspability of observed box `box` on the image itself (docs/perception.md), with the
// occlusion rule (for the target, its estimated occlusion; for others the hidden part of their
// visible bounding box).
GraspEvaluation EvaluateGraspabilityOnImage(GraspabilityEvaluator& evaluator, const DepthView& view,
                                            const Perception& perception, int box,
                                            const PerceptionConfig& config = {});

// --- Hypotheses (used by the prior belief; public for tests) ---------------------------------

// Footprints a partly hidden box may have: its visible rectangle grown side by side in
// `step_m` steps while the grown part stays hidden under higher regions (plus each side's
// farthest hidden extent). A fully visible box has one hypothesis, its visible rectangle.
std::vector<core::OrientedRect> ExtentHypotheses(const DepthView& view,
                                                 const Perception& perception, int box,
                                                 const HypothesisConfig& config,
                                                 core::OrientedRect* largest = nullptr);

// Footprints of the known-size target consistent with the image: they contain its visible part
// and hide the rest under higher regions. With no target visible, poses on the table fully
// hidden under higher regions. Most central first.
std::vector<core::OrientedRect> TargetPoseHypotheses(const DepthView& view,
                                                     const Perception& perception,
                                                     const HypothesisConfig& config);

// Orthographic occlusion of a footprint at `plane` (the quantity core::OcclusionRatio computes
// on a state): the fraction of it that some higher surface lies over, judged by looking at
// each point's column at the heights of the higher regions; where a region's height is hidden,
// by the share of its extent hypotheses that reach over the point. Needs the boxes' extents.
double OrthographicOcclusion(const DepthView& view, const Perception& perception,
                             const core::OrientedRect& footprint, const core::Vec3& plane,
                             const HypothesisConfig& config);

}  // namespace clutterpick::perception
