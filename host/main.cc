// SPDX-License-Identifier: GPL-3.0-or-later
// sherd: the host tool.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <iostream>

#include "common/error.h"
#include "common/main_guard.h"
#include "common/denoise_pipeline.h"
#include "common/obj.h"
#include "common/ply.h"
#include "host/align.h"
#include "host/evaluate.h"
#include "host/fracture.h"
#include "host/splice.h"
#include "host/register.h"
#include "host/decode.h"
#include "host/info.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"sherd: turn scan sessions into models and reassemble broken relics"};
  app.require_subcommand(1);
  app.fallthrough();
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "no progress output");

  auto* info = app.add_subcommand("info", "print what a PLY or OBJ file holds (elements, properties, bounding box)");
  std::vector<std::string> files;
  bool as_json = false;
  sherd::InfoOptions io;
  info->add_option("FILE", files, "PLY or OBJ files")->required()->check(CLI::ExistingFile);
  info->add_flag("--json", as_json, "print JSON instead of text");
  info->add_flag("--drop-nonfinite", io.drop_nonfinite, "drop points with NaN or infinite values instead of failing");

  auto* decode = app.add_subcommand("decode", "decode a raw capture folder (raw/NNN of a session) into a partial cloud");
  std::string raw_dir, calibration, out;
  int camera = 0;
  decode->add_option("RAW_DIR", raw_dir, "folder with patterns.json and the frames")->required()->check(CLI::ExistingDirectory);
  decode->add_option("--calibration", calibration, "calibration.json of the rig")->required()->check(CLI::ExistingFile);
  decode->add_option("--out", out, "PLY file to write")->required();
  decode->add_option("--camera", camera, "camera index in the calibration")->capture_default_str();

  auto* align = app.add_subcommand("align", "register one cloud onto another (point-to-plane ICP)");
  std::string al_src, al_tgt, al_init, al_out, kernel = "tukey";
  sherd::IcpOptions icp;
  align->add_option("SRC", al_src, "PLY or OBJ cloud to move")->required()->check(CLI::ExistingFile);
  align->add_option("TGT", al_tgt, "PLY or OBJ cloud to move it onto (normals estimated if absent)")
      ->required()
      ->check(CLI::ExistingFile);
  align->add_option("--init", al_init, "initial target_from_source (a transform JSON file)")->check(CLI::ExistingFile);
  align->add_option("--out", al_out, "transform JSON file to write")->required();
  align->add_option("--max-distance", icp.max_correspondence_mm, "pairs farther apart are ignored, mm")
      ->capture_default_str();
  align->add_option("--kernel", kernel, "robust kernel: tukey | huber | l2")
      ->check(CLI::IsMember({"tukey", "huber", "l2"}))
      ->capture_default_str();
  align->add_option("--kernel-scale", icp.kernel_scale_mm, "kernel scale on the point-to-plane residual, mm")
      ->capture_default_str();
  align->add_option("--iterations", icp.max_iterations, "at most this many iterations")->capture_default_str();

  auto* denoise = app.add_subcommand("denoise", "remove outliers from a point cloud");
  std::string dn_in, dn_out, method = "statistical";
  sherd::DenoiseStep step;
  auto& sor = step.statistical;
  auto& ror = step.radius;
  auto& com = step.components;
  auto& km = step.kmeans;
  denoise->add_option("IN", dn_in, "PLY or OBJ point cloud")->required()->check(CLI::ExistingFile);
  denoise->add_option("--out", dn_out, "PLY file to write")->required();
  denoise->add_option("--method", method, "statistical | radius | components | kmeans (paper 000, §3.4)")
      ->check(CLI::IsMember({"statistical", "radius", "components", "kmeans"}))
      ->capture_default_str();
  denoise->add_option("--k", sor.k, "statistical: neighbours")->capture_default_str();
  denoise->add_option("--std-ratio", sor.std_ratio, "statistical: standard deviations")->capture_default_str();
  std::optional<double> radius;
  denoise->add_option("--radius", radius, "radius / components: radius in mm (default 1.0 / 1.5)");
  denoise->add_option("--min-neighbors", ror.min_neighbors, "radius: neighbours needed")->capture_default_str();
  denoise->add_option("--min-size", com.min_size, "components: smallest group kept")->capture_default_str();
  denoise->add_option("--kr", km.k_r, "kmeans: K_r, the distance cut in mean distances to the centre")
      ->capture_default_str();
  denoise->add_option("--layer-points", km.points_per_layer, "kmeans: points per layer")->capture_default_str();

  auto* reg = app.add_subcommand("register", "register a scan session's views and fuse them into one model");
  std::vector<std::string> rg_sessions;
  std::string rg_out;
  sherd::RegisterOptions rg;
  reg->add_option("SESSION", rg_sessions,
                  "scan session directory (written by sherd-scan); a second session of the same object (flipped) "
                  "is joined to the first")
      ->required()
      ->expected(1, 2)
      ->check(CLI::ExistingDirectory);
  reg->add_option("--out", rg_out, "model PLY to write (the report goes beside it as .json)")->required();
  reg->add_option("--neighbours", rg.multiview.neighbours, "register each view to the next N views")
      ->capture_default_str();
  reg->add_option("--sample", rg.multiview.sample_mm, "ICP source sampling cell, mm")->capture_default_str();
  reg->add_option("--cell", rg.fusion.cell_mm, "fusion cell, mm")->capture_default_str();
  std::string rg_mesh;
  reg->add_option("--mesh", rg_mesh, "also write a watertight mesh of the model (Poisson; .ply, .stl or .obj)");
  std::string rg_mesher = "screened";
  reg->add_option("--mesher", rg_mesher,
                  "screened: screened Poisson on grids, marching tetrahedra; cgal: CGAL's Poisson, Delaunay refinement")
      ->check(CLI::IsMember({"screened", "cgal"}))
      ->capture_default_str();
  reg->add_option("--voxel", rg.poisson.screened.voxel_mm, "screened mesher: grid step, mm")->capture_default_str();

  auto* frac = app.add_subcommand("fracture", "break a solid into a ground-truth set of fragments under random poses");
  std::string fr_source, fr_out;
  sherd::FractureOptions fr;
  frac->add_option("SOURCE", fr_source, "closed mesh (PLY or OBJ) or builtin:amphora | builtin:sherd")->required();
  frac->add_option("--out", fr_out, "directory for fragment_NN.ply, truth.json and truth/original.ply")->required();
  frac->add_option("--pieces", fr.pieces, "number of fragments")->capture_default_str();
  frac->add_option("--seed", fr.seed, "random seed (cells, roughness, poses)")->capture_default_str();
  frac->add_option("--voxel", fr.voxel_mm, "grid step, mm")->capture_default_str();
  frac->add_option("--roughness", fr.roughness_mm, "amplitude of the breaks' roughness, mm")->capture_default_str();
  frac->add_option("--drop", fr.drop, "leave this many pieces out (missing pieces)")->capture_default_str();
  frac->add_option("--intruders", fr.intruders, "add this many pieces of another object")->capture_default_str();
  frac->add_option("--points", fr.points,
                   "write scanner-like point clouds instead of meshes: this many points spread over each piece")
      ->capture_default_str();
  frac->add_option("--views", fr.views, "--points: directions the pieces are seen from (partial coverage)")
      ->capture_default_str();
  frac->add_option("--noise", fr.noise_mm, "--points: noise along the normal, mm")->capture_default_str();
  frac->add_flag("--scan", fr.scan,
                 "scan each piece on the virtual rig with sherd-scan and register it; the cloud is the fragment "
                 "(sessions under scans/)");
  frac->add_option("--scan-views", fr.scan_views, "--scan: views over one turn (0: the rig's plan)")
      ->capture_default_str();
  frac->add_option("--scanner", fr.scanner, "--scan: the sherd-scan program (default: beside sherd, or on PATH)");

  auto* splice = app.add_subcommand("splice", "reassemble the fragments of a broken object");
  std::vector<std::string> sp_in;
  std::string sp_out, sp_kind = "ppf";
  sherd::SpliceOptions sp;
  splice->add_option("FRAGMENT", sp_in, "fragment files (PLY or OBJ meshes or point clouds), or directories of them")
      ->required();
  splice->add_option("--out", sp_out, "directory for assembly.json, assembled.ply and report.html")->required();
  splice->add_option("--spacing", sp.spacing_mm, "sample spacing, mm (0: about --points per fragment)")->capture_default_str();
  splice->add_option("--points", sp.points_per_fragment, "sample points per fragment, on average")->capture_default_str();
  splice
      ->add_option(
          "--small-points", sp.small_points,
          "fewer sample points per fragment than this, on average: sample again at 0.8 x the spacing (0: never)")
      ->capture_default_str();
  splice->add_option("--kind", sp_kind, "match kind: ppf (point pair features) | fpfh | curvature (paper 000's principal curvatures)")
      ->check(CLI::IsMember({"ppf", "fpfh", "curvature"}))
      ->capture_default_str();
  splice->add_option("--min-contact", sp.match.min_contact_share,
                     "a credible match touches over this share of the smaller fracture area")
      ->capture_default_str();
  splice->add_flag("!--no-gap-fill", sp.assembly.fill_gaps,
                   "do not match the pieces left out against the assembled groups' open breaks");
  splice->add_flag("!--no-group-join", sp.assembly.join_groups,
                   "do not match the assembled groups against each other as wholes");
  splice->add_flag("!--no-report", sp.report, "do not write report.html");

  auto* eval = app.add_subcommand("evaluate", "compare an assembly with the truth of a fracture set");
  std::string ev_assembly, ev_truth;
  sherd::EvaluateOptions ev;
  bool ev_json = false;
  eval->add_option("ASSEMBLY", ev_assembly, "assembly.json written by sherd splice")->required()->check(CLI::ExistingFile);
  eval->add_option("--truth", ev_truth, "truth.json written by sherd fracture")->required()->check(CLI::ExistingFile);
  eval->add_option("--part-threshold", ev.part_threshold_mm,
                   "part accuracy's chamfer threshold, mm (0: 1 % of the object's diagonal)")
      ->capture_default_str();
  eval->add_flag("--json", ev_json, "print JSON instead of text");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (*info) {
    for (const auto& f : files) {
      const auto j = sherd::FileInfo(f, io);
      std::cout << (as_json ? j.dump(2) + "\n" : sherd::FormatInfo(j));
    }
    return 0;
  }
  if (*align) {
    icp.kernel = kernel == "l2" ? sherd::RobustKernel::kL2
                 : kernel == "huber" ? sherd::RobustKernel::kHuber
                                     : sherd::RobustKernel::kTukey;
    const sherd::Rigid3d init = al_init.empty() ? sherd::Rigid3d::Identity() : sherd::ReadTransformFile(al_init);
    const auto r = sherd::AlignFiles(al_src, al_tgt, init, icp, al_out);
    if (!quiet)
      std::cerr << "wrote " << al_out << ": " << r["iterations"] << " iterations, fitness " << r["fitness"].get<double>()
                << ", RMSE " << r["rmse_mm"].get<double>() << " mm" << (r["converged"].get<bool>() ? "" : " (not converged)")
                << "\n";
    return 0;
  }
  if (*reg) {
    rg.quiet = quiet;
    rg.mesh = rg_mesh;
    rg.poisson.method = sherd::PoissonMethodFromName(rg_mesher);
    const auto r = sherd::RegisterSessions({rg_sessions.begin(), rg_sessions.end()}, rg_out, rg);
    if (!quiet) {
      std::cerr << "wrote " << rg_out << ": " << r["fusion"]["points"] << " points in " << r["seconds"].get<double>()
                << " s\n";
      for (const auto& s : r["sessions"]) {
        std::cerr << "  " << s["dir"].get<std::string>() << ": " << s["views"].size() << " views";
        if (s.contains("truth"))
          std::cerr << "; against the truth: max rotation error " << s["truth"]["max_rotation_error_deg"].get<double>()
                    << " deg, max translation error " << s["truth"]["max_translation_error_mm"].get<double>() << " mm";
        std::cerr << "\n";
      }
      if (r.contains("mesh"))
        std::cerr << "wrote " << rg_mesh << ": " << r["mesh"]["triangles"] << " triangles\n";
      if (r.contains("join"))
        std::cerr << "  joined: " << r["join"]["global"]["inliers"] << " RANSAC inliers, ICP RMSE "
                  << r["join"]["icp"]["rmse_mm"].get<double>() << " mm\n";
    }
    return 0;
  }
  if (*frac) {
    if (fr_source.rfind("builtin:", 0) != 0 && !std::filesystem::exists(fr_source))
      throw sherd::InputError(fr_source + ": no such file");
    fr.quiet = quiet;
    const auto truth = sherd::WriteFractureSet(fr_source, fr_out, fr);
    if (!quiet) {
      std::cerr << "wrote " << truth["fragments"].size() << " fragments to " << fr_out << ":";
      for (const auto& f : truth["fragments"])
        std::cerr << " " << f["name"].get<std::string>() << " (" << long(f["volume_mm3"].get<double>()) << " mm3)";
      if (!truth["dropped"].empty()) std::cerr << "  dropped: " << truth["dropped"].dump() << "\n";
      for (const auto& f : truth["intruders"]) std::cerr << "  intruder " << f["name"].get<std::string>() << " (" << f["source"].get<std::string>() << ")";
      std::cerr << "\n";
    }
    return 0;
  }
  if (*splice) {
    sp.match.kind = sherd::ParseMatchKind(sp_kind);
    const auto r = sherd::Splice(sherd::ExpandFragmentPaths(sp_in), sp);
    const auto doc = sherd::WriteSplice(r, sp_out, sp);
    if (!quiet) {
      int placed = 0;
      for (int c : r.assembly.component) placed += c >= 0;
      std::cerr << "wrote " << sp_out << ": " << placed << " of " << r.fragments.size() << " fragments placed in "
                << r.assembly.components << " component(s)";
      if (!doc["excluded"].empty()) std::cerr << "; excluded: " << doc["excluded"].dump();
      std::cerr << " (" << r.seconds_analysis + r.seconds_matching + r.seconds_assembly << " s)\n";
    }
    return 0;
  }
  if (*eval) {
    const auto e = sherd::EvaluateAssembly(ev_assembly, ev_truth, ev);
    if (ev_json) {
      std::cout << e.dump(2) << "\n";
    } else {
      std::printf("placed %d of %d fragments\n", e["placed"].get<int>(), e["fragments"].get<int>());
      std::printf("rotation RMSE      %.4f deg\ntranslation RMSE   %.4f mm\n", e["rotation_rmse_deg"].get<double>(),
                  e["translation_rmse_mm"].get<double>());
      std::printf("part accuracy      %.1f %% (chamfer < %.3f mm)\n", 100 * e["part_accuracy"].get<double>(),
                  e["part_threshold_mm"].get<double>());
      std::printf("shape chamfer      %.4f mm\nsplicing error     %.4f mm (mean, points on the breaks)\n",
                  e["shape_chamfer_mm"].get<double>(), e["splicing_error_mm"].get<double>());
      std::printf("adjacency          precision %.3f, recall %.3f\n", e["adjacency_precision"].get<double>(),
                  e["adjacency_recall"].get<double>());
      std::printf("retrieval mAP      %.3f (k-means curvature words: %.3f)\n", e["retrieval_map"].get<double>(),
                  e["retrieval_map_kmeans"].get<double>());
      std::printf("intruders          %d of %d excluded; true fragments excluded: %d\n",
                  e["intruders_excluded"].get<int>(), e["intruders"].get<int>(), e["true_fragments_excluded"].get<int>());
    }
    return 0;
  }
  if (*denoise) {
    const sherd::PointCloud cloud = sherd::ReadPointCloud(dn_in);
    if (radius) ror.radius_mm = com.radius_mm = *radius;
    step.method = sherd::ParseMethod(method);
    const auto keep = sherd::DenoiseKeep(cloud, {step});
    const sherd::PointCloud kept = sherd::Select(cloud, keep);
    sherd::WritePly(dn_out, kept);
    if (!quiet) std::cerr << "wrote " << dn_out << ": kept " << kept.size() << " of " << cloud.size() << " points\n";
    return 0;
  }
  if (*decode) {
    const auto r = sherd::DecodeRawFolder(raw_dir, calibration, out, camera);
    if (!quiet)
      std::cerr << "wrote " << out << ": " << r["points"] << " points (camera noise " << r["noise_dn"].get<double>()
                << " grey levels)\n";
    return 0;
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return sherd::GuardedMain("sherd", [&] { return Run(argc, argv); });
}
