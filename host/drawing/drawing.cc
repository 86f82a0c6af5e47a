// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/drawing/drawing.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "common/base/error.h"
#include "common/base/file_util.h"

namespace sherd {
namespace {

constexpr double kMargin = 15, kGap = 15, kTop = 22, kBottom = 28;  // paper mm
constexpr double kPageW = 297, kPageH = 210;                         // A4 landscape
constexpr double kPngPxPerMm = 6;
constexpr double kTextMm = 3.2;

struct Layout {
  double scale = 1, width = 0, height = 0;
  std::vector<Eigen::Vector2d> origin;  // each panel's top left on the paper
};

Layout Arrange(const Drawing& d, double scale) {
  Layout l;
  l.scale = scale;
  double x = kMargin, tallest = 0;
  for (const Panel& p : d.panels) {
    l.origin.emplace_back(x, kTop);
    x += (p.max.x() - p.min.x()) * scale + kGap;
    tallest = std::max(tallest, (p.max.y() - p.min.y()) * scale);
  }
  l.width = std::max(x - kGap + kMargin, 2 * kMargin + 60);
  l.height = kTop + tallest + kBottom;
  return l;
}

void SetStyle(cairo_t* cr, StrokeStyle s, double scale) {
  static const double dash_dot[] = {4, 1, 0.6, 1}, dashed[] = {1.2, 0.8};
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_source_rgb(cr, 0, 0, 0);
  double w = 0.25;
  switch (s) {
    case StrokeStyle::kOutline: w = 0.5; break;
    case StrokeStyle::kContour: w = 0.35; break;
    case StrokeStyle::kRidge: w = 0.25; break;
    case StrokeStyle::kValley: w = 0.25, cairo_set_source_rgb(cr, 0.3, 0.3, 0.3); break;
    case StrokeStyle::kBreak: w = 0.18, cairo_set_dash(cr, dashed, 2, 0); break;
    case StrokeStyle::kAxis: w = 0.18, cairo_set_dash(cr, dash_dot, 4, 0); break;
    case StrokeStyle::kDimension: w = 0.18; break;
    case StrokeStyle::kSection: w = 0.3; break;
  }
  (void)scale;
  cairo_set_line_width(cr, w);
}

void DrawPanel(cairo_t* cr, const Panel& p, const Eigen::Vector2d& origin, double scale) {
  auto to_paper = [&](const Eigen::Vector2d& q) {
    return Eigen::Vector2d(origin.x() + (q.x() - p.min.x()) * scale, origin.y() + (p.max.y() - q.y()) * scale);
  };
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (const Stroke& s : p.strokes) {
    if (s.points.size() < 2) continue;
    SetStyle(cr, s.style, scale);
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Eigen::Vector2d q = to_paper(s.points[i]);
      i == 0 ? cairo_move_to(cr, q.x(), q.y()) : cairo_line_to(cr, q.x(), q.y());
    }
    if (s.closed) cairo_close_path(cr);
    if (s.style == StrokeStyle::kSection) {
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_fill_preserve(cr);
    }
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  for (const auto& dot : p.stipple) {
    const Eigen::Vector2d q = to_paper(dot);
    cairo_new_sub_path(cr);
    cairo_arc(cr, q.x(), q.y(), 0.12, 0, 2 * M_PI);
  }
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, kTextMm * 0.85);
  for (const Label& l : p.labels) {
    const Eigen::Vector2d q = to_paper(l.at);
    cairo_text_extents_t e;
    cairo_text_extents(cr, l.text.c_str(), &e);
    cairo_move_to(cr, l.centred ? q.x() - e.x_advance / 2 : q.x(), q.y());
    cairo_show_text(cr, l.text.c_str());
  }
  cairo_set_font_size(cr, kTextMm);
  cairo_text_extents_t e;
  cairo_text_extents(cr, p.title.c_str(), &e);
  const double width = (p.max.x() - p.min.x()) * scale;
  cairo_move_to(cr, origin.x() + width / 2 - e.x_advance / 2, origin.y() + (p.max.y() - p.min.y()) * scale + 8);
  cairo_show_text(cr, p.title.c_str());
}

// A bar of a round length near a quarter of the first panel's width, in alternating blocks.
void DrawScaleBar(cairo_t* cr, const Layout& l, const Drawing& d) {
  const double span = d.panels.empty() ? 50 : (d.panels[0].max.x() - d.panels[0].min.x()) / 3;
  // The longest 1, 2 or 5 times a power of ten within the span.
  double length = std::pow(10.0, std::floor(std::log10(std::max(span, 1e-9))));
  for (const double f : {5.0, 2.0})
    if (f * length <= span) {
      length *= f;
      break;
    }
  const double x0 = kMargin, y0 = l.height - 12, w = length * l.scale, h = 1.5;
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_line_width(cr, 0.2);
  for (int k = 0; k < 5; ++k) {
    cairo_rectangle(cr, x0 + w * k / 5, y0, w / 5, h);
    k % 2 ? cairo_set_source_rgb(cr, 1, 1, 1) : cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_stroke(cr);
  }
  cairo_set_font_size(cr, kTextMm * 0.85);
  cairo_move_to(cr, x0, y0 + h + 4);
  cairo_show_text(cr, "0");
  const std::string end = Cat(length, " ", d.units);
  const std::string ratio = d.units == "mm" ? Cat("scale ", ScaleText(l.scale)) : Cat("lengths in ", d.units);
  cairo_move_to(cr, x0 + w - 2, y0 + h + 4);
  cairo_show_text(cr, end.c_str());
  cairo_move_to(cr, x0 + w + 12, y0 + h);
  cairo_show_text(cr, ratio.c_str());
}

void Render(cairo_t* cr, const Drawing& d, const Layout& l) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, kTextMm * 1.3);
  cairo_move_to(cr, kMargin, 12);
  cairo_show_text(cr, d.title.c_str());
  for (std::size_t i = 0; i < d.panels.size(); ++i) DrawPanel(cr, d.panels[i], l.origin[i], l.scale);
  DrawScaleBar(cr, l, d);
}

cairo_status_t Append(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

void Check(cairo_status_t status, const std::filesystem::path& out) {
  if (status != CAIRO_STATUS_SUCCESS) throw Error(Cat(out.string(), ": cannot draw: ", cairo_status_to_string(status)));
}

}  // namespace

void Panel::Fit() {
  bool any = false;
  auto add = [&](const Eigen::Vector2d& q) {
    min = any ? Eigen::Vector2d(min.cwiseMin(q)) : q;
    max = any ? Eigen::Vector2d(max.cwiseMax(q)) : q;
    any = true;
  };
  for (const auto& s : strokes)
    for (const auto& q : s.points) add(q);
  for (const auto& q : stipple) add(q);
  for (const auto& l : labels) add(l.at);  // the text itself runs into the margins
  if (!any) min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Constant(1);
}

std::string ScaleText(double scale) {
  if (scale >= 1) return Cat(std::lround(scale), ":1");
  return Cat("1:", std::lround(1 / scale));
}

double DrawingScale(const Drawing& d) {
  if (d.scale > 0) return d.scale;
  // 5, 2, 1, 0.5, 0.2, 0.1 ... times powers of ten; millimetres are drawn at 5:1 at most.
  const double top = d.units == "mm" ? 5 : 1e6;
  for (double decade = top; decade >= 1e-6; decade /= 10)
    for (const double f : {1.0, 0.4, 0.2}) {
      const double s = decade * f;
      const Layout l = Arrange(d, s);
      if (l.width <= kPageW && l.height <= kPageH) return s;
    }
  return 1e-6;
}

void WriteDrawing(const Drawing& d, const std::filesystem::path& out) {
  const std::string ext = out.extension().string();
  SHERD_CHECK_INPUT(ext == ".svg" || ext == ".pdf" || ext == ".png", out.string(),
                    ": a drawing is written as .svg, .pdf or .png");
  const Layout l = Arrange(d, DrawingScale(d));
  std::string bytes;
  const double pt = 72 / 25.4;
  Surface surface(ext == ".svg"   ? cairo_svg_surface_create_for_stream(Append, &bytes, l.width * pt, l.height * pt)
                  : ext == ".pdf" ? cairo_pdf_surface_create_for_stream(Append, &bytes, l.width * pt, l.height * pt)
                                  : cairo_image_surface_create(CAIRO_FORMAT_RGB24, int(std::ceil(l.width * kPngPxPerMm)),
                                                               int(std::ceil(l.height * kPngPxPerMm))),
                  cairo_surface_destroy);
  Check(cairo_surface_status(surface.get()), out);
  {
    Context cr(cairo_create(surface.get()), cairo_destroy);
    cairo_scale(cr.get(), ext == ".png" ? kPngPxPerMm : pt, ext == ".png" ? kPngPxPerMm : pt);
    Render(cr.get(), d, l);
    Check(cairo_status(cr.get()), out);
  }
  if (ext == ".png") Check(cairo_surface_write_to_png_stream(surface.get(), Append, &bytes), out);
  cairo_surface_finish(surface.get());
  Check(cairo_surface_status(surface.get()), out);
  WriteFileAtomically(out, bytes);
}

}  // namespace sherd
