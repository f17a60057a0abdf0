#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "clutterpick/core/coverage.h"
#include "clutterpick/core/polygon.h"
#include "clutterpick/core/rectangle.h"
#include "clutterpick/core/rng.h"
#include "clutterpick/core/state.h"

namespace clutterpick::core {
namespace {

constexpr double kPi = std::numbers::pi;

OrientedRect Rect(double x, double y, double yaw, double sx, double sy) {
  return {Vec2(x, y), yaw, Vec2(0.5 * sx, 0.5 * sy)};
}

std::vector<Vec2> Outline(const RectFrame& rect) {
  const std::array<Vec2, 4> corners = rect.Corners();
  return {corners.begin(), corners.end()};
}

// The area of `base` under the rectangles `covers`.
double Covered(const OrientedRect& base, const std::vector<OrientedRect>& covers) {
  std::vector<Polygon> polygons;
  for (const OrientedRect& c : covers) polygons.push_back(Polygon(RectFrame(c).Corners()));
  return CoveredArea(RectFrame(base).Corners(), polygons);
}

// The support margin of the footprint's centre, or of `point`.
double Margin(const OrientedRect& footprint, const std::vector<OrientedRect>& supports) {
  const std::vector<RectFrame> frames(supports.begin(), supports.end());
  return SupportMargin(footprint, frames, footprint.center);
}
double Margin(const OrientedRect& footprint, const std::vector<OrientedRect>& supports,
              const Vec2& point) {
  const std::vector<RectFrame> frames(supports.begin(), supports.end());
  return SupportMargin(footprint, frames, point);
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
    const std::vector<Vec2> pa = Outline(a), pb = Outline(b);
    const double clipped = std::max(0.0, PolygonArea(ClipConvex(pa, pb)));
    EXPECT_EQ(RectOverlapArea(a, b), clipped) << i;
    if ((a.center - b.center).norm() > a.half_extent.norm() + b.half_extent.norm()) {
      ++apart;
      EXPECT_EQ(clipped, 0.0) << i;
    } else if (clipped == 0.0) {
      ++separated;
    }
    const double covered = Covered(a, {b});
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
    const double clipped = std::max(0.0, PolygonArea(ClipConvex(Outline(a), Outline(b))));
    EXPECT_EQ(RectOverlapArea(a, b), clipped) << "side by side " << i;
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

TEST(GeometryTest, ClipsAreTheTextbooksAndShiftedFramesTheMovedRectangles) {
  // The clip skips passes that keep every vertex and drops a vertex that repeats the one
  // before: the same polygon as the textbook's but for those repeats, and the same area bit for
  // bit (a repeated vertex adds an exact zero). A frame shifted is the moved rectangle's.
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
    ASSERT_EQ(RectFrame(a).Shifted(shift).Corners(), a_moved.Corners()) << i;
    const OrientedRect b = random_rect(0.1);
    const std::vector<Vec2> textbook = TextbookClip(Outline(a_moved), Outline(b));
    std::vector<Vec2> distinct;
    for (const Vec2& v : textbook) {
      if (distinct.empty() || distinct.back() != v) distinct.push_back(v);
    }
    if (distinct.size() > 1 && distinct.front() == distinct.back()) distinct.pop_back();
    const Polygon clip = ClipConvex(Outline(a_moved), Outline(b));
    EXPECT_EQ(std::vector<Vec2>(clip.begin(), clip.end()), distinct) << i;
    const double area = std::max(0.0, PolygonArea(textbook));
    EXPECT_EQ(PolygonArea(clip), PolygonArea(textbook)) << i;
    overlapping += area > 0.0;
    EXPECT_EQ(RectOverlapArea(a_moved, b), area) << i;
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
  const Vec2 centre =
      PolygonCentroid(ClipConvex(Outline(Rect(0, 0, 0, 2, 2)), Outline(Rect(1, 0, kPi / 4, 2, 2))));
  EXPECT_NEAR(centre.y(), 0.0, 1e-12);
  EXPECT_GT(centre.x(), 0.0);
}

TEST(GeometryTest, CoveredAreaCountsOverlappingCoversOnce) {
  const OrientedRect base = Rect(0, 0, 0, 4, 2);  // area 8
  // Two covers over [-2, 0] x [-1, 1] and [-1, 1] x [-1, 1]: union [-2, 1] x [-1, 1] = 6.
  EXPECT_NEAR(Covered(base, {Rect(-1, 0, 0, 2, 2), Rect(0, 0, 0, 2, 2)}), 6.0, 1e-12);
  // A third cover wholly inside the union changes nothing; one beyond the base adds only its part.
  EXPECT_NEAR(Covered(base, {Rect(-1, 0, 0, 2, 2), Rect(0, 0, 0, 2, 2), Rect(-0.5, 0, 0, 1, 1),
                             Rect(2.5, 0, 0, 2, 4)}),
              7.0, 1e-12);
  EXPECT_NEAR(Covered(base, {Rect(0, 0, 0.3, 10, 10)}), 8.0, 1e-12);
  // Nothing over it; a cover apart from it.
  EXPECT_EQ(Covered(base, {}), 0.0);
  EXPECT_EQ(Covered(base, {Rect(5, 0, 0.2, 1, 1)}), 0.0);
  // A unit square under its own diamond (turned 45 degrees): the octagon, 2 (sqrt 2 - 1). With
  // the square's left half as well: 1/2 + octagon - the octagon's left half = 1/2 + sqrt 2 - 1.
  const OrientedRect square = Rect(0, 0, 0, 1, 1);
  const OrientedRect diamond = Rect(0, 0, kPi / 4, 1, 1);
  EXPECT_NEAR(Covered(square, {diamond}), 2.0 * (std::sqrt(2.0) - 1.0), 1e-12);
  EXPECT_NEAR(Covered(square, {Rect(-0.25, 0, 0, 0.5, 1), diamond}), std::sqrt(2.0) - 0.5, 1e-12);
  // Three covers that overlap pairwise and all together, A = [0,2]x[0,2], B = [1,3]x[0,2],
  // C = [0.5,2.5]x[1,3], over the base [0,3]x[0,3]: 4 + 4 + 4 - 2 (AB) - 1.5 (AC) - 1.5 (BC)
  // + 1 (ABC, [1,2]x[1,2]) = 8, which is [0,3]x[0,2] and C's part above y = 2.
  EXPECT_NEAR(Covered(Rect(1.5, 1.5, 0, 3, 3),
                      {Rect(1, 1, 0, 2, 2), Rect(2, 1, 0, 2, 2), Rect(1.5, 2, 0, 2, 2)}),
              8.0, 1e-12);
}

TEST(GeometryTest, ConvexHullDropsInnerAndCollinearPoints) {
  std::vector<Vec2> points = {Vec2(0, 0), Vec2(1, 0), Vec2(2, 0), Vec2(2, 2),    Vec2(1, 1),
                              Vec2(0, 2), Vec2(0, 1), Vec2(2, 2), Vec2(0.5, 1.5)};
  const Polygon hull = ConvexHull(points);
  ASSERT_EQ(hull.size(), 4);
  EXPECT_NEAR(PolygonArea(hull), 4.0, 1e-12);  // counter-clockwise
  EXPECT_EQ(hull[0], Vec2(0, 0));
  std::vector<Vec2> two = {Vec2(1, 1), Vec2(0, 0), Vec2(1, 1)};
  EXPECT_EQ(ConvexHull(two).size(), 2);
}

TEST(GeometryTest, SupportMarginIsTheCentresDistanceIntoTheSupportPolygon) {
  // A 4 x 2 plank over [-2, 2] x [-1, 1].
  const OrientedRect plank = Rect(0, 0, 0, 4, 2);
  // On one block under [-2, -0.5]: the centre is 0.5 beyond the contact's edge, so it tips.
  EXPECT_NEAR(Margin(plank, {Rect(-1.25, 0, 0, 1.5, 4)}), -0.5, 1e-12);
  // Bridging two blocks under [-2, -1] and [1, 2]: the support polygon is the hull of both
  // contacts, the whole footprint, and the centre is 1 from its nearest (long) edge.
  EXPECT_NEAR(Margin(plank, {Rect(-1.5, 0, 0, 1, 4), Rect(1.5, 0, 0, 1, 4)}), 1.0, 1e-12);
  // A block under the corner quarter [1, 2] x [0, 1]: the contact's nearest point to the
  // centre is (1, 0).
  EXPECT_NEAR(Margin(plank, {Rect(2, 1, 0, 2, 2)}), -1.0, 1e-12);
  // Nothing under it.
  EXPECT_EQ(Margin(plank, {Rect(10, 0, 0, 1, 1)}), -std::numeric_limits<double>::infinity());
  // A unit square whose block reaches under x in [0.25, 0.5] only.
  EXPECT_NEAR(Margin(Rect(0, 0, 0, 1, 1), {Rect(1, 0, 0, 1.5, 3)}), -0.25, 1e-12);
  // Turned 45 degrees together with its block, the margin is the same.
  EXPECT_NEAR(Margin(Rect(0, 0, kPi / 4, 1, 1),
                     {Rect(std::cos(kPi / 4), std::sin(kPi / 4), kPi / 4, 1.5, 3)}),
              -0.25, 1e-12);
  // A load's centre of mass off the footprint's centre: on the plank bridging [-2, -1] and
  // [1, 2], a point at (1.5, 0.8) is 0.2 inside the long edge; one at (2.5, 0) is 0.5 beyond
  // the short one.
  const std::vector<OrientedRect> blocks = {Rect(-1.5, 0, 0, 1, 4), Rect(1.5, 0, 0, 1, 4)};
  EXPECT_NEAR(Margin(plank, blocks, Vec2(1.5, 0.8)), 0.2, 1e-12);
  EXPECT_NEAR(Margin(plank, blocks, Vec2(2.5, 0)), -0.5, 1e-12);
  // Unit blocks under three of its corners: the contacts [-2,-1.5]x[-1,-0.5], [1.5,2]x[-1,-0.5]
  // and [1.5,2]x[0.5,1]. Their hull's edge nearest the centre joins (-2, -0.5) and (1.5, 1),
  // direction (3.5, 1.5): the centre lies |2 * 1.5 - 0.5 * 3.5| / |(3.5, 1.5)| inside it.
  const std::vector<OrientedRect> corners = {Rect(-2, -1, 0, 1, 1), Rect(2, -1, 0, 1, 1),
                                             Rect(2, 1, 0, 1, 1)};
  EXPECT_NEAR(Margin(plank, corners), 1.25 / std::sqrt(14.5), 1e-12);
  // A segment's distances are negative from either side.
  EXPECT_NEAR(SignedDistanceToConvex(std::vector<Vec2>{Vec2(0, 0), Vec2(2, 0)}, Vec2(1, 1)), -1.0,
              1e-12);
  EXPECT_NEAR(SignedDistanceToConvex(std::vector<Vec2>{Vec2(0, 0), Vec2(2, 0)}, Vec2(1, -1)), -1.0,
              1e-12);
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
  const RectFrame r = Rect(0, 0, 0, 2, 2);
  EXPECT_TRUE(r.SegmentIntersects(Vec2(-3, 0), Vec2(3, 0), 0.0));
  EXPECT_FALSE(r.SegmentIntersects(Vec2(-3, 1.5), Vec2(3, 1.5), 0.0));
  EXPECT_TRUE(r.SegmentIntersects(Vec2(-3, 1.5), Vec2(3, 1.5), 0.6));
  EXPECT_FALSE(r.SegmentIntersects(Vec2(2, 2), Vec2(3, 3), 0.0));
  EXPECT_NEAR(PointSegmentDistance(Vec2(0, 1), Vec2(-1, 0), Vec2(1, 0)), 1.0, 1e-12);
  EXPECT_NEAR(PointSegmentDistance(Vec2(3, 0), Vec2(-1, 0), Vec2(1, 0)), 2.0, 1e-12);
}

TEST(GeometryTest, AFramesAxesAndCornersAreTheRectanglesOwn) {
  const OrientedRect rect{Vec2(0.1, -0.2), kPi / 6, Vec2(0.05, 0.03)};
  const RectFrame frame = rect;
  EXPECT_EQ(frame.axis_x, rect.AxisX());
  EXPECT_EQ(frame.axis_y, rect.AxisY());
  EXPECT_NEAR(frame.axis_x.x(), std::sqrt(3.0) / 2, 1e-15);
  EXPECT_NEAR(frame.axis_x.y(), 0.5, 1e-15);
  // Corner 2 is centre + half extents along both axes, counter-clockwise from corner 0.
  const auto corners = frame.Corners();
  EXPECT_NEAR((corners[2] - (rect.center + 0.05 * rect.AxisX() + 0.03 * rect.AxisY())).norm(), 0.0,
              1e-15);
  EXPECT_NEAR(PolygonArea(corners), rect.Area(), 1e-15);
  EXPECT_TRUE(frame.Contains(rect.center + 0.049 * rect.AxisX()));
  EXPECT_FALSE(frame.Contains(rect.center + 0.031 * rect.AxisY()));
  EXPECT_EQ(frame.ToLocal(corners[2]).x(), rect.ToLocal(corners[2]).x());
}

// Boxes resting face-down: a 0.1 x 0.1 target at the origin, and a box over its +x half.
State HalfCoveredTarget() {
  State state;
  state.objects.push_back({Vec3(0, 0, 0.02), 0.0, Vec3(0.1, 0.1, 0.04), true});
  state.objects.push_back({Vec3(0.05, 0, 0.06), 0.0, Vec3(0.1, 0.2, 0.04), true});
  return state;
}

TEST(GeometryTest, OcclusionIsTheShareOfTheTopUnderHigherBoxes) {
  State state = HalfCoveredTarget();
  EXPECT_NEAR(OcclusionRatio(state), 0.5, 1e-12);
  // The box on top is not hidden; a box below hides nothing.
  EXPECT_EQ(OcclusionRatio(state, 1), 0.0);
  state.objects[1].pos.z() = 0.01;
  EXPECT_EQ(OcclusionRatio(state), 0.0);
}

TEST(GeometryTest, ShiftedOcclusionRatiosAreThoseOfTheMovedTarget) {
  // Moved 2 cm to -x, a fifth more of the target is out from under the box: 0.3; to +x, 0.7;
  // along y nothing changes. And at random shifts of a random pile, exactly the moved state's.
  const State state = HalfCoveredTarget();
  const Vec2 shifts[3] = {Vec2(-0.02, 0), Vec2(0.02, 0), Vec2(0, 0.03)};
  double ratios[3];
  ShiftedOcclusionRatios(state, 0, shifts, 3, ratios);
  EXPECT_NEAR(ratios[0], 0.3, 1e-12);
  EXPECT_NEAR(ratios[1], 0.7, 1e-12);
  EXPECT_NEAR(ratios[2], 0.5, 1e-12);
  Rng rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    State pile;
    pile.objects.push_back(
        {Vec3(0, 0, 0.02), rng.Uniform(-kPi, kPi), Vec3(0.12, 0.08, 0.04), true});
    for (int k = 0; k < 4; ++k) {
      pile.objects.push_back({Vec3(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), 0.06),
                              rng.Uniform(-kPi, kPi), Vec3(0.08, 0.06, 0.04), true});
    }
    const Vec2 shift(rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05));
    double ratio;
    ShiftedOcclusionRatios(pile, 0, &shift, 1, &ratio);
    State moved = pile;
    moved.objects[0].pos.head<2>() += shift;
    EXPECT_EQ(ratio, OcclusionRatio(moved)) << trial;
  }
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
