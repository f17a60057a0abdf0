#include "clutterpick/perception/perception.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

namespace clutterpick::perception {

using core::OrientedRect;
using core::Vec2;
using core::Vec3;

OutlineExtents ExtentsAlong(const std::vector<EdgePoint>& outline, const Vec2& ax, const Vec2& ay) {
  OutlineExtents e;
  for (const EdgePoint& p : outline) {
    const double c[2] = {p.xy.dot(ax), p.xy.dot(ay)};
    for (int k = 0; k < 2; ++k) {
      e.lo[k] = std::min(e.lo[k], c[k]);
      e.hi[k] = std::max(e.hi[k], c[k]);
    }
  }
  return e;
}

namespace {

// Above the table's noise band: the level of the image's free test for the thinnest boxes
// (EvaluateGraspabilityOnImage).
constexpr double kTableClearanceMarginM = 0.001;

constexpr double kPi = std::numbers::pi;

// The box's orientation from the true edges of its outline: the angle at which most of them lie
// on the four sides of the outline's bounding rectangle, refined by a least-squares fit of a
// rectangle's two normals to the points on its sides.
double FitOrientation(const RegionBox& box, double band_m) {
  // Points within `band_m` of a side are assigned to it (for the refinement); the sweep's score
  // is a soft count, so that a small region does not tie at every angle.
  auto side_points = [&](double theta, std::vector<int>* side) {
    const Vec2 ax(std::cos(theta), std::sin(theta));
    const Vec2 ay(-ax.y(), ax.x());
    const OutlineExtents e = ExtentsAlong(box.outline, ax, ay);
    const double sigma = band_m / 3.0;
    double score = 0.0;
    if (side) side->assign(box.outline.size(), -1);
    for (size_t i = 0; i < box.outline.size(); ++i) {
      const EdgePoint& p = box.outline[i];
      if (p.occluded) continue;
      const double c[2] = {p.xy.dot(ax), p.xy.dot(ay)};
      double nearest = 1e9;
      int which = -1;
      for (int k = 0; k < 2; ++k) {
        for (int end = 0; end < 2; ++end) {
          const double d = std::abs(c[k] - (end ? e.hi[k] : e.lo[k]));
          if (d < nearest) {
            nearest = d;
            which = 2 * k + end;
          }
        }
      }
      score += std::exp(-0.5 * (nearest / sigma) * (nearest / sigma));
      if (side) (*side)[i] = nearest < band_m ? which : -1;
    }
    return score;
  };
  double best_theta = 0.0;
  double best_score = -1.0;
  for (int step = 0; step < 180; ++step) {
    const double theta = step * 0.5 * kPi / 180.0;
    const double score = side_points(theta, nullptr);
    if (score > best_score) {
      best_score = score;
      best_theta = theta;
    }
  }
  double theta = best_theta;
  std::vector<int> side;
  for (int round = 0; round < 3; ++round) {
    side_points(theta, &side);
    // Minimise sum over x-sides of (n . p - c)^2 plus over y-sides of (n_perp . p - c)^2: the
    // smallest eigenvector of (scatter of the x-sides - scatter of the y-sides).
    Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
    for (int s = 0; s < 4; ++s) {
      Vec2 mean = Vec2::Zero();
      int count = 0;
      for (size_t i = 0; i < side.size(); ++i) {
        if (side[i] == s) {
          mean += box.outline[i].xy;
          ++count;
        }
      }
      if (count < 2) continue;
      mean /= count;
      Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
      for (size_t i = 0; i < side.size(); ++i) {
        if (side[i] == s) {
          const Vec2 d = box.outline[i].xy - mean;
          scatter += d * d.transpose();
        }
      }
      // Sides 0, 1 are perpendicular to the x axis (normal ax); sides 2, 3 to the y axis.
      m += (s < 2 ? 1.0 : -1.0) * scatter;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(m);
    const Vec2 normal = solver.eigenvectors().col(0);
    double refined = std::atan2(normal.y(), normal.x());
    // Keep the axis labelling of the sweep: the refined x axis is the one closest to theta.
    refined = theta + std::remainder(refined - theta, 0.5 * kPi);
    if (std::abs(refined - theta) > 1.0 * kPi / 180.0) break;  // a bad fit; keep the sweep
    theta = refined;
  }
  return theta;
}

RegionBox FitRegionBox(const DepthView& view, const Segmentation& segmentation, int index,
                       const PerceptionConfig& config) {
  const Region& region = segmentation.regions[index];
  RegionBox box;
  box.region = index;
  const int width = view.width();
  const int height = view.height();
  box.pixel_pitch_m = (view.intrinsics().camera_height_m - region.top_z) / view.intrinsics().fx;
  box.points.reserve(region.pixels.size());
  for (int pixel : region.pixels) {
    const int u = pixel % width;
    const int v = pixel / width;
    box.points.push_back(view.RayOnPlane(u + 0.5, v + 0.5, region.plane).head<2>());
    const int neighbours[4][2] = {{u - 1, v}, {u + 1, v}, {u, v - 1}, {u, v + 1}};
    for (const auto& [nu, nv] : neighbours) {
      const bool inside = nu >= 0 && nv >= 0 && nu < width && nv < height;
      const int next = inside ? nv * width + nu : -1;
      if (inside && segmentation.labels[next] == index) continue;
      EdgePoint point;
      point.xy =
          view.RayOnPlane(0.5 * (u + nu) + 0.5, 0.5 * (v + nv) + 0.5, region.plane).head<2>();
      if (!inside) {
        point.occluded = true;  // the image ends here: nothing is known beyond
      } else if (view.Valid(next)) {
        const double top = region.HeightAt(point.xy);
        point.occluded = view.Point(next).z() > top + view.Tolerance(view.Depth(next));
      }
      if (!point.occluded) ++box.true_edge_points;
      box.outline.push_back(point);
    }
  }

  double theta;
  box.yaw_from_edges = box.true_edge_points >= config.min_true_edge_points;
  if (box.yaw_from_edges) {
    theta = FitOrientation(box, 1.5 * box.pixel_pitch_m);
  } else {
    std::vector<cv::Point2f> cv_points;
    for (const EdgePoint& p : box.outline) {
      cv_points.emplace_back(static_cast<float>(p.xy.x()), static_cast<float>(p.xy.y()));
    }
    theta = cv::minAreaRect(cv_points).angle * kPi / 180.0;
  }
  const Vec2 ax(std::cos(theta), std::sin(theta));
  const Vec2 ay(-ax.y(), ax.x());
  OutlineExtents e = ExtentsAlong(box.outline, ax, ay);
  // A side made of true edges is placed at the mean of its points: outline points straddle the
  // real edge, while the extreme one lies up to half a pixel beyond it.
  const double band = 1.5 * box.pixel_pitch_m;
  for (int k = 0; k < 2; ++k) {
    for (int end = 0; end < 2; ++end) {
      double sum = 0.0;
      int count = 0;
      for (const EdgePoint& p : box.outline) {
        if (p.occluded) continue;
        const double c = p.xy.dot(k == 0 ? ax : ay);
        if (std::abs(c - (end ? e.hi[k] : e.lo[k])) < band) {
          sum += c;
          ++count;
        }
      }
      if (count >= 3) (end ? e.hi[k] : e.lo[k]) = sum / count;
    }
  }
  const Vec2 local_center(0.5 * (e.lo[0] + e.hi[0]), 0.5 * (e.lo[1] + e.hi[1]));
  box.rect.center = local_center.x() * ax + local_center.y() * ay;
  box.rect.yaw = core::WrapHalfTurn(theta);
  box.rect.half_extent = Vec2(0.5 * (e.hi[0] - e.lo[0]), 0.5 * (e.hi[1] - e.lo[1]));
  // WrapHalfTurn turned the axes by a multiple of pi: the extents along them are unchanged.
  return box;
}

bool FitsInside(const Vec2& visible_size, const Vec3& known_size, double tolerance_m) {
  const double v_big = std::max(visible_size.x(), visible_size.y());
  const double v_small = std::min(visible_size.x(), visible_size.y());
  const double k_big = std::max(known_size.x(), known_size.y());
  const double k_small = std::min(known_size.x(), known_size.y());
  return v_big <= k_big + tolerance_m && v_small <= k_small + tolerance_m;
}

}  // namespace

Perception Perceive(const DepthView& view, const Vec3& target_size, const cell::CellConfig& cell,
                    const PerceptionConfig& config) {
  Perception result;
  result.target_size = target_size;
  result.target_color = config.target_color;
  result.segmentation = Segment(view, config.segmentation);
  const int count = static_cast<int>(result.segmentation.regions.size());
  for (int r = 0; r < count; ++r) {
    result.boxes.push_back(FitRegionBox(view, result.segmentation, r, config));
    const Region& region = result.segmentation.regions[r];
    const RegionBox& fitted = result.boxes.back();
    core::ObservedBox observed;
    observed.center = fitted.rect.center;
    observed.yaw = fitted.rect.yaw;
    observed.size = 2.0 * fitted.rect.half_extent;
    observed.top_z = region.HeightAt(fitted.rect.center);
    observed.visible_area_m2 = region.area_m2;
    observed.color = region.color;
    observed.grid = config.grid.Cell(observed.center);
    observed.yaw_bin = config.grid.YawBin(observed.yaw);
    result.observation.boxes.push_back(observed);
  }

  // The target: its printed colour, a visible part that fits in its known size, and a top at
  // least its own height above the table. The largest such region wins.
  int target = -1;
  for (int r = 0; r < count; ++r) {
    const core::ObservedBox& b = result.observation.boxes[r];
    if (core::ColorDistance(b.color, config.target_color) > config.target_color_tolerance) continue;
    if (!FitsInside(b.size, target_size, config.target_size_tolerance_m)) continue;
    if (b.top_z < target_size.z() - config.target_size_tolerance_m) continue;
    if (target < 0 || b.visible_area_m2 > result.observation.boxes[target].visible_area_m2) {
      target = r;
    }
  }
  result.observation.target = target;
  if (target >= 0) {
    result.observation.boxes[target].is_target = true;
    result.target_top_z = result.observation.boxes[target].top_z;
  } else {
    result.target_top_z = target_size.z();
  }

  result.target_poses = TargetPoseHypotheses(view, result, config.hypotheses);
  for (int r = 0; r < count; ++r) {
    RegionBox& box = result.boxes[r];
    if (r == target) {
      box.extents = result.target_poses;
      box.largest_extent = box.extents.empty() ? box.rect : box.extents.front();
    } else {
      box.extents = ExtentHypotheses(view, result, r, config.hypotheses, &box.largest_extent);
    }
  }
  if (target >= 0 && !result.target_poses.empty()) {
    result.observation.target_occlusion =
        OrthographicOcclusion(view, result, result.target_poses.front(),
                              result.segmentation.regions[target].plane, config.hypotheses);
    GraspabilityEvaluator evaluator(cell, config.graspability);
    const GraspEvaluation grasp =
        EvaluateGraspabilityOnImage(evaluator, view, result, target, config);
    result.observation.target_graspability = grasp.score;
    result.target_grasp = grasp.pose;
  }
  return result;
}

GraspEvaluation EvaluateGraspabilityOnImage(GraspabilityEvaluator& evaluator, const DepthView& view,
                                            const Perception& perception, int box,
                                            const PerceptionConfig& config) {
  const Region& region = perception.segmentation.regions[box];
  const RegionBox& fitted = perception.boxes[box];
  const double top = region.top_z;
  // The object's thickness is unknown; its top height above the table bounds it.
  const double pad_level = top - cell::PadDepth(evaluator.gripper(), std::max(0.0, top));
  // Freedom is asked no lower than where the table itself reads as free beyond its noise: a
  // point counts as free only when the measured surface lies a tolerance below it, so a level
  // a few millimetres above the table (a thin box's pads) would see the table's noise as
  // scattered obstacles under every finger. Nothing is missed by asking higher: a box top below
  // the raised level but above the pads' would be under 1 + 3 sigma mm high, and no box is.
  const double table_depth = view.intrinsics().camera_height_m;
  const double table_clear =
      view.Tolerance(table_depth) + 3.0 * view.Sigma(table_depth) + kTableClearanceMarginM;
  const double level = std::max(pad_level, table_clear);
  struct Context {
    const DepthView* view;
    const Perception* perception;
    const Region* region;
    int box;
    double level;
  } context{&view, &perception, &region, box, level};
  auto classify = [c = &context](const Vec2& xy) -> uint8_t {
    uint8_t bits = 0;
    const Look on_top = c->view->LookAt(Vec3(xy.x(), xy.y(), c->region->HeightAt(xy)));
    if (on_top.seen == Seen::kSurface &&
        c->perception->segmentation.labels[on_top.pixel] == c->box) {
      bits |= kCellObject;
    }
    // Free down to the insertion level only where the camera sees through to it; what it
    // cannot see (behind a tall box) counts as an obstacle, unless the camera sees the box
    // itself there: inside its top, the evaluator tests the fingers against the fitted top
    // exactly; beyond it, the band its top hides from the camera holds nothing, for a box's
    // sides are vertical and a neighbour reaching into the band shows beside it. Counted as an
    // obstacle, that band (2 to 3 mm at the insertion level of a 5 cm box) made a box that only
    // just fits the open gripper ungraspable on every image (docs/decisions.md).
    const Look at_level = c->view->LookAt(Vec3(xy.x(), xy.y(), c->level));
    if (at_level.seen != Seen::kFree &&
        (at_level.pixel < 0 || c->perception->segmentation.labels[at_level.pixel] != c->box)) {
      bits |= kCellCollision;
    }
    return bits;
  };
  // The box's own top, which the fingers must close outside: the visible rectangle, half a
  // pixel larger a side (its outline lies between pixels, so it may be that much short); for
  // the target, its known size on the fitted pose. A rectangle a pixel short let a 10 cm
  // opening "fit" a 10 cm target (Scene B, 9), and the fingers came down on its edges.
  core::OrientedRect own_top = fitted.rect;
  own_top.half_extent += Vec2::Constant(0.5 * fitted.pixel_pitch_m);
  if (box == perception.observation.target) {
    const Vec2 size = perception.target_size.head<2>();
    const Vec2 seen = 2.0 * fitted.rect.half_extent;
    const bool swapped = (seen - size).cwiseAbs().sum() > (seen - size.reverse()).cwiseAbs().sum();
    own_top.half_extent = own_top.half_extent.cwiseMax(0.5 * (swapped ? size.reverse() : size));
  }
  GraspEvaluation result = evaluator.Evaluate(
      classify, own_top, fitted.rect.center, fitted.rect.half_extent.norm(),
      evaluator.config().image_cell_m,
      fitted.yaw_from_edges ? std::optional<double>(fitted.rect.yaw) : std::nullopt);
  if (box == perception.observation.target) {
    result.occlusion = perception.observation.target_occlusion;
  } else {
    result.occlusion =
        OrthographicOcclusion(view, perception, fitted.rect, region.plane, config.hypotheses);
  }
  result.graspable = evaluator.rule().Graspable(result.score, result.occlusion);
  return result;
}

}  // namespace clutterpick::perception
