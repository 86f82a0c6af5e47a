// SPDX-License-Identifier: GPL-3.0-or-later
// Pairwise registration, side by side: two neighbouring views of a virtual-rig scan of the
// amphora (100 k points each, the scanner's normals), from one initial pose 2 degrees and
// 2 mm off the truth. Sherd's point-to-plane ICP on every point, paper 000's edge-points-
// first variant, and the sampled variant `sherd register` uses, against Open3D's
// registration_icp (point-to-plane) and PCL's IterativeClosestPointWithNormals. Every
// result is scored the same way here: its error against the true pose, and the RMS of
// the point pairs within 1 mm at its final pose.
#include <tbb/info.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

#include "common/base/memory.h"
#include "bench_util.h"
#include "common/base/error.h"
#include "common/geometry/cell_grid.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "device/scan.h"
#include "host/registration/icp.h"
#include "host/registration/register.h"

#ifdef SHERD_HAVE_PCL
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#endif

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sherd;
using sherd::bench::Capture;

namespace {

PointCloud RandomSubset(const PointCloud& c, std::size_t n, std::mt19937& rng) {
  std::vector<std::uint32_t> idx(c.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = std::uint32_t(i);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(std::min(n, idx.size()));
  std::sort(idx.begin(), idx.end());
  PointCloud out;
  for (auto i : idx) out.positions.push_back(c.positions[i]), out.normals.push_back(c.normals[i]);
  return out;
}

struct Score {
  double rotation_deg = 0, translation_mm = 0, rmse_mm = 0, fitness = 0;
};

Score Evaluate(const Rigid3d& t, const Rigid3d& truth, const PointCloud& src, const KnnIndex& tgt_index) {
  Score s;
  const Rigid3d e = truth.inverse() * t;
  s.rotation_deg = RotationAngle(e) * 180 / M_PI;
  s.translation_mm = e.translation().norm();
  double sum = 0;
  long n = 0;
  for (const auto& p : src.positions) {
    float d2 = 0;
    tgt_index.Nearest((t * p.cast<double>()).cast<float>(), &d2);
    if (d2 <= 1.0f) sum += d2, ++n;
  }
  s.rmse_mm = n ? std::sqrt(sum / double(n)) : 0;
  s.fitness = double(n) / double(src.size());
  return s;
}

// `iterations`: on every point, then "+Nc" for N on the coarse subset first; "?" if unknown.
void Row(const char* name, double seconds, double reference, const Score& s, int iterations, int coarse = 0) {
  const std::string its = iterations <= 0 ? "?" : coarse > 0 ? Cat(iterations, "+", coarse, "c") : Cat(iterations);
  std::printf("%-38s %7.3f s  %7s  %6s it  %8.4f deg  %7.4f mm  RMSE %.4f mm  fitness %.3f\n", name, seconds,
              reference > 0 ? Cat(reference / seconds).substr(0, 5).append("x").c_str() : "-", its.c_str(),
              s.rotation_deg, s.translation_mm, s.rmse_mm, s.fitness);
}

// The global step: session B (the amphora upside down) onto session A (upright), each
// registered and fused, B under 20 random poses. A success is within 5 degrees and 5 mm
// of the truth (what ICP then finishes).
void Global(const fs::path& dir) {
  TriangleMesh flipped = MakeAmphora();
  for (auto& v : flipped.vertices) v = Eigen::Vector3f(v.x(), -v.y(), -v.z());
  WritePly(dir / "flipped.ply", flipped);
  ScanOptions ob;
  ob.object = (dir / "flipped.ply").string();
  ob.out = dir / "flipped";
  Scan(ob);
  const RegisteredSession ra = RegisterOneSession(dir / "session"), rb = RegisterOneSession(dir / "flipped");
  const PointCloud a = FuseViews(ra.views, {.cell_mm = 1.0}), b = FuseViews(rb.views, {.cell_mm = 1.0});
  WritePly(dir / "a.ply", a);
  WritePly(dir / "b.ply", b);
  const TriangleMesh ma = ReadMesh(ra.session.truth_mesh), mb = ReadMesh(rb.session.truth_mesh);
  std::vector<Eigen::Vector3f> pa, pb;
  for (int k = 0; k < 1000; ++k) {
    const std::size_t i = std::size_t(k) * (ma.vertices.size() / 1000);
    pa.push_back(ma.vertices[i]), pb.push_back(mb.vertices[i]);
  }
  const Rigid3d a_from_b = FitRigid(pb, pa);

  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  std::vector<Rigid3d> poses;  // moved_from_b
  {
    std::ofstream f(dir / "poses.txt");
    f.precision(17);
    for (int k = 0; k < 20; ++k) {
      Rigid3d t = Rigid3d::Identity();
      t.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
      t.translation() = 100 * Eigen::Vector3d(g(rng), g(rng), g(rng));
      poses.push_back(t);
      for (double v : RowMajor(t)) f << v << " ";
      f << "\n";
    }
  }
  const GlobalOptions go;
  auto success = [&](const Rigid3d& a_from_moved, const Rigid3d& moved_from_b, double* rot) {
    const Rigid3d e = a_from_b.inverse() * a_from_moved * moved_from_b;
    *rot = RotationAngle(e) * 180 / M_PI;
    return *rot < 5 && e.translation().norm() < 5;
  };
  int ok = 0;
  double total = 0, worst_ok = 0;
  for (const auto& t : poses) {
    PointCloud moved = b;
    TransformCloud(&moved, t);
    GlobalResult r;
    total += bench::BestSeconds(1, [&] { r = AlignGlobal(moved, a, go); });
    double rot = 0;
    if (success(r.target_from_source, t, &rot)) ++ok, worst_ok = std::max(worst_ok, rot);
  }
  std::printf("global registration: session B (upside down, %zu points) onto A (upright, %zu points), 20 random poses; "
              "voxel %.1f mm, FPFH radius %.0f mm, inliers within %.1f mm\n", b.size(), a.size(), go.voxel_mm,
              go.feature_radius_mm, go.inlier_mm);
  std::printf("%-34s %2d / 20 within 5 deg and 5 mm, %.3f s per pose\n", "Sherd FPFH + RANSAC", ok, total / 20);
  const std::string out = Capture("/usr/bin/python3 " + std::string(SHERD_BENCH_DIR) + "/peers/open3d_global.py " +
                                  (dir / "b.ply").string() + " " + (dir / "a.ply").string() + " " +
                                  (dir / "poses.txt").string() + " " + Cat(go.voxel_mm) + " " +
                                  Cat(go.feature_radius_mm) + " " + Cat(go.inlier_mm) + " " +
                                  (dir / "o3d_global.txt").string() + " 2>/dev/null");
  if (out.rfind("global", 0) != 0) {
    std::printf("(Open3D did not run: install python3-open3d for its row)\n");
    return;
  }
  std::ifstream f(dir / "o3d_global.txt");
  int o3d_ok = 0;
  double o3d_total = 0;
  for (const auto& t : poses) {
    double sec = 0;
    std::array<double, 16> m{};
    f >> sec;
    for (auto& v : m) f >> v;
    o3d_total += sec;
    Rigid3d r = Rigid3d::Identity();
    for (int i = 0; i < 16; ++i) r.matrix()(i / 4, i % 4) = m[std::size_t(i)];
    double rot = 0;
    o3d_ok += success(r, t, &rot);
  }
  std::printf("%-34s %2d / 20 within 5 deg and 5 mm, %.3f s per pose (%.2fx Sherd's time)\n",
              "Open3D FPFH + RANSAC", o3d_ok, o3d_total / 20, o3d_total / total);
}

// Open3D's point-to-plane ICP on the files in `dir` (src.ply, tgt.ply, init.txt); 0 s if it
// did not run.
double Open3dIcp(const fs::path& dir, int repeats, Rigid3d* result) {
  double seconds = 0;
  const std::string out = Capture("/usr/bin/python3 " + std::string(SHERD_BENCH_DIR) + "/peers/open3d_icp.py " +
                                  (dir / "src.ply").string() + " " + (dir / "tgt.ply").string() + " " +
                                  (dir / "init.txt").string() + " 3 40 " + std::to_string(repeats) + " " +
                                  (dir / "o3d.txt").string() + " 2>/dev/null");
  if (std::sscanf(out.c_str(), "icp %lf", &seconds) != 1) return 0;
  std::ifstream f(dir / "o3d.txt");
  std::array<double, 16> m{};
  for (auto& v : m) f >> v;
  *result = RigidFromRowMajor(m, "open3d");
  return seconds;
}

void WriteInit(const fs::path& file, const Rigid3d& init) {
  std::ofstream f(file);
  f.precision(17);
  for (double v : RowMajor(init)) f << v << " ";
}

// Views first..first+count-1 of a session in the object's frame (the true poses), as one cloud.
PointCloud ViewsInObjectFrame(const Session& s, const std::vector<PointCloud>& views, int first, int count) {
  PointCloud all;
  for (int k = first; k < first + count; ++k) {
    PointCloud v = views[std::size_t(k)];
    TransformCloud(&v, s.views[std::size_t(k)].true_camera_from_object->inverse());
    all.positions.insert(all.positions.end(), v.positions.begin(), v.positions.end());
    all.normals.insert(all.normals.end(), v.normals.begin(), v.normals.end());
  }
  return all;
}

// The large pair: six views of the scan (0-75 degrees) against six of a second scan whose
// views lie halfway between (7.5-82.5 degrees), each fused in the object's frame by the
// true poses and sampled to 1 M points; the same 2 degrees and 2 mm off.
void MillionPair(const fs::path& dir, const Session& a, const std::vector<PointCloud>& views_a, const Rigid3d& off,
                 const IcpOptions& icp) {
  ScanOptions ob;
  ob.out = dir / "halfway";
  ob.rig.start_deg = 7.5;
  Scan(ob);
  const Session b = ReadSession(ob.out);
  std::mt19937 rng(12);
  const PointCloud tgt = RandomSubset(ViewsInObjectFrame(a, views_a, 0, 6), 1000000, rng);
  const PointCloud src = RandomSubset(ViewsInObjectFrame(b, ReadSessionViews(b), 0, 6), 1000000, rng);
  const fs::path big = dir / "million";
  fs::create_directories(big);
  WritePly(big / "tgt.ply", tgt);
  WritePly(big / "src.ply", src);
  WriteInit(big / "init.txt", off);
  std::printf("\nthe large pair: six views against six views 7.5 deg on, in the object frame, %zu -> %zu points, "
              "same start\n", src.size(), tgt.size());
  const KnnIndex eval_index(tgt.positions);
  const Rigid3d truth = Rigid3d::Identity();
  Rigid3d o3d = Rigid3d::Identity();
  const double o3d_time = Open3dIcp(big, 2, &o3d);
  if (o3d_time > 0) Row("Open3D registration_icp (p2plane)", o3d_time, 0, Evaluate(o3d, truth, src, eval_index), 0);
  IcpResult plain, sampled;
  const double t_plain = bench::BestSeconds(2, [&] {
    const KnnIndex index(tgt.positions);
    plain = AlignPointToPlane(src, tgt, index, off, icp);
  });
  const double t_sampled = bench::BestSeconds(2, [&] {
    const KnnIndex index(tgt.positions);
    sampled = AlignPointToPlane(SampleOnePerCell(src, 1.0), tgt, index, off, icp);
  });
  Row("Sherd ICP, every point", t_plain, o3d_time, Evaluate(plain.target_from_source, truth, src, eval_index),
      plain.iterations, plain.coarse_iterations);
  Row("Sherd ICP, 1 mm sample (register)", t_sampled, o3d_time,
      Evaluate(sampled.target_from_source, truth, src, eval_index), sampled.iterations, sampled.coarse_iterations);
}

}  // namespace

int main(int argc, char** argv) {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const bool pairs_only = argc > 1 && std::string(argv[1]) == "--pairs";
  const fs::path dir = fs::temp_directory_path() / Cat("sherd_register_bench_", ::getpid());
  fs::remove_all(dir);
  ScanOptions o;
  o.out = dir / "session";
  Scan(o);
  const Session s = ReadSession(dir / "session");
  const std::vector<PointCloud> views = ReadSessionViews(s);
  std::mt19937 rng(11);
  const PointCloud tgt = RandomSubset(views[0], 100000, rng), src = RandomSubset(views[1], 100000, rng);
  WritePly(dir / "tgt.ply", tgt);
  WritePly(dir / "src.ply", src);
  const Rigid3d object_from_0 = s.views[0].true_camera_from_object->inverse();
  const Rigid3d object_from_1 = s.views[1].true_camera_from_object->inverse();
  const Rigid3d truth = object_from_0.inverse() * object_from_1;
  // 2 degrees about a tilted axis through the object's middle, and 2 mm.
  Rigid3d off = Rigid3d::Identity();
  off.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d(0.3, 0.2, 1).normalized()).toRotationMatrix();
  const Eigen::Vector3d c(0, 0, 75);
  off.translation() = c - off.linear() * c + Eigen::Vector3d(1.2, -1.0, 1.2);
  const Rigid3d init = object_from_0.inverse() * off * object_from_1;
  WriteInit(dir / "init.txt", init);
  const KnnIndex eval_index(tgt.positions);
  IcpOptions icp;
  icp.max_correspondence_mm = 3;
  icp.kernel_scale_mm = 1;
  icp.max_iterations = 40;
  const int repeats = 3;
  double moved = 0;
  for (const auto& p : src.positions) moved += ((init * p.cast<double>()) - truth * p.cast<double>()).norm();
  std::printf("register_bench: views 1 -> 0 of the 24-view amphora scan, %zu -> %zu points, %d threads; "
              "start %.2f deg off, the points %.2f mm from their place on average\n", src.size(), tgt.size(),
              tbb::info::default_concurrency(), RotationAngle(truth.inverse() * init) * 180 / M_PI,
              moved / double(src.size()));
  std::printf("(times include building the k-d trees; max distance %.0f mm, at most %d iterations)\n\n",
              icp.max_correspondence_mm, icp.max_iterations);

  // Open3D first: its time is the reference for the ratios.
  Rigid3d o3d = Rigid3d::Identity();
  const double o3d_time = Open3dIcp(dir, repeats, &o3d);
  const Score o3d_score = Evaluate(o3d, truth, src, eval_index);

  IcpResult plain, edges, sampled;
  EdgeIcpReport er;
  const double t_plain = bench::BestSeconds(repeats, [&] {
    const KnnIndex index(tgt.positions);
    plain = AlignPointToPlane(src, tgt, index, init, icp);
  });
  const double t_edges = bench::BestSeconds(repeats, [&] {
    const KnnIndex index(tgt.positions), src_index(src.positions);
    edges = AlignEdgePointsFirst(src, src_index, tgt, index, init, icp, 5, &er);
  });
  const double t_sampled = bench::BestSeconds(repeats, [&] {
    const KnnIndex index(tgt.positions);
    sampled = AlignPointToPlane(SampleOnePerCell(src, 1.0), tgt, index, init, icp);
  });

  if (o3d_time > 0) Row("Open3D registration_icp (p2plane)", o3d_time, 0, o3d_score, 0);
  else std::printf("(Open3D did not run: install python3-open3d for its row)\n");
  Row("Sherd ICP, every point", t_plain, o3d_time, Evaluate(plain.target_from_source, truth, src, eval_index),
      plain.iterations, plain.coarse_iterations);
  Row(Cat("Sherd ICP, paper 000 edges first (", er.edge_points, ")").c_str(), t_edges, o3d_time,
      Evaluate(edges.target_from_source, truth, src, eval_index), edges.iterations, edges.coarse_iterations);
  Row("Sherd ICP, 1 mm sample (register)", t_sampled, o3d_time,
      Evaluate(sampled.target_from_source, truth, src, eval_index), sampled.iterations, sampled.coarse_iterations);
#ifdef SHERD_HAVE_PCL
  {
    using P = pcl::PointNormal;
    pcl::PointCloud<P>::Ptr ps(new pcl::PointCloud<P>), pt(new pcl::PointCloud<P>);
    auto fill = [](const PointCloud& cloud, pcl::PointCloud<P>& dst) {
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        P p;
        p.x = cloud.positions[i].x(), p.y = cloud.positions[i].y(), p.z = cloud.positions[i].z();
        p.normal_x = cloud.normals[i].x(), p.normal_y = cloud.normals[i].y(), p.normal_z = cloud.normals[i].z();
        dst.push_back(p);
      }
    };
    fill(src, *ps);
    fill(tgt, *pt);
    Eigen::Matrix4f result = Eigen::Matrix4f::Identity();
    // One run: PCL takes ~100 times as long as the others.
    const double t_pcl = bench::BestSeconds(1, [&] {
      pcl::IterativeClosestPointWithNormals<P, P> reg;
      reg.setInputSource(ps);
      reg.setInputTarget(pt);
      reg.setMaxCorrespondenceDistance(3);
      reg.setMaximumIterations(40);
      reg.setTransformationEpsilon(1e-12);
      reg.setEuclideanFitnessEpsilon(1e-12);
      pcl::PointCloud<P> aligned;
      reg.align(aligned, init.matrix().cast<float>());
      result = reg.getFinalTransformation();
    });
    Rigid3d t = Rigid3d::Identity();
    t.matrix() = result.cast<double>();
    Row("PCL ICP with normals (1 thread)", t_pcl, o3d_time, Evaluate(t, truth, src, eval_index), 0);
  }
#else
  std::printf("(PCL not found at build time: install libpcl-dev and rebuild for its row)\n");
#endif
  MillionPair(dir, s, views, off, icp);
  std::printf("\nratio = Open3D's time / this time (above 1: faster than Open3D); it: iterations on every point, "
              "+Nc: N first on a quarter of the points (coarse to fine)\n\n");
  if (!pairs_only) Global(dir);
  fs::remove_all(dir);
  return 0;
}
