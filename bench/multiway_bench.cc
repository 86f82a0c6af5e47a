// SPDX-License-Identifier: GPL-3.0-or-later
// Registering scans with no prior, side by side: ten virtual-rig scans of builtin:stone from
// viewpoints above and below, each under a random motion, and one scan of the sherd (another
// object), registered by Sherd's multiway registration and by Open3D's (its pose-graph
// tutorial pipeline with FPFH + RANSAC starts, same cell). Scored the same way: a scan of the
// stone is right when its pose relative to the first is within 1 degree and 2 mm of the truth;
// the sherd's scan should be left out.
#include <tbb/info.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

#include "common/base/memory.h"
#include "bench_util.h"
#include "common/base/error.h"
#include "common/io/ply.h"
#include "host/registration/multiway.h"
#include "host/registration/register.h"
#include "host/synthetic/viewpoint_scans.h"

namespace fs = std::filesystem;
using namespace sherd;

namespace {

struct Set {
  std::vector<fs::path> files;
  std::vector<PointCloud> clouds;
  std::vector<Rigid3d> object_from_file;  // the stone's scans
};

Set MakeSet(const fs::path& dir) {
  Set s;
  const VirtualRigModel rig = VirtualRigModel::Default();
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  auto add = [&](const ObjectScene& scene, const Rigid3d& object_from_camera, int k) {
    PointCloud c = ScanFromViewpoint(scene, rig, object_from_camera, std::uint64_t(100 + k));
    Rigid3d m = Rigid3d::Identity();
    m.linear() = Eigen::AngleAxisd(3 * g(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()).toRotationMatrix();
    m.translation() = 300 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    TransformCloud(&c, m);
    s.files.push_back(dir / Cat("scan_", k, ".ply"));
    WritePly(s.files.back(), c);
    s.clouds.push_back(std::move(c));
    return object_from_camera * m.inverse();
  };
  const ObjectScene stone = MakeObjectScene("builtin:stone", {.platter = false});
  const BoundingBox b = stone.mesh->ToPointCloud().Bounds();
  const auto views = ViewpointsAround((0.5 * (b.min + b.max)).cast<double>(), 10, 400, -60, 5);
  for (int k = 0; k < 10; ++k) s.object_from_file.push_back(add(stone, views[std::size_t(k)], k));
  const ObjectScene sherd = MakeObjectScene("builtin:sherd", {.platter = false});
  const BoundingBox sb = sherd.mesh->ToPointCloud().Bounds();
  add(sherd, ViewpointsAround((0.5 * (sb.min + sb.max)).cast<double>(), 1, 400, 60, 9)[0], 10);
  return s;
}

struct Score {
  int right = 0;
  double worst_deg = 0, worst_mm = 0;
  bool other_left_out = false;
};

Score Evaluate(const Set& s, const std::vector<Rigid3d>& pose, const std::vector<bool>& placed) {
  Score r;
  for (std::size_t k = 0; k < s.object_from_file.size(); ++k) {
    if (!placed[0] || !placed[k]) continue;
    const Rigid3d truth = s.object_from_file[0].inverse() * s.object_from_file[k];
    const Rigid3d e = truth.inverse() * (pose[0].inverse() * pose[k]);
    const double deg = RotationAngle(e) * 180 / M_PI, mm = e.translation().norm();
    if (deg > 1 || mm > 2) continue;
    ++r.right;
    r.worst_deg = std::max(r.worst_deg, deg), r.worst_mm = std::max(r.worst_mm, mm);
  }
  r.other_left_out = !placed.back();
  return r;
}

void Row(const char* name, const Score& s, double seconds, double reference) {
  std::printf("%-36s %2d / 10 right, worst %.4f deg %.4f mm, other object %s, %6.2f s", name, s.right, s.worst_deg,
              s.worst_mm, s.other_left_out ? "left out" : "forced in", seconds);
  if (reference > 0) std::printf(" (%.2fx Sherd's time)", seconds / reference);
  std::printf("\n");
}

}  // namespace

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const fs::path dir = fs::temp_directory_path() / Cat("sherd_multiway_bench_", ::getpid());
  fs::create_directories(dir);
  const Set set = MakeSet(dir);
  MultiwayResult r;
  const double t_sherd = bench::BestSeconds(1, [&] { r = RegisterMultiway(set.clouds); });
  std::printf("multiway registration: 10 scans of the stone from all round (under random motions) + 1 of the sherd; "
              "%d pairs, cell %.2f mm, %d threads\n", r.pairs_tried, r.global.voxel_mm, tbb::info::default_concurrency());
  Row("Sherd (FPFH + RANSAC x4, ICP, placement)", Evaluate(set, r.model_from_scan, r.placed), t_sherd, 0);
  {
    std::ofstream f(dir / "files.txt");
    for (const auto& p : set.files) f << p.string() << "\n";
  }
  const std::string out = bench::Capture("/usr/bin/python3 " + std::string(SHERD_BENCH_DIR) + "/peers/open3d_multiway.py " +
                                         (dir / "files.txt").string() + " " + Cat(r.global.voxel_mm) + " " +
                                         (dir / "o3d.txt").string() + " 2>/dev/null");
  if (out.rfind("multiway", 0) != 0) {
    std::printf("(Open3D did not run: install python3-open3d for its row)\n");
  } else {
    std::ifstream f(dir / "o3d.txt");
    double seconds = 0;
    f >> seconds;
    std::vector<Rigid3d> pose(set.files.size(), Rigid3d::Identity());
    for (auto& t : pose) {
      std::array<double, 16> m{};
      for (auto& v : m) f >> v;
      t = RigidFromRowMajor(m, "Open3D's pose");
    }
    Row("Open3D (tutorial pose graph)", Evaluate(set, pose, std::vector<bool>(pose.size(), true)), seconds, t_sherd);
  }
  fs::remove_all(dir);
  return 0;
}
