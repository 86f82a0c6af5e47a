// SPDX-License-Identifier: GPL-3.0-or-later
// sherd register SESSION [SESSION] --out MODEL.ply: a scan's views into one model;
// sherd register SCAN SCAN ... --out MODEL.ply: scans of any scanner, with no prior.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/registration/register_scans.h"

namespace sherd::cli {

namespace {

void PrintSummary(const nlohmann::json& r, const std::string& out, const std::string& mesh) {
  std::cerr << "wrote " << out << ": " << r["fusion"]["points"] << " points in " << r["seconds"].get<double>() << " s\n";
  for (const auto& s : r["sessions"]) {
    std::cerr << "  " << s["dir"].get<std::string>() << ": " << s["views"].size() << " views";
    if (s.contains("truth"))
      std::cerr << "; against the truth: max rotation error " << s["truth"]["max_rotation_error_deg"].get<double>()
                << " deg, max translation error " << s["truth"]["max_translation_error_mm"].get<double>() << " mm";
    std::cerr << "\n";
  }
  if (r.contains("mesh")) std::cerr << "wrote " << mesh << ": " << r["mesh"]["triangles"] << " triangles\n";
  if (r.contains("join"))
    std::cerr << "  joined: " << r["join"]["global"]["inliers"] << " RANSAC inliers, ICP RMSE "
              << r["join"]["icp"]["rmse_mm"].get<double>() << " mm\n";
}

void PrintScansSummary(const ScanRegistrationReport& r, const std::string& out) {
  std::cerr << "wrote " << out << ": " << r.fusion.output_points << " points from " << r.placed() << " of "
            << r.inputs.size() << " scans in " << r.seconds << " s\n";
  for (std::size_t k = 0; k < r.inputs.size(); ++k)
    if (r.inputs[k].units.automatic && r.inputs[k].units.name != "mm")
      std::cerr << "  " << r.inputs[k].path.string() << ": read in " << r.inputs[k].units.name << " (" << r.inputs[k].units.why << ")\n";
  for (std::size_t k = 0; k < r.inputs.size(); ++k)
    if (!r.multiway.placed[k]) std::cerr << "  not placed: " << r.inputs[k].path.string() << ": " << r.multiway.why_not[k] << "\n";
  if (r.mesh) std::cerr << "wrote " << r.mesh->file.string() << ": " << r.mesh->triangles << " triangles\n";
}

// Sessions alone (one, or two of one object) keep the session workflow and its report.
bool SessionsOnly(const std::vector<std::string>& inputs, const ScanFileOptions& f) {
  if (inputs.size() > 2 || !f.poses.empty() || f.multiway.turntable_deg > 0) return false;
  for (const auto& i : inputs)
    if (!std::filesystem::is_directory(i)) return false;
  return true;
}

}  // namespace

Runner AddRegister(CLI::App& sub) {
  struct Args {
    std::vector<std::string> inputs;
    std::string out, mesh, mesher = "screened", poses;
    RegisterOptions options;
    ScanFileOptions scans;
  };
  auto a = std::make_shared<Args>();
  auto& rg = a->options;
  sub.add_option("INPUT", a->inputs,
                 "a scan session directory (written by sherd-scan), with a second session of the same object "
                 "(flipped) joined to it; or scan files (PLY or OBJ, each in its own frame, any order, no prior), "
                 "among which a session may stand")
      ->required()
      ->expected(1, -1)
      ->check(CLI::ExistingPath);
  sub.add_option("--out", a->out, "model PLY to write (the report goes beside it as .json)")->required();
  sub.add_option("--neighbours", rg.multiview.neighbours, "register each view to the next N views")
      ->capture_default_str();
  sub.add_option("--sample", rg.multiview.sample_mm, "ICP source sampling cell, mm")->capture_default_str();
  auto* cell = sub.add_option("--cell", rg.fusion.cell_mm, "fusion cell, mm (scans: two point spacings)")->capture_default_str();
  auto& sc = a->scans;
  sub.add_option("--units", sc.units, "scan files' length unit: mm, cm, m, or auto (from their size)")
      ->check(CLI::IsMember({"auto", "mm", "cm", "m"}))
      ->capture_default_str();
  sub.add_option("--poses", a->poses, "scans: initial poses (a registration report, or an array of transforms)")
      ->check(CLI::ExistingFile);
  sub.add_option("--turntable", sc.multiway.turntable_deg, "scans: views taken in order around an axis, this many degrees apart");
  sub.add_option("--min-overlap", sc.multiway.min_overlap, "scans: a pair overlaps at least this share to be an edge")
      ->capture_default_str();
  sub.add_option("--mesh", a->mesh, "also write a watertight mesh of the model (Poisson; .ply, .stl or .obj)");
  sub.add_option("--mesher", a->mesher,
                 "screened: screened Poisson on grids, marching tetrahedra; cgal: CGAL's Poisson, Delaunay refinement")
      ->check(CLI::IsMember({"screened", "cgal"}))
      ->capture_default_str();
  sub.add_option("--voxel", rg.poisson.screened.voxel_mm, "screened mesher: grid step, mm")->capture_default_str();
  return [a, cell](const Context& ctx) {
    RegisterOptions o = a->options;
    o.quiet = ctx.quiet;
    o.mesh = a->mesh;
    o.poisson.method = PoissonMethodFromName(a->mesher);
    ScanFileOptions f = a->scans;
    f.poses = a->poses;
    if (!SessionsOnly(a->inputs, f)) {
      if (cell->count() == 0) o.fusion.cell_mm = 0;  // from the scans' spacing
      const auto r = RegisterScanFiles({a->inputs.begin(), a->inputs.end()}, a->out, o, f);
      if (!ctx.quiet) PrintScansSummary(r, a->out);
      return r.placed() >= 2 ? 0 : 1;
    }
    const auto r = RegisterSessions({a->inputs.begin(), a->inputs.end()}, a->out, o);
    if (!ctx.quiet) PrintSummary(r.ToJson(), a->out, a->mesh);
    return 0;
  };
}

}  // namespace sherd::cli
