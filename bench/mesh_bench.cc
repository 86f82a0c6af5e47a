// SPDX-License-Identifier: GPL-3.0-or-later
// Meshing the fused model of a 24-view virtual-rig scan of the amphora: Sherd's screened
// Poisson against CGAL's Poisson (the mesher Sherd also offers) and Open3D's screened Poisson
// (Kazhdan's PoissonRecon), each at two resolutions. For each: time, triangles, whether the
// mesh is closed and manifold, and the distance of its vertices to the true surface where
// the rig saw it (vertices within 1 mm of a model point; elsewhere every method invents).

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/base/memory.h"
#include "bench_util.h"
#include "common/base/error.h"
#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "device/scan.h"
#include "host/meshing/poisson_mesh.h"
#include "host/registration/register.h"
#include "host/registration/session.h"
#include "tests/host/meshing/mesh_checks.h"

using namespace sherd;
using sherd::bench::Capture;
namespace fs = std::filesystem;

namespace {

struct Row {
  std::string name;
  double seconds = 0;
  std::size_t triangles = 0;
  bool manifold = false;
  double rms = 0, p99 = 0, max = 0;
};

Row Measure(const std::string& name, double seconds, const TriangleMesh& m, const KnnIndex& model,
            const MeshDistance& truth) {
  Row r{name, seconds, m.triangles.size(), sherd::testing::Watertight(m)};
  std::vector<Eigen::Vector3f> seen;
  for (const auto& v : m.vertices) {
    float d2 = 0;
    model.Nearest(v, &d2);
    if (d2 <= 1.0f) seen.push_back(v);
  }
  std::vector<double> d = truth.Distances(seen);
  std::sort(d.begin(), d.end());
  double sum = 0;
  for (double x : d) sum += x * x;
  r.rms = std::sqrt(sum / double(d.size()));
  r.p99 = d[std::size_t(0.99 * double(d.size() - 1))];
  r.max = d.back();
  return r;
}

}  // namespace

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const fs::path dir = fs::temp_directory_path() / Cat("sherd_mesh_bench_", ::getpid());
  fs::remove_all(dir);
  ScanOptions so;
  so.out = dir / "session";
  Scan(so);
  RegisterOptions ro;
  ro.quiet = true;
  RegisterSessions({dir / "session"}, dir / "model.ply", ro);
  const PointCloud model = ReadPly(dir / "model.ply").cloud;
  const TriangleMesh true_mesh = ReadMesh(ReadSession(dir / "session").truth_mesh);
  const MeshDistance truth(true_mesh);
  const KnnIndex model_index(model.positions);
  std::printf("fused model of the 24-view amphora scan: %zu points\n", model.size());

  std::vector<Row> rows;
  for (double voxel : {0.5, 1.0}) {
    PoissonOptions o;
    o.screened.voxel_mm = voxel;
    TriangleMesh m;
    const double t = bench::BestSeconds(1, [&] { m = PoissonMesh(model, o); });
    rows.push_back(Measure(Cat("sherd screened, ", voxel, " mm grid"), t, m, model_index, truth));
  }
  for (double sample : {0.5, 1.0}) {
    PoissonOptions o;
    o.method = PoissonMethod::kCgal;
    o.sample_mm = sample;
    TriangleMesh m;
    const double t = bench::BestSeconds(1, [&] { m = PoissonMesh(model, o); });
    rows.push_back(Measure(Cat("CGAL Poisson, ", sample, " mm sample"), t, m, model_index, truth));
  }
  // Open3D's octree spans 1.1 times the model's largest side: depth 9 is a 0.3 mm cell on
  // the amphora, depth 8 a 0.6 mm one.
  const double side = model.Bounds().Size().maxCoeff();
  bool have_open3d = false;
  for (int depth : {9, 8}) {
    const fs::path out = dir / Cat("open3d_", depth, ".ply");
    const std::string text =
        Capture("/usr/bin/python3 " + std::string(SHERD_BENCH_DIR) + "/peers/open3d_poisson.py " +
                (dir / "model.ply").string() + " " + std::to_string(depth) + " " + out.string() + " 2>/dev/null");
    double seconds = 0;
    if (std::sscanf(text.c_str(), "poisson %lf", &seconds) != 1) break;
    have_open3d = true;
    rows.push_back(Measure(Cat("Open3D screened, depth ", depth, " (", 1.1 * side / std::ldexp(1.0, depth), " mm)"),
                           seconds, ReadMesh(out), model_index, truth));
  }

  std::printf("%-36s %9s %10s %9s %9s %9s %9s\n", "mesher", "seconds", "triangles", "manifold", "RMS mm", "p99 mm",
              "max mm");
  for (const Row& r : rows)
    std::printf("%-36s %9.2f %10zu %9s %9.4f %9.4f %9.3f\n", r.name.c_str(), r.seconds, r.triangles,
                r.manifold ? "yes" : "no", r.rms, r.p99, r.max);
  auto ratio = [&](const Row& a, const Row& b) {
    std::printf("%s vs %s: %.2fx the speed, %.2fx the RMS error\n", a.name.c_str(), b.name.c_str(),
                b.seconds / a.seconds, a.rms / b.rms);
  };
  ratio(rows[0], rows[2]);
  ratio(rows[1], rows[3]);
  if (have_open3d) {
    ratio(rows[0], rows[4]);
    if (rows.size() > 5) ratio(rows[1], rows[5]);
  } else {
    std::printf("(Open3D did not run: install python3-open3d for its rows)\n");
  }
  fs::remove_all(dir);
  return 0;
}
