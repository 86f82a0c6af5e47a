// SPDX-License-Identifier: GPL-3.0-or-later
// sherd draw MODEL --out drawing.svg: feature lines in orthographic views.
// sherd profile MODEL --out profile.svg: a vessel's or a sherd's profile, with its JSON.
#include <iostream>
#include <memory>
#include <string>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "host/cli/command.h"
#include "host/drawing/draw.h"

namespace sherd::cli {
namespace {

namespace fs = std::filesystem;

// "1:2" is 0.5 paper mm per object mm, "2:1" is 2; "auto" is 0.
double ParseScale(const std::string& s) {
  if (s == "auto") return 0;
  const auto colon = s.find(':');
  SHERD_CHECK_INPUT(colon != std::string::npos, "--scale: '", s, "' is not A:B (1:2, 1:1, 2:1) or auto");
  try {
    const double a = std::stod(s.substr(0, colon)), b = std::stod(s.substr(colon + 1));
    SHERD_CHECK_INPUT(a > 0 && b > 0, "--scale: '", s, "' must be two positive numbers");
    return a / b;
  } catch (const std::logic_error&) {
    throw InputError(Cat("--scale: '", s, "' is not A:B (1:2, 1:1, 2:1) or auto"));
  }
}

void AddModelOptions(CLI::App& sub, ModelOptions* m, bool* no_breaks) {
  sub.add_option("--spacing", m->spacing_mm, "sample spacing in the model's units (0: its own, coarsened to --max-points)")
      ->capture_default_str();
  sub.add_option("--max-points", m->max_points, "most points the model is sampled to")->capture_default_str();
  sub.add_flag("--no-breaks", *no_breaks, "do not look for break faces (a whole object)");
}

// The drawing, and beside an SVG or a PDF its PNG preview.
void WriteWithPreview(const Drawing& d, const fs::path& out, const Context& ctx) {
  WriteDrawing(d, out);
  if (!ctx.quiet) std::cerr << "wrote " << out.string() << " (scale " << ScaleText(DrawingScale(d)) << ")\n";
  if (out.extension() == ".png") return;
  fs::path preview = out;
  preview.replace_extension(".png");
  WriteDrawing(d, preview);
  if (!ctx.quiet) std::cerr << "wrote " << preview.string() << "\n";
}

}  // namespace

Runner AddDraw(CLI::App& sub) {
  struct Args {
    std::string in, out, json, views = "front,side,top", scale = "auto";
    DrawOptions o;
    bool no_breaks = false;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("MODEL", a->in, "PLY or OBJ: a mesh or a cloud, a whole object, a fragment, an assembled.ply")
      ->required()
      ->check(CLI::ExistingFile);
  sub.add_option("--out", a->out, "drawing to write: .svg, .pdf or .png (an SVG or PDF gets a PNG preview beside it)")
      ->required();
  sub.add_option("--json", a->json, "also write what was found (lines, lengths, times) as JSON");
  sub.add_option("--views", a->views, "comma-separated: front, side, top")->capture_default_str();
  sub.add_option("--scale", a->scale, "paper to object, 1:2, 1:1, 2:1 ..., or auto (fits A4 landscape)")
      ->capture_default_str();
  sub.add_option("--min-turn", a->o.lines.min_turn_deg, "weakest crease drawn: its turn over the fit's radius (deg)")
      ->capture_default_str();
  sub.add_option("--radius", a->o.lines.radius, "curvature fit radius, in sample spacings")->capture_default_str();
  sub.add_option("--min-length", a->o.lines.min_length, "shortest line drawn, in sample spacings")->capture_default_str();
  sub.add_option("--min-contour", a->o.view.min_size, "smallest hole and shortest contour drawn, in sample spacings")
      ->capture_default_str();
  AddModelOptions(sub, &a->o.model, &a->no_breaks);
  return [a](const Context& ctx) {
    DrawOptions o = a->o;
    o.model.breaks = !a->no_breaks;
    o.scale = ParseScale(a->scale);
    o.views.clear();
    std::stringstream list(a->views);
    for (std::string v; std::getline(list, v, ',');) o.views.push_back(v);
    o.Check();
    SHERD_CHECK_INPUT(fs::path(a->out).has_extension(), a->out, ": give the drawing an extension (.svg, .pdf, .png)");
    const DrawnModel d = DrawModel(a->in, o);
    WriteWithPreview(d.drawing, a->out, ctx);
    const nlohmann::json summary = d.ToJson();
    if (!a->json.empty()) WriteFileAtomically(a->json, summary.dump(2) + "\n");
    if (!ctx.quiet) std::cerr << summary["points"] << " points, lines: " << summary["lines"].dump() << "\n";
    return 0;
  };
}

Runner AddProfile(CLI::App& sub) {
  struct Args {
    std::string in, out, json;
    ModelOptions model;
    ProfileOptions o;
    bool no_breaks = false;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("MODEL", a->in, "PLY or OBJ: a vessel, a sherd of one, or an assembled.ply")
      ->required()
      ->check(CLI::ExistingFile);
  sub.add_option("--out", a->out, "drawing to write: .svg, .pdf or .png; the profile's JSON goes beside it")->required();
  sub.add_option("--json", a->json, "where the JSON goes instead (sherd-profile/1)");
  sub.add_option("--bootstrap", a->o.bootstrap, "resamplings for the uncertainties")->capture_default_str();
  sub.add_option("--bin", a->o.bin_mm, "profile step along the axis, mm (0: twice the spacing)")->capture_default_str();
  AddModelOptions(sub, &a->model, &a->no_breaks);
  return [a](const Context& ctx) {
    ModelOptions m = a->model;
    m.breaks = !a->no_breaks;
    SHERD_CHECK_INPUT(fs::path(a->out).has_extension(), a->out, ": give the drawing an extension (.svg, .pdf, .png)");
    const ProfiledModel p = ProfileModel(a->in, m, a->o);
    fs::path json = a->json.empty() ? fs::path(a->out).replace_extension(".json") : fs::path(a->json);
    const nlohmann::json doc = p.ToJson();
    WriteFileAtomically(json, doc.dump(2) + "\n");
    if (!p.profile.fit.ok) {
      std::cerr << "sherd profile: " << a->in << ": " << p.profile.fit.why << " (wrote " << json.string() << ")\n";
      return 1;
    }
    WriteWithPreview(p.drawing, a->out, ctx);
    if (!ctx.quiet) {
      std::cerr << "wrote " << json.string() << "\n";
      if (p.profile.rim)
        std::cerr << "rim diameter " << p.profile.rim->diameter_mm << " +- " << p.profile.rim->uncertainty_mm << " "
                  << p.drawing.units << ", ";
      std::cerr << "axis +- " << p.profile.axis_uncertainty_deg << " deg\n";
    }
    return 0;
  };
}

}  // namespace sherd::cli
