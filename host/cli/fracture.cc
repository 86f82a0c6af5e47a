// SPDX-License-Identifier: GPL-3.0-or-later
// sherd fracture SOURCE --out DIR: a ground-truth fracture set.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "common/base/error.h"
#include "host/cli/command.h"
#include "host/synthetic/fracture.h"

namespace sherd::cli {

namespace {

void PrintSummary(const nlohmann::json& truth, const std::string& out) {
  std::cerr << "wrote " << truth["fragments"].size() << " fragments to " << out << ":";
  for (const auto& f : truth["fragments"])
    std::cerr << " " << f["name"].get<std::string>() << " (" << long(f["volume_mm3"].get<double>()) << " mm3)";
  if (!truth["dropped"].empty()) std::cerr << "  dropped: " << truth["dropped"].dump() << "\n";
  for (const auto& f : truth["intruders"])
    std::cerr << "  intruder " << f["name"].get<std::string>() << " (" << f["source"].get<std::string>() << ")";
  std::cerr << "\n";
}

}  // namespace

Runner AddFracture(CLI::App& sub) {
  struct Args {
    std::string source, out;
    FractureOptions options;
  };
  auto a = std::make_shared<Args>();
  auto& fr = a->options;
  sub.add_option("SOURCE", a->source, "closed mesh (PLY or OBJ), or builtin:amphora | sherd | stone | bowl, or a glass: builtin:wineglass | "
                 "bottle | beaker | glassbowl")->required();
  sub.add_option("--out", a->out, "directory for fragment_NN.ply, truth.json and truth/original.ply")->required();
  sub.add_option("--pieces", fr.pieces, "number of fragments")->capture_default_str();
  sub.add_option("--seed", fr.seed, "random seed (cells, roughness, poses)")->capture_default_str();
  auto* voxel = sub.add_option("--voxel", fr.voxel_mm, "grid step, mm (glass: a fifth of its wall unless given)")
                    ->capture_default_str();
  auto* rough = sub.add_option("--roughness", fr.roughness_mm,
                               "amplitude of the breaks' roughness, mm (glass: 2 unless given)")
                    ->capture_default_str();
  auto* wave = sub.add_option("--wavelength", fr.wavelength_mm,
                              "the roughness's largest scale, mm (glass: 24 unless given: cracks that meander, faces "
                              "that are smooth)")
                   ->capture_default_str();
  sub.add_option("--drop", fr.drop, "leave this many pieces out (missing pieces)")->capture_default_str();
  sub.add_option("--intruders", fr.intruders, "add this many pieces of another object")->capture_default_str();
  sub.add_option("--points", fr.points,
                 "write scanner-like point clouds instead of meshes: this many points spread over each piece")
      ->capture_default_str();
  sub.add_option("--views", fr.views, "--points: directions the pieces are seen from (partial coverage)")
      ->capture_default_str();
  sub.add_option("--noise", fr.noise_mm, "--points: noise along the normal, mm")->capture_default_str();
  sub.add_flag("--scan", fr.scan,
               "scan each piece on the virtual rig with sherd-scan and register it; the cloud is the fragment "
               "(sessions under scans/)");
  sub.add_option("--scan-views", fr.scan_views, "--scan: views over one turn (0: the rig's plan)")
      ->capture_default_str();
  sub.add_option("--scanner", fr.scanner, "--scan: the sherd-scan program (default: beside sherd, or on PATH)");
  return [a, rough, voxel, wave](const Context& ctx) {
    if (a->source.rfind("builtin:", 0) != 0 && !std::filesystem::exists(a->source))
      throw InputError(a->source + ": no such file");
    FractureOptions o = a->options;
    if (rough->count() == 0 && IsGlass(a->source)) o.roughness_mm = kGlassRoughnessMm;
    if (wave->count() == 0 && IsGlass(a->source)) o.wavelength_mm = kGlassWavelengthMm;
    if (voxel->count() == 0 && IsGlass(a->source)) o.voxel_mm = GlassVoxel(a->source);
    o.quiet = ctx.quiet;
    const auto truth = WriteFractureSet(a->source, a->out, o);
    if (!ctx.quiet) PrintSummary(truth, a->out);
    return 0;
  };
}

}  // namespace sherd::cli
