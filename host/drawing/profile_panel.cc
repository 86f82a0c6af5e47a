// SPDX-License-Identifier: GPL-3.0-or-later
// ProfilePanel and the profile's JSON (draw.h).
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "host/drawing/draw.h"

namespace sherd {
namespace {

std::string Diameter(const char* what, const VesselEnd& e) {
  std::ostringstream s;
  s << what << " \u00d8 " << std::fixed << std::setprecision(1) << e.diameter_mm;
  if (e.uncertainty_mm >= 0.005) s << " \u00b1 " << std::setprecision(e.uncertainty_mm < 0.1 ? 2 : 1) << e.uncertainty_mm;
  s << " mm";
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

Panel ProfilePanel(const VesselProfile& p) {
  Panel panel;
  panel.title = "profile";
  const double z0 = p.bottom.z, z1 = p.top.z;
  panel.strokes.push_back({StrokeStyle::kAxis, {{0, z0 - 5}, {0, z1 + 5}}, false});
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
  // Text lines a twentieth of the height apart (the panel is drawn at any scale).
  const double line = std::max(4.0, 0.05 * (z1 - z0));
  std::ostringstream max;
  max << "max \u00d8 " << std::fixed << std::setprecision(1) << p.max_diameter_mm << " mm";
  panel.labels.push_back({{0, z1 + line * (p.rim ? 2.2 : 1.2)}, max.str(), true});
  if (p.rim) panel.labels.push_back({{0, z1 + 1.2 * line}, Diameter("rim", *p.rim), true});
  if (p.bottom.intact) panel.labels.push_back({{0, z0 - 1.6 * line}, Diameter("base", p.bottom), true});
  panel.Fit();
  // Room for the labels' width, which Fit does not know.
  const double half = std::max({panel.max.x(), -panel.min.x(), 30.0});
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
