// SPDX-License-Identifier: GPL-3.0-or-later
// Splicing speed and accuracy: the amphora broken into 4, 7 and 10 pieces, each given as a
// scanner-like cloud of about 300 000 points (seen from many sides, 0.03 mm noise), and the
// same pieces as clean meshes. Time from reading the files to the assembly, against the
// times paper 000 reports (Table 3: 39.3 s for 4 fragments of 141 k points, 98.8 s for 5 of
// 419 k, 75.9 s for 7 of 302 k).
// Then real sets, with the defaults: Breaking Bad's wine-glass and bottle pairs in their own
// units, the cake of Huang et al. (eight real pieces moved apart by `sherd puzzle`), and
// twelve and twenty real-sized pieces that match nothing (one piece each of as many breaks).
// Then a 10-shard glass bottle by each path (paper 001).
// `splice_bench --growth` prints instead how the time grows with the pieces (4 to 40) and
// the points per piece. Not a test: the tests check correctness, this prints figures.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/base/memory.h"
#include "bench_util.h"
#include "common/base/error.h"
#include "common/base/json_util.h"
#include "common/geometry/transform.h"
#include "host/splicing/splice.h"
#include "host/synthetic/evaluate.h"
#include "host/synthetic/fracture.h"
#include "host/synthetic/puzzle.h"

namespace fs = std::filesystem;
using namespace sherd;
using nlohmann::json;

namespace {

Rigid3d Solution(const fs::path& data) {
  const json solution = ReadJsonFile(data / "solution.json");
  Eigen::Matrix4d t;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) t(i, j) = solution["T"][std::size_t(i)][std::size_t(j)].get<double>();
  return Rigid3d(t);
}

// A Breaking Bad pair's truth as a fracture set's: obj1 where it is, obj2 by T^-1 (T moved
// it from obj1's frame into its file's).
fs::path PairTruth(const fs::path& data, const fs::path& dir) {
  const Rigid3d t = Solution(data);
  json fragments = json::array();
  for (const char* name : {"obj1_challenge", "obj2_challenge"})
    fragments.push_back({{"file", (data / (std::string(name) + ".ply")).string()},
                         {"name", name},
                         {"original_from_fragment",
                          TransformToJson(name[3] == '1' ? Rigid3d::Identity() : t.inverse())},
                         {"neighbours", {name[3] == '1' ? "obj2_challenge" : "obj1_challenge"}}});
  fs::create_directories(dir);
  std::ofstream(dir / "truth.json") << json{{"format", "sherd-fracture/1"}, {"fragments", fragments}}.dump(2);
  return dir / "truth.json";
}


// The peer on a pair: Open3D's FPFH + RANSAC + ICP at twice Sherd's spacing, its pose
// against the truth (T is obj2_from_obj1), and its time over Sherd's.
void PeerRow(const fs::path& data, const fs::path& dir, double spacing, double sherd_seconds) {
  const fs::path out = dir / "o3d.txt";
  const std::string said = bench::Capture("/usr/bin/python3 " + std::string(SHERD_BENCH_DIR) + "/peers/open3d_pair.py " +
                                          (data / "obj1_challenge.ply").string() + " " +
                                          (data / "obj2_challenge.ply").string() + " " + Cat(2 * spacing) + " " +
                                          out.string() + " 2>/dev/null");
  if (said.rfind("pair", 0) != 0) {
    std::printf("  (Open3D did not run: install python3-open3d for its row)\n");
    return;
  }
  std::ifstream f(out);
  double seconds = 0;
  std::array<double, 16> m{};
  f >> seconds;
  for (auto& v : m) f >> v;
  const Rigid3d err = Solution(data).inverse() * RigidFromRowMajor(m, "Open3D's pose");
  std::printf("  Open3D (FPFH + RANSAC + ICP): rotation error %.3f deg, %.2f s (%.2fx Sherd's time)\n",
              RotationAngle(err) * 180 / M_PI, seconds, seconds / sherd_seconds);
}

// Splices `files` with the defaults and prints a row (truth: a fracture set's, or none);
// returns the time.
double RealRow(const char* name, const std::vector<fs::path>& files, const fs::path& out, const fs::path& truth) {
  const auto t0 = std::chrono::steady_clock::now();
  const SpliceResult r = Splice(files);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  SpliceOptions quiet;
  quiet.report = false;
  WriteSplice(r, out, quiet);
  int placed = 0;
  for (int c : r.assembly.component) placed += c >= 0;
  std::printf("%-22s %3zu %-5s %9.5f %7.2f %7.2f %7.2f %7.2f %4d/%-3zu", name, files.size(), r.units.c_str(),
              r.fragments.front().spacing_mm, r.seconds_analysis, r.seconds_matching, r.seconds_assembly, total, placed,
              files.size());
  if (truth.empty()) {
    std::printf(" %9s %9s %10s\n", "-", "-", "-");
    return total;
  }
  const auto e = EvaluateAssembly(out / "assembly.json", truth);
  std::printf(" %9.4f %9.6f %9.0f%%\n", e.rotation_rmse_deg, e.translation_rmse_mm, 100 * e.part_accuracy);
  return total;
}

void RealSets(const fs::path& root) {
  const fs::path data = SHERD_DATA;
  std::printf("\n%-22s %3s %-5s %9s %7s %7s %7s %7s %8s %9s %9s %10s\n", "real set", "n", "units", "spacing", "read+",
              "match", "assemble", "total", "placed", "rot RMSE", "trans RMSE", "part acc");
  for (const char* pair : {"breakingbad_wineglass_5", "drinkbottle_fractured_62"}) {
    if (!fs::exists(data / pair)) continue;
    const double t = RealRow(pair, {data / pair / "obj1_challenge.ply", data / pair / "obj2_challenge.ply"},
                             root / pair / "out", PairTruth(data / pair, root / pair));
    PeerRow(data / pair, root / pair, ReadJsonFile(root / pair / "out" / "assembly.json")["spacing_mm"].get<double>(), t);
  }
  if (fs::exists(data / "huang2006_cake")) {
    WritePuzzle(ExpandFragmentPaths({(data / "huang2006_cake").string()}), root / "cake", {.seed = 3});
    RealRow("huang2006_cake", ExpandFragmentPaths({(root / "cake").string()}), root / "cake" / "out",
            root / "cake" / "truth.json");
  }
  // Pieces of twelve, then twenty different breaks of the amphora: no two share a break.
  std::vector<fs::path> strays;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    FractureOptions fo;
    fo.seed = seed;
    const fs::path set = root / ("stray" + std::to_string(seed));
    WriteFractureSet("builtin:amphora", set, fo);
    strays.push_back(root / ("stray_" + std::to_string(seed) + ".ply"));
    fs::copy_file(set / ("fragment_0" + std::to_string(seed % 4) + ".ply"), strays.back());
  }
  RealRow("12 that match nothing", {strays.begin(), strays.begin() + 12}, root / "strays12", {});
  RealRow("20 that match nothing", strays, root / "strays20", {});
  std::printf("rot/trans RMSE in the files' units (the pairs: unit-normalised); part accuracy: chamfer under 1 %% of "
              "the object's diagonal (Breaking Bad's 0.01)\n");
}

// The exponent b of time ~ a * x^b, by least squares on the logarithms.
double GrowthExponent(const std::vector<double>& x, const std::vector<double>& t) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += std::log(x[i]) / double(x.size()), my += std::log(t[i]) / double(x.size());
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (std::log(x[i]) - mx) * (std::log(t[i]) - my);
    sxx += (std::log(x[i]) - mx) * (std::log(x[i]) - mx);
  }
  return sxy / sxx;
}

// `--growth`: the time to splice the amphora in 4 to 40 pieces, as meshes and as scanner-like
// clouds of three densities, and the exponents of its growth with the pieces and the points.
void Growth(const fs::path& root) {
  const std::vector<int> counts = {4, 7, 10, 20, 40};
  const std::vector<long> densities = {0, 30000, 100000, 300000};  // 0: the meshes
  std::printf("%-14s", "points/piece");
  for (int n : counts) std::printf(" %7d p", n);
  std::printf("  exponent (pieces)\n");
  std::vector<std::vector<double>> times(densities.size());
  std::vector<double> mean_points(densities.size(), 0);
  for (std::size_t d = 0; d < densities.size(); ++d) {
    for (int pieces : counts) {
      FractureOptions fo;
      fo.pieces = pieces;
      fo.seed = 2;
      if (densities[d] > 0) fo.points = densities[d], fo.views = 40;
      const fs::path set = root / Cat("growth_", pieces, "_", densities[d]);
      WriteFractureSet("builtin:amphora", set, fo);
      const auto files = ExpandFragmentPaths({set.string()});
      for (const auto& f : files) mean_points[d] += double(ReadFragment(f).input.size()) / double(files.size() * counts.size());
      const auto t0 = std::chrono::steady_clock::now();
      (void)Splice(files);
      times[d].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      fs::remove_all(set);
    }
    std::printf("%-14s", densities[d] ? Cat(densities[d] / 1000, " k cloud").c_str() : Cat(long(mean_points[d]), " mesh").c_str());
    for (double t : times[d]) std::printf(" %7.2f s", t);
    std::printf("  %.2f\n", GrowthExponent({counts.begin(), counts.end()}, times[d]));
  }
  std::printf("exponent (points per piece, clouds):");
  for (std::size_t k = 0; k < counts.size(); ++k) {
    std::vector<double> x, t;
    for (std::size_t d = 1; d < densities.size(); ++d) x.push_back(mean_points[d]), t.push_back(times[d][k]);
    std::printf("  %d pieces %.2f", counts[k], GrowthExponent(x, t));
  }
  std::printf("\n(times in seconds from reading the files to the assembly; time ~ pieces^b fitted on the logarithms)\n");
}

// Paper 001's glass: a 10-shard bottle (its glassware 4, a jug in 10 shards) by the
// default path, the contours alone and the paper's own contour path, with the stages'
// times, against the paper's "around one hour to estimate the matches" per object.
void Glass(const fs::path& root) {
  FractureOptions fo;
  fo.pieces = 10;
  fo.seed = 4;
  fo.roughness_mm = kGlassRoughnessMm, fo.wavelength_mm = kGlassWavelengthMm;
  fo.voxel_mm = GlassVoxel("builtin:bottle");
  const fs::path set = root / "glass10";
  WriteFractureSet("builtin:bottle", set, fo);
  std::printf("\n%-22s %8s %8s %8s %8s %7s %9s %9s %10s\n", "10-shard bottle", "analyse", "match", "assemble", "total",
              "placed", "part acc", "rot RMSE", "vs paper");
  const std::pair<const char*, SpliceKind> paths[] = {
      {"auto (default)", SpliceKind::kAuto}, {"contour", SpliceKind::kContour}, {"paper 001's path", SpliceKind::kContour},
      {"surface", SpliceKind::kSurface}};
  for (const auto& [label, kind] : paths) {
    SpliceOptions o;
    o.kind = kind;
    o.paper_contours = std::string(label) == "paper 001's path";
    o.report = false;
    const auto t0 = std::chrono::steady_clock::now();
    const SpliceResult r = Splice(ExpandFragmentPaths({set.string()}), o);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    WriteSplice(r, set / "out", o);
    const auto e = EvaluateAssembly(set / "out" / "assembly.json", set / "truth.json");
    std::printf("%-22s %8.2f %8.2f %8.2f %8.2f %4d/10 %9.3f %8.3f° %9.0fx\n", label, r.seconds_analysis,
                r.seconds_matching, r.seconds_assembly, total, e.placed, e.part_accuracy, e.rotation_rmse_deg,
                3600 / total);
  }
  std::printf("times in seconds on this machine; paper 001 (§5.1): about an hour per object to find the matches\n");
}

}  // namespace

int main(int argc, char** argv) {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const fs::path root = fs::temp_directory_path() / "sherd_splice_bench";
  fs::remove_all(root);
  if (argc > 1 && std::string(argv[1]) == "--glass") {
    Glass(root);
    fs::remove_all(root);
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--growth") {
    Growth(root);
    fs::remove_all(root);
    return 0;
  }
  std::printf("%-6s %-7s %10s %8s %8s %8s %8s %7s %9s %10s %9s\n", "pieces", "input", "points", "read+", "match",
              "assemble", "total", "placed", "part acc", "splice mm", "vs paper");
  for (const bool clouds : {true, false})
    for (const int pieces : {4, 7, 10}) {
      FractureOptions fo;
      fo.pieces = pieces;
      fo.seed = 2;
      if (clouds) fo.points = 330000, fo.views = 40;
      const fs::path set = root / (std::to_string(pieces) + (clouds ? "p" : "m"));
      const auto truth = WriteFractureSet("builtin:amphora", set, fo);
      long points = 0;
      for (const auto& f : truth["fragments"]) {
        const auto a = ReadFragment(set / f["file"].get<std::string>());
        points += long(a.input.size());
      }
      const auto t0 = std::chrono::steady_clock::now();
      const SpliceResult r = Splice(ExpandFragmentPaths({set.string()}));
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      SpliceOptions quiet;
      quiet.report = false;
      WriteSplice(r, set / "out", quiet);
      const auto e = EvaluateAssembly(set / "out" / "assembly.json", set / "truth.json");
      const double paper = pieces == 4 ? 39.302 : pieces == 5 ? 98.763 : pieces == 7 ? 75.945 : 0;
      char vs[32] = "-";
      if (paper > 0) std::snprintf(vs, sizeof vs, "%.0fx", paper / total);
      std::printf("%-6d %-7s %10ld %8.2f %8.2f %8.2f %8.2f %4d/%-2d %9.3f %10.4f %9s\n", pieces, clouds ? "clouds" : "meshes",
                  points / pieces, r.seconds_analysis, r.seconds_matching, r.seconds_assembly, total, e.placed,
                  pieces, e.part_accuracy, e.splicing_error_mm, vs);
    }
  std::printf("points: per piece, on average; times in seconds on this machine; paper 000 Table 3: 39.3 s (4 pieces, "
              "141 k points), 98.8 s (5, 419 k), 75.9 s (7, 302 k); its mean splicing error 1.72 mm\n");
  RealSets(root);
  Glass(root);
  fs::remove_all(root);
  return 0;
}
