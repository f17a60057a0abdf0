#include "clutterpick/report/top_down_picture.h"

#include "clutterpick/core/files.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include <cairo.h>
#include <fmt/format.h>

#include "clutterpick/perception/observation_model.h"

namespace clutterpick::report {

using core::Vec2;

TopDownPicture PictureOfState(const core::State& state, const std::vector<std::string>& ids,
                              const core::Table& table) {
  TopDownPicture picture;
  picture.table_size = table.size;
  // Labels go on what can be seen from straight above: a camera far away is orthographic.
  cell::CameraIntrinsics far_camera;
  far_camera.camera_height_m = 1e4;
  const std::vector<perception::PredictedBox> seen =
      perception::PredictObservation(state, far_camera, 1e-6);
  for (int i = 0; i < state.size(); ++i) {
    const core::ObjectState& o = state.objects[i];
    if (!o.present) continue;
    PictureBox box;
    box.footprint = o.Geometry().Footprint();
    box.label_at = seen[i].visible ? seen[i].center : box.footprint.center;
    box.top_z = o.Top();
    box.label = i < static_cast<int>(ids.size()) ? ids[i] : std::to_string(i);
    box.is_target = i == 0;
    picture.boxes.push_back(box);
  }
  return picture;
}

namespace {

constexpr double kMarginM = 0.03;

void Polygon(cairo_t* cr, const core::OrientedRect& rect) {
  const auto corners = rect.Corners();
  cairo_move_to(cr, corners[0].x(), corners[0].y());
  for (int k = 1; k < 4; ++k) cairo_line_to(cr, corners[k].x(), corners[k].y());
  cairo_close_path(cr);
}

}  // namespace

namespace {

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// The surface as PNG bytes; destroys it.
std::string EncodePng(cairo_surface_t* surface) {
  std::string bytes;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, AppendToString, &bytes);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error(
        fmt::format("cannot encode a picture ({})", cairo_status_to_string(status)));
  }
  return bytes;
}

}  // namespace

void WriteTopDownPng(const TopDownPicture& picture, const std::filesystem::path& path,
                     double pixels_per_m) {
  core::WriteTextAtomically(path, TopDownPngBytes(picture, pixels_per_m));
}

std::string DepthPreviewPngBytes(const cell::RgbdImage& image, int every) {
  every = std::max(1, every);
  const int width = image.width() / every, height = image.height() / every;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_surface_flush(surface);
  unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  // Near is bright, stretched from the table (optical depth: the camera's height, the table
  // being parallel to the image plane) to the nearest top, so that a box's height shows;
  // beyond the table (the floor) is dark, no return dark red.
  const float table = static_cast<float>(image.intrinsics.camera_height_m);
  float nearest = table;
  for (float d : image.depth_m) {
    if (d > 0.0f) nearest = std::min(nearest, d);
  }
  const float span = std::max(0.01f, table - nearest);
  for (int v = 0; v < height; ++v) {
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(v) * stride);
    for (int u = 0; u < width; ++u) {
      const float d = image.Depth(u * every, v * every);
      if (d <= 0.0f) {
        row[u] = 0x00600000u;
        continue;
      }
      const float height_share = std::clamp((table - d) / span, 0.0f, 1.0f);
      const uint32_t grey =
          d > table + 0.005f ? 25u : static_cast<uint32_t>(70 + 185 * height_share);
      row[u] = (grey << 16) | (grey << 8) | grey;
    }
  }
  cairo_surface_mark_dirty(surface);
  return EncodePng(surface);
}

namespace {

// The table top, in the table frame (metres, origin at its centre).
void DrawTable(cairo_t* cr, const Vec2& table_size) {
  cairo_rectangle(cr, -0.5 * table_size.x(), -0.5 * table_size.y(), table_size.x(), table_size.y());
  cairo_set_source_rgb(cr, 0.93, 0.91, 0.86);
  cairo_fill(cr);
}

// The boxes, lowest first (so that what is on top is drawn on top): the target red, a
// supported box blue, the others grey and darker the higher they are. `px` is one pixel in
// metres.
void DrawBoxes(cairo_t* cr, const std::vector<const PictureBox*>& boxes, double highest,
               double px) {
  for (const PictureBox* b : boxes) {
    Polygon(cr, b->footprint);
    if (b->is_target) {
      cairo_set_source_rgb(cr, 0.86, 0.12, 0.12);
    } else if (b->supported) {
      cairo_set_source_rgb(cr, 0.20, 0.40, 0.85);
    } else {
      const double shade = 0.85 - 0.45 * std::clamp(b->top_z / highest, 0.0, 1.0);
      cairo_set_source_rgb(cr, shade, shade, shade);
    }
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 1.5 * px);
    cairo_stroke(cr);
  }
}

// What perception made of the image, dashed green.
void DrawOutlines(cairo_t* cr, const std::vector<core::OrientedRect>& outlines, double px) {
  for (const core::OrientedRect& outline : outlines) {
    Polygon(cr, outline);
    const double dash[] = {6 * px, 4 * px};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.0, 0.65, 0.2);
    cairo_set_line_width(cr, 2.0 * px);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  }
}

// A slide's arrow, yellow, its head at `to`.
void DrawArrow(cairo_t* cr, const PictureArrow& arrow, double px) {
  const Vec2 from = arrow.from;
  const Vec2 to = arrow.to;
  const Vec2 d = (to - from).normalized();
  const Vec2 n(-d.y(), d.x());
  const double head = 0.012;
  cairo_set_source_rgb(cr, 0.95, 0.75, 0.05);
  cairo_set_line_width(cr, 4 * px);
  cairo_move_to(cr, from.x(), from.y());
  cairo_line_to(cr, (to - head * d).x(), (to - head * d).y());
  cairo_stroke(cr);
  const Vec2 a = to - head * d + 0.5 * head * n;
  const Vec2 b = to - head * d - 0.5 * head * n;
  cairo_move_to(cr, to.x(), to.y());
  cairo_line_to(cr, a.x(), a.y());
  cairo_line_to(cr, b.x(), b.y());
  cairo_close_path(cr);
  cairo_fill(cr);
}

// The gripper: each pad a rectangle outside the opening, joined by the line the jaws close
// along.
void DrawGripper(cairo_t* cr, const PictureGripper& g, double px) {
  const Vec2 d(std::cos(g.closing_yaw), std::sin(g.closing_yaw));
  const Vec2 n(-d.y(), d.x());
  const double reach = 0.5 * g.opening_m + 0.5 * g.finger_thickness_m;
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 2 * px);
  cairo_move_to(cr, (g.center - reach * d).x(), (g.center - reach * d).y());
  cairo_line_to(cr, (g.center + reach * d).x(), (g.center + reach * d).y());
  cairo_stroke(cr);
  for (const double side : {-1.0, 1.0}) {
    const Vec2 c = g.center + side * reach * d;
    const Vec2 a = 0.5 * g.finger_thickness_m * d, b = 0.5 * g.pad_width_m * n;
    cairo_move_to(cr, (c - a - b).x(), (c - a - b).y());
    cairo_line_to(cr, (c + a - b).x(), (c + a - b).y());
    cairo_line_to(cr, (c + a + b).x(), (c + a + b).y());
    cairo_line_to(cr, (c - a + b).x(), (c - a + b).y());
    cairo_close_path(cr);
    cairo_fill(cr);
  }
}

// The boxes' labels in pixel coordinates, so that text is upright: white on dark boxes.
// `centre` is the table centre's pixel.
void DrawLabels(cairo_t* cr, const std::vector<const PictureBox*>& boxes, double highest,
                const Vec2& centre, double pixels_per_m) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 13);
  for (const PictureBox* b : boxes) {
    const double x = centre.x() + b->label_at.x() * pixels_per_m;
    const double y = centre.y() - b->label_at.y() * pixels_per_m;
    cairo_text_extents_t ext;
    cairo_text_extents(cr, b->label.c_str(), &ext);
    const bool dark = b->is_target || b->supported || b->top_z / highest > 0.5;
    cairo_set_source_rgb(cr, dark ? 1 : 0, dark ? 1 : 0, dark ? 1 : 0);
    cairo_move_to(cr, x - 0.5 * ext.width - ext.x_bearing, y - 0.5 * ext.height - ext.y_bearing);
    cairo_show_text(cr, b->label.c_str());
  }
}

}  // namespace

std::string TopDownPngBytes(const TopDownPicture& picture, double pixels_per_m) {
  const Vec2 extent = picture.table_size + Vec2::Constant(2.0 * kMarginM);
  const int width = static_cast<int>(std::ceil(extent.x() * pixels_per_m));
  const int caption_px = picture.caption.empty() ? 0 : 28;
  const int height = static_cast<int>(std::ceil(extent.y() * pixels_per_m)) + caption_px;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  // Lowest first, so that what is on top is drawn on top.
  std::vector<const PictureBox*> boxes;
  double highest = 0.01;
  for (const PictureBox& b : picture.boxes) {
    boxes.push_back(&b);
    highest = std::max(highest, b.top_z);
  }
  std::stable_sort(boxes.begin(), boxes.end(),
                   [](const PictureBox* a, const PictureBox* b) { return a->top_z < b->top_z; });

  // Table frame: metres, x to the right, y up the picture, origin at the table's centre.
  const Vec2 centre(0.5 * width, 0.5 * (height - caption_px));
  cairo_save(cr);
  cairo_translate(cr, centre.x(), centre.y());
  cairo_scale(cr, pixels_per_m, -pixels_per_m);
  const double px = 1.0 / pixels_per_m;  // one pixel, in metres
  DrawTable(cr, picture.table_size);
  DrawBoxes(cr, boxes, highest, px);
  DrawOutlines(cr, picture.outlines, px);
  if (picture.arrow) DrawArrow(cr, *picture.arrow, px);
  if (picture.gripper) DrawGripper(cr, *picture.gripper, px);
  cairo_restore(cr);

  DrawLabels(cr, boxes, highest, centre, pixels_per_m);
  if (!picture.caption.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_font_size(cr, 14);
    cairo_move_to(cr, 8, height - 9);
    cairo_show_text(cr, picture.caption.c_str());
  }
  cairo_destroy(cr);
  return EncodePng(surface);
}

}  // namespace clutterpick::report
