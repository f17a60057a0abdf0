#include "clutterpick/core/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "clutterpick/core/rng.h"

namespace clutterpick::core {
namespace {

constexpr double kPi = std::numbers::pi;

OrientedRect Rect(double x, double y, double yaw, double sx, double sy) {
  return {Vec2(x, y), yaw, Vec2(0.5 * sx, 0.5 * sy)};
}

TEST(GeometryTest, OverlapOfAxisAlignedRectanglesIsTheirIntersection) {
  // [0, 2] x [0, 1] and [1, 3] x [0.5, 1.5]: overlap [1, 2] x [0.5, 1] = 0.5.
  EXPECT_NEAR(RectOverlapArea(Rect(1, 0.5, 0, 2, 1), Rect(2, 1, 0, 2, 1)), 0.5, 1e-12);
  EXPECT_NEAR(RectOverlapArea(Rect(0, 0, 0, 1, 1), Rect(5, 0, 0, 1, 1)), 0.0, 1e-12);
}

TEST(GeometryTest, OverlapOfSquareAndItsDiamondIsTheOctagon) {
  // A unit square and the same square turned 45 degrees overlap in a regular octagon of
  // area 2 (sqrt 2 - 1) (for unit side: 8 triangles cut from the diamond's corners).
  const double expected = 2.0 * (std::sqrt(2.0) - 1.0);
  EXPECT_NEAR(RectOverlapArea(Rect(0, 0, 0, 1, 1), Rect(0, 0, kPi / 4, 1, 1)), expected, 1e-12);
  // Invariant under a half turn of either rectangle.
  EXPECT_NEAR(RectOverlapArea(Rect(0, 0, kPi, 1, 1), Rect(0, 0, kPi / 4 + kPi, 1, 1)), expected,
              1e-12);
}

TEST(GeometryTest, RectanglesApartClipToNothingAndOverlapIsTheClipsArea) {
  // RectOverlapArea answers 0 without clipping when the circumscribed circles lie apart or one
  // of the four axes separates the rectangles by more than kBeyondRoundingM, and CoveredArea
  // skips a cover whose bounding box lies clear of the base. All rest on the clip of such
  // rectangles being empty; near misses, touching edges and overlaps alike.
  Rng rng(11);
  int apart = 0, separated = 0;
  for (int i = 0; i < 20000; ++i) {
    const OrientedRect a =
        Rect(0.0, 0.0, rng.Uniform(-kPi, kPi), rng.Uniform(0.01, 0.2), rng.Uniform(0.01, 0.2));
    const double reach = a.half_extent.norm() + rng.Uniform(0.0, 0.3);
    const double angle = rng.Uniform(-kPi, kPi);
    const OrientedRect b =
        Rect(reach * std::cos(angle), reach * std::sin(angle), rng.Uniform(-kPi, kPi),
             rng.Uniform(0.01, 0.2), rng.Uniform(0.01, 0.2));
    std::vector<Vec2> pa, pb;
    RectPolygonInto(a, &pa);
    RectPolygonInto(b, &pb);
    const double clipped = std::max(0.0, PolygonArea(ClipConvex(pa, pb)));
    EXPECT_EQ(RectOverlapArea(a, b), clipped) << i;
    if ((a.center - b.center).norm() > a.half_extent.norm() + b.half_extent.norm()) {
      ++apart;
      EXPECT_EQ(clipped, 0.0) << i;
    } else if (clipped == 0.0) {
      ++separated;
    }
    const double covered = CoveredArea(a, {b});
    EXPECT_EQ(covered, std::clamp(clipped, 0.0, PolygonArea(pa))) << i;
  }
  EXPECT_GT(apart, 1000);
  EXPECT_GT(separated, 1000);
  // Boxes side by side, as a pile's are: the same yaw, a face's width apart plus a gap within
  // rounding, at the separating test's margin and beyond it, and slid along the face.
  for (int i = 0; i < 4000; ++i) {
    const double yaw = rng.Uniform(-kPi, kPi);
    const double wa = rng.Uniform(0.01, 0.2), wb = rng.Uniform(0.01, 0.2);
    const double gaps[] = {-1e-3, 0.0, 1e-12, 1e-8, kBeyondRoundingM, 2e-7, 1e-5, 1e-3};
    const double gap = gaps[i % 8];
    const double along = 0.5 * (wa + wb) + gap, across = rng.Uniform(-0.1, 0.1);
    const Vec2 axis(std::cos(yaw), std::sin(yaw)), normal(-axis.y(), axis.x());
    const Vec2 c = along * axis + across * normal;
    const OrientedRect a = Rect(0.0, 0.0, yaw, wa, rng.Uniform(0.01, 0.2));
    const OrientedRect b = Rect(c.x(), c.y(), yaw + (i % 3 == 0 ? kPi / 2 : 0.0), wb, wb);
    std::vector<Vec2> pa, pb;
    RectPolygonInto(a, &pa);
    RectPolygonInto(b, &pb);
    const double clipped = std::max(0.0, PolygonArea(ClipConvex(pa, pb)));
    EXPECT_EQ(RectOverlapArea(a, b), clipped) << "side by side " << i;
    EXPECT_EQ(RectOverlapArea(RectCorners(a), RectCorners(b)), clipped) << "side by side " << i;
  }
}

// Sutherland-Hodgman as the textbook writes it, every vertex tested against every edge.
std::vector<Vec2> TextbookClip(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip) {
  std::vector<Vec2> output = subject;
  for (size_t e = 0; e < clip.size() && !output.empty(); ++e) {
    const Vec2 a = clip[e], edge = clip[(e + 1) % clip.size()] - a;
    auto side = [&](const Vec2& p) {
      return edge.x() * (p.y() - a.y()) - edge.y() * (p.x() - a.x());
    };
    const std::vector<Vec2> input = output;
    output.clear();
    for (size_t i = 0; i < input.size(); ++i) {
      const Vec2& p = input[i];
      const Vec2& q = input[(i + 1) % input.size()];
      if (side(p) >= 0) output.push_back(p);
      if ((side(p) >= 0) != (side(q) >= 0)) {
        output.push_back(p + (q - p) * (side(p) / (side(p) - side(q))));
      }
    }
  }
  if (output.size() < 3) output.clear();
  return output;
}

TEST(GeometryTest, ClipsAndRectCornersGiveTheTextbooksAnswersBitForBit) {
  // The clip skips passes that keep every vertex and the rectangle overlaps clip on fixed
  // buffers; a rectangle's corners may be worked out once and shifted; a covered area may start
  // from clips already made. None of it may change a value: the model's inputs and the planner's
  // decisions depend on every bit.
  Rng rng(12);
  int overlapping = 0;
  for (int i = 0; i < 5000; ++i) {
    auto random_rect = [&](double spread) {
      return Rect(rng.Uniform(-spread, spread), rng.Uniform(-spread, spread),
                  rng.Uniform(-kPi, kPi), rng.Uniform(0.01, 0.2), rng.Uniform(0.01, 0.2));
    };
    const OrientedRect a = random_rect(0.02);
    const Vec2 shift(rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05));
    OrientedRect a_moved = a;
    a_moved.center += shift;
    const RectCorners ca(a), ca_moved = ca.Shifted(shift);
    ASSERT_EQ(ca.corners, a.Corners()) << i;
    ASSERT_EQ(ca_moved.corners, a_moved.Corners()) << i;
    std::vector<OrientedRect> supports;
    std::vector<RectCorners> support_corners;
    for (int k = 0, count = 1 + rng.UniformInt(4); k < count; ++k) {
      supports.push_back(random_rect(0.1));
      support_corners.emplace_back(supports.back());
    }
    const OrientedRect& b = supports.front();
    const std::vector<Vec2> textbook = TextbookClip(RectPolygon(a_moved), RectPolygon(b));
    EXPECT_EQ(ClipConvex(RectPolygon(a_moved), RectPolygon(b)), textbook) << i;
    const double area = std::max(0.0, PolygonArea(textbook));
    overlapping += area > 0.0;
    EXPECT_EQ(RectOverlapArea(a_moved, b), area) << i;
    EXPECT_EQ(RectOverlapArea(ca_moved, support_corners.front()), area) << i;
    // A caller's own clips stand for the first level (the predicted observation's).
    std::vector<std::vector<Vec2>> covers, clips;
    for (const OrientedRect& s : supports) {
      std::vector<Vec2> clip = ClipConvex(RectPolygon(a_moved), RectPolygon(s));
      if (PolygonArea(clip) <= 0.0) continue;
      covers.push_back(RectPolygon(s));
      clips.push_back(std::move(clip));
    }
    EXPECT_EQ(CoveredAreaOfClips(RectPolygon(a_moved), covers, clips, covers.size()),
              CoveredArea(a_moved, supports))
        << i;
    const double margin = SupportMargin(ca_moved, support_corners);
    const double expected = SupportMargin(a_moved, supports);
    EXPECT_TRUE(margin == expected || (std::isinf(margin) && std::isinf(expected))) << i;
    // The covered area and the margin from one set of clips.
    const SupportCover both = CoverAndMargin(ca_moved, support_corners);
    EXPECT_EQ(both.covered_area, CoveredArea(a_moved, supports)) << i;
    EXPECT_TRUE(both.margin == margin || (std::isinf(both.margin) && std::isinf(margin))) << i;
  }
  EXPECT_GT(overlapping, 1000);
}

TEST(GeometryTest, PolygonCentroidIsTheCentreOfArea) {
  // A right triangle's centroid is its vertices' mean, whichever way round it is given.
  const std::vector<Vec2> triangle = {Vec2(0, 0), Vec2(3, 0), Vec2(0, 3)};
  EXPECT_NEAR((PolygonCentroid(triangle) - Vec2(1, 1)).norm(), 0.0, 1e-12);
  const std::vector<Vec2> reversed(triangle.rbegin(), triangle.rend());
  EXPECT_NEAR((PolygonCentroid(reversed) - Vec2(1, 1)).norm(), 0.0, 1e-12);
  // A trapezoid (0,0) (4,0) (2,2) (0,2): a 2 x 2 square centred at (1, 1), area 4, and a
  // triangle (2,0) (4,0) (2,2) with centroid (8/3, 2/3), area 2: (4 (1, 1) + 2 (8/3, 2/3)) / 6.
  const std::vector<Vec2> trapezoid = {Vec2(0, 0), Vec2(4, 0), Vec2(2, 2), Vec2(0, 2)};
  EXPECT_NEAR((PolygonCentroid(trapezoid) - Vec2(14.0 / 9.0, 8.0 / 9.0)).norm(), 0.0, 1e-12);
  // Many vertices do not pull the centre towards them: the overlap of two squares, clipped.
  const Vec2 centre = PolygonCentroid(
      ClipConvex(RectPolygon(Rect(0, 0, 0, 2, 2)), RectPolygon(Rect(1, 0, kPi / 4, 2, 2))));
  EXPECT_NEAR(centre.y(), 0.0, 1e-12);
  EXPECT_GT(centre.x(), 0.0);
}

TEST(GeometryTest, CoveredAreaCountsOverlappingCoversOnce) {
  const OrientedRect base = Rect(0, 0, 0, 4, 2);  // area 8
  // Two covers over [-2, 0] x [-1, 1] and [-1, 1] x [-1, 1]: union [-2, 1] x [-1, 1] = 6.
  EXPECT_NEAR(CoveredArea(base, {Rect(-1, 0, 0, 2, 2), Rect(0, 0, 0, 2, 2)}), 6.0, 1e-12);
  // A third cover wholly inside the union changes nothing; one beyond the base adds only its part.
  EXPECT_NEAR(CoveredArea(base, {Rect(-1, 0, 0, 2, 2), Rect(0, 0, 0, 2, 2), Rect(-0.5, 0, 0, 1, 1),
                                 Rect(2.5, 0, 0, 2, 4)}),
              7.0, 1e-12);
  EXPECT_NEAR(CoveredArea(base, {Rect(0, 0, 0.3, 10, 10)}), 8.0, 1e-12);
}

TEST(GeometryTest, SupportMarginIsTheCentresDistanceIntoTheSupportPolygon) {
  // A 4 x 2 plank over [-2, 2] x [-1, 1].
  const OrientedRect plank = Rect(0, 0, 0, 4, 2);
  // On one block under [-2, -0.5]: the centre is 0.5 beyond the contact's edge, so it tips.
  EXPECT_NEAR(SupportMargin(plank, {Rect(-1.25, 0, 0, 1.5, 4)}), -0.5, 1e-12);
  // Bridging two blocks under [-2, -1] and [1, 2]: the support polygon is the hull of both
  // contacts, the whole footprint, and the centre is 1 from its nearest (long) edge.
  EXPECT_NEAR(SupportMargin(plank, {Rect(-1.5, 0, 0, 1, 4), Rect(1.5, 0, 0, 1, 4)}), 1.0, 1e-12);
  // A block under the corner quarter [1, 2] x [0, 1]: the contact's nearest point to the
  // centre is (1, 0).
  EXPECT_NEAR(SupportMargin(plank, {Rect(2, 1, 0, 2, 2)}), -1.0, 1e-12);
  // Nothing under it.
  EXPECT_EQ(SupportMargin(plank, {Rect(10, 0, 0, 1, 1)}), -std::numeric_limits<double>::infinity());
  // A unit square whose block reaches under x in [0.25, 0.5] only.
  EXPECT_NEAR(SupportMargin(Rect(0, 0, 0, 1, 1), {Rect(1, 0, 0, 1.5, 3)}), -0.25, 1e-12);
  // Turned 45 degrees together with its block, the margin is the same.
  EXPECT_NEAR(SupportMargin(Rect(0, 0, kPi / 4, 1, 1),
                            {Rect(std::cos(kPi / 4), std::sin(kPi / 4), kPi / 4, 1.5, 3)}),
              -0.25, 1e-12);
  // A segment's distances are negative from either side.
  EXPECT_NEAR(SignedDistanceToConvex({Vec2(0, 0), Vec2(2, 0)}, Vec2(1, 1)), -1.0, 1e-12);
  EXPECT_NEAR(SignedDistanceToConvex({Vec2(0, 0), Vec2(2, 0)}, Vec2(1, -1)), -1.0, 1e-12);
}

TEST(GeometryTest, PenetrationDepthOfStackedAndSideBySideBoxes) {
  const YawBox table_box{Vec3(0, 0, 0.02), 0.0, Vec3(0.1, 0.1, 0.04)};
  // Resting exactly on top: touching, depth 0; sunk 3 mm: depth 3 mm.
  EXPECT_NEAR(PenetrationDepth(table_box, {Vec3(0.02, 0, 0.06), 0.4, Vec3(0.05, 0.05, 0.04)}), 0.0,
              1e-12);
  EXPECT_NEAR(PenetrationDepth(table_box, {Vec3(0.02, 0, 0.057), 0.4, Vec3(0.05, 0.05, 0.04)}),
              0.003, 1e-12);
  // Side by side with a 1 cm gap: separated by 1 cm.
  EXPECT_NEAR(PenetrationDepth(table_box, {Vec3(0.11, 0, 0.02), 0.0, Vec3(0.1, 0.1, 0.04)}), -0.01,
              1e-12);
  // A diamond whose corner pokes 5 mm into the side face: the corner reaches
  // 0.05 + 0.05 sqrt 2 - d past the centre line.
  const double h = 0.025 * std::sqrt(2.0);
  EXPECT_NEAR(PenetrationDepth(table_box,
                               {Vec3(0.05 + h - 0.005, 0, 0.02), kPi / 4, Vec3(0.05, 0.05, 0.04)}),
              0.005, 1e-9);
}

TEST(GeometryTest, SegmentAgainstRectangle) {
  const OrientedRect r = Rect(0, 0, 0, 2, 2);
  EXPECT_TRUE(SegmentIntersectsRect(Vec2(-3, 0), Vec2(3, 0), r, 0.0));
  EXPECT_FALSE(SegmentIntersectsRect(Vec2(-3, 1.5), Vec2(3, 1.5), r, 0.0));
  EXPECT_TRUE(SegmentIntersectsRect(Vec2(-3, 1.5), Vec2(3, 1.5), r, 0.6));
  EXPECT_FALSE(SegmentIntersectsRect(Vec2(2, 2), Vec2(3, 3), r, 0.0));
  EXPECT_NEAR(PointSegmentDistance(Vec2(0, 1), Vec2(-1, 0), Vec2(1, 0)), 1.0, 1e-12);
  EXPECT_NEAR(PointSegmentDistance(Vec2(3, 0), Vec2(-1, 0), Vec2(1, 0)), 2.0, 1e-12);
}

TEST(GeometryTest, AxesAndCornersAreTheLibrarysCosineAndSineBitForBit) {
  // Angles asked again and again in a shuffled order, many more than the remembered ones, so
  // that remembered angles are asked again, displaced and asked once more; and both zeros.
  Rng rng(3);
  std::vector<double> angles = {0.0, -0.0, kPi, -kPi, 0.5 * kPi};
  for (int k = 0; k < 300; ++k) angles.push_back(rng.Uniform(-4.0, 4.0));
  for (int ask = 0; ask < 20000; ++ask) {
    const double yaw = angles[rng.UniformInt(static_cast<int>(angles.size()))];
    const OrientedRect rect{Vec2(0.1, -0.2), yaw, Vec2(0.05, 0.03)};
    const double c = std::cos(yaw), s = std::sin(yaw);
    ASSERT_EQ(rect.AxisX().x(), c) << yaw;
    ASSERT_EQ(rect.AxisX().y(), s) << yaw;
    ASSERT_EQ(rect.AxisY().x(), -s) << yaw;
    ASSERT_EQ(rect.AxisY().y(), c) << yaw;
    const RectCorners corners(rect);
    ASSERT_EQ(corners.ex.x(), c * 0.05) << yaw;
    ASSERT_EQ(corners.ey.y(), c * 0.03) << yaw;
    ASSERT_EQ(std::signbit(corners.ex.y()), std::signbit(s)) << yaw;
  }
}

TEST(GeometryTest, AMovingBoxUnderOneCoverIsClippedAsClipConvexClipsItBitForBit) {
  // One cover (a rectangle, half of them axis-aligned on a 1 cm grid so that their edges and
  // the box's coincide) and boxes at random places around it: the covered area is the area of
  // ClipConvex of the cover by the box, bit for bit, wherever the box cuts the cover (the
  // moving box skips the edges that cannot cut and drops their zero coordinate).
  Rng rng(17);
  MovingBoxCoverage coverage;
  int cut = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const bool aligned = trial % 2 == 0;
    auto grid = [&](double lo, double hi) {
      return aligned ? 0.01 * std::round(rng.Uniform(lo, hi) / 0.01) : rng.Uniform(lo, hi);
    };
    const OrientedRect cover{Vec2(grid(-0.05, 0.05), grid(-0.05, 0.05)),
                             aligned ? 0.0 : rng.Uniform(-1.6, 1.6),
                             Vec2(grid(0.01, 0.06), grid(0.01, 0.06))};
    std::vector<std::vector<Vec2>> covers(1);
    RectPolygonInto(cover, &covers[0]);
    coverage.Reset(covers, 1);
    for (int box = 0; box < 8; ++box) {
      const Vec2 centre(grid(-0.1, 0.1), grid(-0.1, 0.1));
      const Vec2 half(grid(0.01, 0.06), grid(0.01, 0.06));
      const Vec2 lo = centre - half, hi = centre + half;
      const std::vector<Vec2> box_polygon = {lo, Vec2(hi.x(), lo.y()), hi, Vec2(lo.x(), hi.y())};
      const std::vector<Vec2> clip = ClipConvex(covers[0], box_polygon);
      const double expected = clip.size() < 3 ? 0.0 : std::max(0.0, PolygonArea(clip));
      const double covered = coverage.Covered(lo, hi);
      if (expected > 1e-12 && expected < cover.Area() - 1e-12) {
        ++cut;
        ASSERT_EQ(covered, expected) << "trial " << trial << " box " << box;
      } else {
        ASSERT_NEAR(covered, expected, 1e-15) << "trial " << trial << " box " << box;
      }
    }
  }
  EXPECT_GT(cut, 3000);  // most boxes cut the cover
}

TEST(GeometryTest, YawIsMeasuredModuloHalfTurn) {
  EXPECT_NEAR(WrapHalfTurn(kPi), 0.0, 1e-12);
  EXPECT_NEAR(WrapHalfTurn(0.75 * kPi), -0.25 * kPi, 1e-12);
  EXPECT_NEAR(YawDistance(0.1, kPi - 0.1), 0.2, 1e-12);
  EXPECT_NEAR(YawDistance(-0.5 * kPi + 0.01, 0.5 * kPi - 0.01), 0.02, 1e-12);
}

TEST(GeometryTest, PointBoxDistance) {
  const YawBox box{Vec3(0, 0, 0.5), kPi / 2, Vec3(2, 1, 1)};  // turned: x-extent 1, y-extent 2
  EXPECT_NEAR(PointBoxDistance(Vec3(0, 0, 0.5), box), 0.0, 1e-12);
  EXPECT_NEAR(PointBoxDistance(Vec3(1.5, 0, 0.5), box), 1.0, 1e-12);
  EXPECT_NEAR(PointBoxDistance(Vec3(0, 1.5, 0.5), box), 0.5, 1e-12);
  EXPECT_NEAR(PointBoxDistance(Vec3(0, 0, 2.0), box), 1.0, 1e-12);
}

}  // namespace
}  // namespace clutterpick::core
