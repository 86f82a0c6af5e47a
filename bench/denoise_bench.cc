// SPDX-License-Identifier: GPL-3.0-or-later
// Outlier removal on ~1 M labelled points: Sherd's methods against Open3D's
// remove_statistical_outlier / remove_radius_outlier (python3-open3d) and PCL's
// StatisticalOutlierRemoval / RadiusOutlierRemoval (libpcl-dev), same parameters, same
// cloud, in one run. The cloud: five virtual-rig views of the amphora in the object
// frame, plus 1 % scattered outliers and 100 floating clusters of 20 points. Truth: the
// injected points, and any point farther than 0.25 mm from the true mesh.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <unistd.h>

#include "common/base/memory.h"
#include "bench_util.h"
#include "common/filters/denoise_pipeline.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "common/sl/calibration.h"
#include "device/scan.h"

#ifdef SHERD_HAVE_PCL
#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_types.h>
#endif

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sherd;

namespace {

struct Labelled {
  PointCloud cloud;
  std::vector<std::uint8_t> outlier;
};

Labelled MakeCloud(const fs::path& dir) {
  ScanOptions o;
  o.rig.views = 5;
  o.rig.denoise.clear();
  o.out = dir / "scan";
  const json s = Scan(o).ToJson();
  const TriangleMesh mesh = ReadMesh(o.out / "truth" / "object.ply");
  Labelled l;
  for (int k = 0; k < 5; ++k) {
    const Rigid3d object_from_camera = TransformFromJson(s["ground_truth"]["views"][k]["camera_from_object"], "truth").inverse();
    for (const auto& p : ReadPly(o.out / s["views"][k]["file"].get<std::string>()).cloud.positions)
      l.cloud.positions.push_back((object_from_camera * p.cast<double>()).cast<float>());
  }
  const MeshDistance truth(mesh);
  for (double d : truth.Distances(l.cloud.positions)) l.outlier.push_back(d > 0.25);
  std::mt19937 rng(5);
  const BoundingBox box = l.cloud.Bounds();
  std::uniform_real_distribution<float> ux(box.min.x() - 5, box.max.x() + 5), uy(box.min.y() - 5, box.max.y() + 5),
      uz(box.min.z() - 5, box.max.z() + 5), off(3, 10);
  const std::size_t surface = l.cloud.size();
  for (std::size_t i = 0; i < surface / 100;) {
    const Eigen::Vector3f p(ux(rng), uy(rng), uz(rng));
    if (truth.Distance(p.cast<double>(), 1.0) <= 1.0) continue;
    l.cloud.positions.push_back(p);
    l.outlier.push_back(1);
    ++i;
  }
  std::uniform_int_distribution<std::size_t> pick(0, surface - 1);
  std::normal_distribution<float> spread(0, 0.15f);
  for (int c = 0; c < 100; ++c) {
    const Eigen::Vector3f on = l.cloud.positions[pick(rng)];
    const Eigen::Vector3f away = Eigen::Vector3f(spread(rng), spread(rng), spread(rng)).normalized();
    const Eigen::Vector3f centre = on + off(rng) * away;
    if (truth.Distance(centre.cast<double>(), 2.0) <= 2.0) continue;  // floating, clear of the surface
    for (int k = 0; k < 20; ++k) {
      l.cloud.positions.push_back(centre + Eigen::Vector3f(spread(rng), spread(rng), spread(rng)));
      l.outlier.push_back(1);
    }
  }
  return l;
}

struct Result {
  double seconds = 0, precision = 0, recall = 0, f1 = 0;
};

Result Score(const Labelled& l, const std::vector<std::uint8_t>& keep, double seconds) {
  long tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    tp += !keep[i] && l.outlier[i];
    fp += !keep[i] && !l.outlier[i];
    fn += keep[i] && l.outlier[i];
  }
  Result r;
  r.seconds = seconds;
  r.precision = tp + fp ? double(tp) / double(tp + fp) : 1;
  r.recall = tp + fn ? double(tp) / double(tp + fn) : 1;
  r.f1 = r.precision + r.recall > 0 ? 2 * r.precision * r.recall / (r.precision + r.recall) : 0;
  return r;
}

std::vector<std::uint8_t> KeepFromIndices(const fs::path& file, std::size_t n) {
  std::vector<std::uint8_t> keep(n, 0);
  std::ifstream in(file);
  long i;
  while (in >> i)
    if (i >= 0 && std::size_t(i) < n) keep[i] = 1;
  return keep;
}

void Row(const char* name, const Result& r, const Result* ours = nullptr) {
  std::printf("  %-34s %8.1f ms  precision %.3f  recall %.3f  F1 %.3f", name, r.seconds * 1e3, r.precision, r.recall,
              r.f1);
  if (ours) std::printf("   Sherd %.2fx faster, F1 %+.3f", r.seconds / ours->seconds, ours->f1 - r.f1);
  std::printf("\n");
}

}  // namespace

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const fs::path dir = fs::temp_directory_path() / Cat("sherd_denoise_bench_", ::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::printf("denoise_bench: building the labelled cloud (5 virtual-rig views of the amphora)...\n");
  const Labelled l = MakeCloud(dir);
  long outliers = 0;
  for (auto o : l.outlier) outliers += o;
  std::printf("cloud: %zu points, %ld outliers\n", l.cloud.size(), outliers);
  WritePly(dir / "cloud.ply", l.cloud);
  constexpr int kRepeats = 3;
  const StatisticalOptions sor{16, 2.0};
  const RadiusOptions ror{1.0, 6};

  auto run = [&](const std::vector<DenoiseStep>& steps) {
    std::vector<std::uint8_t> keep;
    const double t = bench::BestSeconds(kRepeats, [&] { keep = DenoiseKeep(l.cloud, steps); });
    return Score(l, keep, t);
  };
  DenoiseStep st, ra, co, km;
  st.statistical = sor;
  ra.method = DenoiseStep::Method::kRadius;
  ra.radius = ror;
  co.method = DenoiseStep::Method::kComponents;
  km.method = DenoiseStep::Method::kKMeans;
  const Result s_st = run({st}), s_ra = run({ra}), s_co = run({co}), s_km = run({km});
  Result s_st1;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    s_st1 = run({st});
  }

  std::map<std::string, Result> peers;
  const std::string py = "/usr/bin/python3 " + std::string(SHERD_BENCH_DIR) + "/peers/open3d_denoise.py " +
                         (dir / "cloud.ply").string() + " " + dir.string() + Cat(" ", sor.k, " ", sor.std_ratio, " ",
                                                                                  ror.radius_mm, " ", ror.min_neighbors,
                                                                                  " ", kRepeats);
  const std::string out = bench::Capture(py + " 2>/dev/null");
  std::istringstream lines(out);
  std::string what;
  double secs;
  while (lines >> what >> secs)
    peers["open3d " + what] = Score(l, KeepFromIndices(dir / ("open3d_" + what + ".txt"), l.cloud.size()), secs);
#ifdef SHERD_HAVE_PCL
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : l.cloud.positions) pc->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    pcl::Indices kept;
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> f;
    f.setInputCloud(pc);
    f.setMeanK(sor.k);
    f.setStddevMulThresh(sor.std_ratio);
    double t = bench::BestSeconds(kRepeats, [&] { f.filter(kept); });
    std::vector<std::uint8_t> keep(l.cloud.size(), 0);
    for (int i : kept) keep[i] = 1;
    peers["pcl statistical"] = Score(l, keep, t);
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> g;
    g.setInputCloud(pc);
    g.setRadiusSearch(ror.radius_mm);
    g.setMinNeighborsInRadius(ror.min_neighbors);
    t = bench::BestSeconds(kRepeats, [&] { g.filter(kept); });
    std::fill(keep.begin(), keep.end(), 0);
    for (int i : kept) keep[i] = 1;
    peers["pcl radius"] = Score(l, keep, t);
  }
#else
  std::printf("(PCL not found at build time: install libpcl-dev and rebuild for its columns)\n");
#endif
  if (out.empty()) std::printf("(Open3D did not run: install python3-open3d for its columns)\n");

  std::printf("\nstatistical outlier removal, k = %d, std ratio %.1f (Sherd: %d threads; PCL: 1 thread)\n", sor.k,
              sor.std_ratio, tbb::info::default_concurrency());
  Row("Sherd", s_st);
  Row("Sherd, 1 thread", s_st1);
  for (const char* p : {"open3d statistical", "pcl statistical"})
    if (peers.count(p)) Row(p, peers[p], &s_st);
  std::printf("radius outlier removal, r = %.1f mm, %d neighbours\n", ror.radius_mm, ror.min_neighbors);
  Row("Sherd", s_ra);
  for (const char* p : {"open3d radius", "pcl radius"})
    if (peers.count(p)) Row(p, peers[p], &s_ra);
  std::printf("Sherd's other methods\n");
  Row("components 1.5 mm / 50 (rig default)", s_co);
  Row("k-means, paper 000 (K_r 2)", s_km);
  double fastest = 1e30, best_f1 = 0;
  for (const auto& [name, r] : peers) {
    fastest = std::min(fastest, r.seconds);
    best_f1 = std::max(best_f1, r.f1);
  }
  if (!peers.empty())
    std::printf("\nfastest peer %.1f ms, best peer F1 %.3f; Sherd's rig default: %.2fx faster than the fastest peer, "
                "F1 %+.3f over the best\n",
                fastest * 1e3, best_f1, fastest / s_co.seconds, s_co.f1 - best_f1);
  fs::remove_all(dir);
  return 0;
}
