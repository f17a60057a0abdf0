#include "clutterpick/core/geometry.h"

#include "clutterpick/core/state.h"

#include <array>
#include <cstdlib>

namespace clutterpick::core {

namespace {

constexpr size_t kMaxCovers = kMaxStateObjects;

// The footprints of `supports` as frames in `frames`; their count.
size_t FramesOf(const std::vector<RectCorners>& supports,
                std::array<RectFrame, kMaxCovers>* frames) {
  if (supports.size() > kMaxCovers) std::abort();
  std::copy(supports.begin(), supports.end(), frames->begin());
  return supports.size();
}

}  // namespace

SupportCover CoverAndMargin(const RectCorners& footprint,
                            const std::vector<RectCorners>& supports) {
  if (supports.size() > kMaxCovers) std::abort();
  std::array<Polygon, kMaxCovers> polygons;
  for (size_t i = 0; i < supports.size(); ++i) polygons[i] = Polygon(supports[i].Corners());
  const std::array<Vec2, 4> base = footprint.Corners();
  return {CoveredArea(base, std::span<const Polygon>(polygons.data(), supports.size())),
          SupportMargin(footprint, supports)};
}

double SupportMargin(const RectCorners& footprint, const std::vector<RectCorners>& supports) {
  std::array<RectFrame, kMaxCovers> frames;
  const size_t count = FramesOf(supports, &frames);
  return SupportMargin(footprint, std::span<const RectFrame>(frames.data(), count),
                       footprint.center);
}

void ClipConvexInto(const std::vector<Vec2>& subject, const std::vector<Vec2>& clip,
                    std::vector<Vec2>* out, std::vector<Vec2>* /*scratch*/) {
  const Polygon clipped = ClipConvex(subject, clip);
  out->assign(clipped.begin(), clipped.end());
}

void ConvexHullInto(std::vector<Vec2>* points, std::vector<Vec2>* hull) {
  const Polygon h = ConvexHull(*points);
  hull->assign(h.begin(), h.end());
}

void RectPolygonInto(const RectFrame& rect, std::vector<Vec2>* out) {
  const std::array<Vec2, 4> corners = rect.Corners();
  out->assign(corners.begin(), corners.end());
}

double CoveredAreaOfClips(const std::vector<Vec2>& base,
                          const std::vector<std::vector<Vec2>>& covers,
                          const std::vector<std::vector<Vec2>>& /*clips*/, size_t count) {
  if (count > kMaxCovers) std::abort();
  std::array<Polygon, kMaxCovers> polygons;
  for (size_t i = 0; i < count; ++i) polygons[i] = Polygon(covers[i]);
  return CoveredArea(base, std::span<const Polygon>(polygons.data(), count));
}

}  // namespace clutterpick::core
