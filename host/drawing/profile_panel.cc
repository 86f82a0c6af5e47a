// SPDX-License-Identifier: GPL-3.0-or-later
// ProfilePanel and the profile's JSON (draw.h).
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "host/drawing/draw.h"

namespace sherd {
namespace {

// "rim \u00d8 52.0 \u00b1 0.1 mm", with as many decimals as a millimetre's tenth needs in the
// model's units (`tenth`).
std::string Diameter(const char* what, const VesselEnd& e, const std::string& units, double tenth) {
  const int digits = std::clamp(int(std::ceil(-std::log10(tenth))), 0, 8);
  std::ostringstream s;
  s << what << " \u00d8 " << std::fixed << std::setprecision(digits) << e.diameter_mm;
  if (e.uncertainty_mm >= 0.05 * tenth) s << " \u00b1 " << std::setprecision(digits + 1) << e.uncertainty_mm;
  s << " " << units;
  return s.str();
}

nlohmann::json EndJson(const VesselEnd& e) {
  return {{"height_mm", e.z}, {"diameter_mm", e.diameter_mm}, {"uncertainty_mm", e.uncertainty_mm}, {"intact", e.intact}};
}

nlohmann::json Curve(const std::vector<ProfilePoint>& c) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& q : c) out.push_back({q.z, q.r});
  return out;
}

}  // namespace

Panel ProfilePanel(const VesselProfile& p, const std::string& units) {
  Panel panel;
  panel.title = "profile";
  const double z0 = p.bottom.z, z1 = p.top.z, height = std::max(z1 - z0, 1e-9);
  // Sizes of the drawing's furniture, a share of the profile's height (any units); the
  // precision of the figures: a tenth of a millimetre, or a thousandth of the height.
  const double line = 0.08 * height, tenth = units == "mm" ? 0.1 : 1e-3 * height;
  panel.strokes.push_back({StrokeStyle::kAxis, {{0, z0 - line}, {0, z1 + line}}, false});
  // The section: the outer wall up, the inner wall down (a sherd's breaks close it straight).
  Stroke section{StrokeStyle::kSection, {}, true};
  for (const auto& q : p.outer) section.points.emplace_back(q.r, q.z);
  for (auto it = p.inner.rbegin(); it != p.inner.rend(); ++it) section.points.emplace_back(it->r, it->z);
  if (section.points.size() >= 3) panel.strokes.push_back(section);
  // The outside seen from the front, mirrored to the left of the axis.
  Stroke outside{StrokeStyle::kOutline, {}, false};
  for (const auto& q : p.outer) outside.points.emplace_back(-q.r, q.z);
  panel.strokes.push_back(outside);
  // Horizontal lines across the outside at the ends, as drawings close a vessel's view.
  // A broken end is left open, as a drawing shows a break.
  for (const VesselEnd* e : {&p.top, &p.bottom}) {
    if (!e->intact) continue;
    const double r = e->diameter_mm / 2;
    panel.strokes.push_back({StrokeStyle::kOutline, {{-r, e->z}, {0, e->z}}, false});
    panel.strokes.push_back({StrokeStyle::kDimension, {{0, e->z}, {r, e->z}}, false});
  }
  VesselEnd widest;
  widest.diameter_mm = p.max_diameter_mm;
  panel.labels.push_back({{0, z1 + line * (p.rim ? 2.2 : 1.2)}, Diameter("max", widest, units, tenth), true});
  if (p.rim) panel.labels.push_back({{0, z1 + 1.2 * line}, Diameter("rim", *p.rim, units, tenth), true});
  if (p.bottom.intact) panel.labels.push_back({{0, z0 - 1.6 * line}, Diameter("base", p.bottom, units, tenth), true});
  panel.Fit();
  // Room for the labels' width, which Fit does not know.
  const double half = std::max({panel.max.x(), -panel.min.x(), 0.2 * height});
  panel.min.x() = -half, panel.max.x() = half;
  return panel;
}

nlohmann::json ProfiledModel::ToJson() const {
  const VesselProfile& p = profile;
  nlohmann::json thickness = nlohmann::json::array();
  for (std::size_t i = 0; i < p.outer.size(); ++i) thickness.push_back({p.outer[i].z, p.thickness[i]});
  const Axis& a = p.fit.axis;
  nlohmann::json doc = {
      {"format", "sherd-profile/1"},
      {"units", "mm"},
      {"file", model.file.string()},
      {"spacing_mm", model.spacing_mm},
      {"of_revolution", p.fit.ok},
      {"axis",
       {{"point", {a.point.x(), a.point.y(), a.point.z()}},
        {"direction", {a.direction.x(), a.direction.y(), a.direction.z()}},
        {"uncertainty_deg", p.axis_uncertainty_deg},
        {"rms_mm", p.fit.rms_mm},
        {"inlier_share", p.fit.inlier_share}}},
      {"top", EndJson(p.top)},
      {"bottom", EndJson(p.bottom)},
      {"rim", p.rim ? EndJson(*p.rim) : nlohmann::json(nullptr)},
      {"max_diameter_mm", p.max_diameter_mm},
      {"roundness_mm", p.roundness_mm},
      {"outer", Curve(p.outer)},
      {"inner", Curve(p.inner)},
      {"thickness", thickness}};
  if (!p.fit.ok) doc["why"] = p.fit.why;
  return doc;
}

}  // namespace sherd
