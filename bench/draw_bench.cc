// SPDX-License-Identifier: GPL-3.0-or-later
// Feature lines (sherd draw): a 37 333-point model -- the size of paper 000's Table 1 row,
// "Qin figurines head", 37.8 s (96.7 s for Daniels et al.) -- and the demo's 235 k-point
// registered amphora (demo/model/amphora.ply, or the amphora sampled as densely when the demo
// has not been run). The curvature step side by side with PCL's principal curvatures
// (pcl::PrincipalCurvaturesEstimation, the same radius), then the whole line finding and the
// whole drawing. Not a test: the tests check the lines, this prints figures.
//   draw_bench [MODEL.ply]
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common/base/memory.h"
#include "bench_util.h"
#include "common/sim/builtin_objects.h"
#include "host/drawing/draw.h"
#include "host/splicing/fragment_analysis.h"

#ifdef SHERD_HAVE_PCL
#include <pcl/features/principal_curvatures.h>
#include <pcl/point_types.h>
#endif

namespace fs = std::filesystem;
using namespace sherd;

namespace {

constexpr double kPaperSeconds = 37.8, kDanielsSeconds = 96.7;  // paper 000, Table 1, 37 333 points

#ifdef SHERD_HAVE_PCL
double PclCurvatures(const PointCloud& s, double radius) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pts(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  for (std::size_t i = 0; i < s.size(); ++i) {
    pts->push_back({s.positions[i].x(), s.positions[i].y(), s.positions[i].z()});
    normals->push_back(pcl::Normal(s.normals[i].x(), s.normals[i].y(), s.normals[i].z()));
  }
  return bench::BestSeconds(2, [&] {
    pcl::PrincipalCurvaturesEstimation<pcl::PointXYZ, pcl::Normal, pcl::PrincipalCurvatures> pc;
    pc.setInputCloud(pts);
    pc.setInputNormals(normals);
    pc.setRadiusSearch(radius);
    pcl::PointCloud<pcl::PrincipalCurvatures> out;
    pc.compute(out);
  });
}
#endif

void Row(const char* name, const PointCloud& s, double spacing) {
  const KnnIndex index(s.positions);
  const FeatureLineOptions o;
  const double curv = bench::BestSeconds(3, [&] { PrincipalCurvatures(s, index, o.radius * spacing); });
  FeatureLineResult r;
  const double lines = bench::BestSeconds(3, [&] { r = FindFeatureLines(s, spacing, o); });
  double length = 0;
  for (const auto& l : r.lines) length += l.Length();
  std::printf("%-28s %8zu points  spacing %.3f mm  %4zu lines %7.0f mm\n", name, s.size(), spacing, r.lines.size(), length);
  std::printf("  curvatures: sherd %.3f s", curv);
#ifdef SHERD_HAVE_PCL
  const double pcl = PclCurvatures(s, o.radius * spacing);
  std::printf(", PCL %.3f s: %.1fx PCL", pcl, pcl / curv);
#endif
  std::printf("\n  feature lines: %.3f s", lines);
  if (s.size() < 60000)
    std::printf(" = %.0fx paper 000 (%.1f s), %.0fx Daniels et al. (%.1f s), scaled to 37 333 points: %.3f s",
                kPaperSeconds / lines, kPaperSeconds, kDanielsSeconds / lines, kDanielsSeconds, lines * 37333 / double(s.size()));
  std::printf("\n");
}

// The amphora sampled to about `points` points (the sampler's count for a spacing is known
// only once sampled: one correction).
PointCloud AmphoraSample(std::size_t points, double* spacing) {
  const TriangleMesh m = MakeAmphora();
  *spacing = std::sqrt(m.SurfaceArea() / double(points));
  const std::size_t first = SampleSurface(m, *spacing).size();
  *spacing *= std::sqrt(double(first) / double(points));
  return SampleSurface(m, *spacing);
}

}  // namespace

int main(int argc, char** argv) {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  double spacing = 0;
  const PointCloud small = AmphoraSample(37333, &spacing);
  Row("amphora, 37 k points", small, spacing);
  const fs::path demo = argc > 1 ? fs::path(argv[1]) : fs::path("demo/model/amphora.ply");
  if (fs::exists(demo)) {
    ModelOptions mo;
    mo.breaks = false;
    const auto t0 = std::chrono::steady_clock::now();
    const AnalysedFragment m = LoadModel(demo, mo);
    const double load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Row(demo.filename().c_str(), m.sample, m.spacing_mm);
    std::printf("  (reading, sampling and normals: %.3f s)\n", load);
  } else {
    std::printf("(%s not found: run scripts/demo.sh for the registered model; the amphora sampled instead)\n",
                demo.c_str());
    const PointCloud large = AmphoraSample(235000, &spacing);
    Row("amphora, 235 k points", large, spacing);
  }
  // The whole command's work on the demo's model: read, sample, segment, lines, three views.
  if (!fs::exists(demo)) return 0;
  DrawOptions o;
  DrawnModel d;
  const double all = bench::BestSeconds(1, [&] { d = DrawModel(demo, o); });
  std::printf("sherd draw %s: %.2f s (load and segment %.2f, lines %.2f, views %.2f)\n", demo.c_str(), all,
              d.seconds_load, d.seconds_lines, d.seconds_views);
  return 0;
}
