// SPDX-License-Identifier: GPL-3.0-or-later
// sherd register SESSION [SESSION] --out MODEL.ply: a scan's views into one model.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/registration/register.h"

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

}  // namespace

Runner AddRegister(CLI::App& sub) {
  struct Args {
    std::vector<std::string> sessions;
    std::string out, mesh, mesher = "screened";
    RegisterOptions options;
  };
  auto a = std::make_shared<Args>();
  auto& rg = a->options;
  sub.add_option("SESSION", a->sessions,
                 "scan session directory (written by sherd-scan); a second session of the same object (flipped) "
                 "is joined to the first")
      ->required()
      ->expected(1, 2)
      ->check(CLI::ExistingDirectory);
  sub.add_option("--out", a->out, "model PLY to write (the report goes beside it as .json)")->required();
  sub.add_option("--neighbours", rg.multiview.neighbours, "register each view to the next N views")
      ->capture_default_str();
  sub.add_option("--sample", rg.multiview.sample_mm, "ICP source sampling cell, mm")->capture_default_str();
  sub.add_option("--cell", rg.fusion.cell_mm, "fusion cell, mm")->capture_default_str();
  sub.add_option("--mesh", a->mesh, "also write a watertight mesh of the model (Poisson; .ply, .stl or .obj)");
  sub.add_option("--mesher", a->mesher,
                 "screened: screened Poisson on grids, marching tetrahedra; cgal: CGAL's Poisson, Delaunay refinement")
      ->check(CLI::IsMember({"screened", "cgal"}))
      ->capture_default_str();
  sub.add_option("--voxel", rg.poisson.screened.voxel_mm, "screened mesher: grid step, mm")->capture_default_str();
  return [a](const Context& ctx) {
    RegisterOptions o = a->options;
    o.quiet = ctx.quiet;
    o.mesh = a->mesh;
    o.poisson.method = PoissonMethodFromName(a->mesher);
    const auto r = RegisterSessions({a->sessions.begin(), a->sessions.end()}, a->out, o);
    if (!ctx.quiet) PrintSummary(r.ToJson(), a->out, a->mesh);
    return 0;
  };
}

}  // namespace sherd::cli
