// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/fragment_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/mesh_distance.h"
#include "host/synthetic/fracture.h"
#include "tests/cli_util.h"
#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;

AnalysedFragment FromMesh(const TriangleMesh& m) {
  AnalysedFragment f;
  f.name = "piece";
  f.mesh = m;
  f.input = m.ToPointCloud();
  return f;
}

// The amphora (a 5 mm wall) broken in four, as meshes or as scanner-like clouds: each
// piece's sample points are on a break when they are off the original surface.
void CheckBreaksOfAVesselWall(bool clouds) {
  const TriangleMesh solid = MakeAmphora();
  FractureOptions o;
  o.pieces = 4;
  o.voxel_mm = 0.6;
  o.points = 200000, o.views = 40;
  const auto pieces = FractureMesh(solid, o);
  const MeshDistance original(solid);
  std::mt19937 rng(5);
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    AnalysedFragment f = FromMesh(pieces[p].mesh);
    if (clouds) f.mesh = {}, f.input = ScanLikeSample(pieces[p].mesh, o, rng);
    AnalyseFragment(&f);
    const auto d = original.Distances(f.sample.positions);
    long tp = 0, fp = 0, fn = 0, lip = 0, lip_fracture = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      const bool on_break = d[i] > 0.3;
      tp += on_break && f.fracture[i], fp += !on_break && f.fracture[i], fn += on_break && !f.fracture[i];
      // The lip: the flat annulus of the mouth at z = 150, as wide as the wall.
      const bool on_lip = !on_break && f.sample.positions[i].z() > 149.8f && f.sample.normals[i].z() > 0.9f;
      lip += on_lip, lip_fracture += on_lip && f.fracture[i];
    }
    // A narrow face, like a break strip, but smooth along its length, up to the scan's
    // noise: intact.
    if (lip > 100) {
      std::printf("piece %zu: %ld lip points, %ld taken for fracture\n", p, lip, lip_fracture);
      EXPECT_LT(lip_fracture, lip / 5) << p;
    }
    const double recall = double(tp) / double(tp + fn), precision = double(tp) / double(tp + fp);
    std::printf("piece %zu: %zu points, fracture recall %.3f, precision %.3f, %d fracture faces\n", p, f.sample.size(),
                recall, precision, f.fracture_faces);
    EXPECT_TRUE(f.segmented) << p;
    // Every break is found: matching needs them all. Some intact surface comes along (the
    // foot ring, creases' edges), which matching tolerates. Noise may hide a little of a
    // break (0.917 on one piece of the clouds a Clang build makes).
    EXPECT_GT(recall, clouds ? 0.9 : 0.95) << p;
    EXPECT_GT(precision, 0.2) << p;
    EXPECT_GE(f.fracture_faces, 1) << p;
    long lines = 0;
    for (auto x : f.feature_line) lines += x;
    EXPECT_GT(lines, 50) << p;
  }
}

TEST(FragmentAnalysis, FindsTheBreaksOfAVesselWall) { CheckBreaksOfAVesselWall(false); }

// With 0.03 mm of noise, as the scanner gives.
TEST(FragmentAnalysis, FindsTheBreaksOfAVesselWallInNoisyClouds) { CheckBreaksOfAVesselWall(true); }

// Recall and precision of each piece's breaks (points off the original surface labelled
// fracture, and labelled points that are off it).
std::vector<std::pair<double, double>> BreakRecall(const TriangleMesh& solid, const std::vector<Fragment>& pieces,
                                                   const AnalysisOptions& o) {
  const MeshDistance original(solid);
  std::vector<std::pair<double, double>> out;
  for (const auto& piece : pieces) {
    AnalysedFragment f = FromMesh(piece.mesh);
    AnalyseFragment(&f, o);
    const auto d = original.Distances(f.sample.positions);
    long tp = 0, on_break = 0, labelled = 0;
    for (std::size_t i = 0; i < d.size(); ++i)
      on_break += d[i] > 0.3, labelled += f.fracture[i], tp += d[i] > 0.3 && f.fracture[i];
    out.emplace_back(double(tp) / double(std::max(1L, on_break)), double(tp) / double(std::max(1L, labelled)));
  }
  return out;
}

TEST(FragmentAnalysis, FindsTheWideBreaksOfSmallPieces) {
  // The sherd (an 8 mm wall) in ten pieces of 1 000 - 2 500 sample points: a break face is
  // as wide as the walls here, and only its roughness along its length tells them apart.
  const TriangleMesh solid = MakeSherd();
  FractureOptions fo;
  fo.pieces = 10;
  fo.seed = 2;
  const auto pieces = FractureMesh(solid, fo);
  AnalysisOptions without;
  without.small_face_width = 0;
  const auto with_rule = BreakRecall(solid, pieces, {}), without_rule = BreakRecall(solid, pieces, without);
  double worst_without = 1;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    std::printf("piece %zu: break recall %.3f, precision %.3f (without the small-face test: %.3f, %.3f)\n", p,
                with_rule[p].first, with_rule[p].second, without_rule[p].first, without_rule[p].second);
    EXPECT_GT(with_rule[p].first, 0.85) << p;
    // The sherd's own old edge is a rough break all round too, on the original surface:
    // labelled fracture, rightly, it counts against precision here (0.27-0.78; 0.15-0.75
    // without the test).
    EXPECT_GT(with_rule[p].second, 0.25) << p;
    worst_without = std::min(worst_without, without_rule[p].first);
  }
  // Without the test, some piece loses most of a break to its walls.
  EXPECT_LT(worst_without, 0.7);
}

TEST(FragmentAnalysis, CurvatureOfASphereAndNormalsForABareCloud) {
  // A sphere of radius 20 mm as a bare cloud (no normals): normals come out pointing
  // away from the centre, principal curvatures near 1/20 each; it is one smooth face with
  // no break at all, which the analysis reports as not segmented (all of it may match).
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  AnalysedFragment f;
  f.name = "ball";
  for (int i = 0; i < 40000; ++i) {
    const Eigen::Vector3d u = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    f.input.positions.push_back((20 * u + Eigen::Vector3d(5, -3, 40)).cast<float>());
  }
  AnalyseFragment(&f);
  long outward = 0;
  double k1 = 0, k2 = 0;
  for (std::size_t i = 0; i < f.sample.size(); ++i) {
    const Eigen::Vector3f radial = (f.sample.positions[i] - Eigen::Vector3f(5, -3, 40)).normalized();
    outward += f.sample.normals[i].dot(radial) > 0.95f;
    k1 += f.k1[i], k2 += f.k2[i];
  }
  const double n = double(f.sample.size());
  EXPECT_GT(outward / n, 0.99);
  EXPECT_NEAR(k1 / n, 1.0 / 20, 0.01);
  EXPECT_NEAR(k2 / n, 1.0 / 20, 0.01);
  EXPECT_FALSE(f.segmented);
  EXPECT_EQ(f.fracture_faces, 1);
}

TEST(FragmentAnalysis, FindsTheEdgesOfUnscannedPatchesOnly) {
  // A slab 40 x 30 x 8 mm like a sherd's piece: closed, its creases are no rims. Then the
  // scan misses one 8 mm side and a disc of radius 6 mm on top: the points along those
  // holes' edges are rims, the rest are not.
  auto analyse = [](const PointCloud& cloud) {
    AnalysedFragment f;
    f.input = cloud;
    AnalyseFragment(&f);
    EXPECT_EQ(f.rim.size(), f.sample.size());
    return f;
  };
  const PointCloud whole = SampleSurface(sherd::testing::Box(40, 30, 8), 0.5);
  // Only its sharp corners, where the two other faces fill but a quarter of the directions,
  // may pass for rims.
  const AnalysedFragment closed = analyse(whole);
  for (std::size_t i = 0; i < closed.sample.size(); ++i) {
    if (!closed.rim[i]) continue;
    const Eigen::Vector3f p = closed.sample.positions[i];
    const Eigen::Vector3f corner(p.x() < 20 ? 0 : 40, p.y() < 15 ? 0 : 30, p.z() < 4 ? 0 : 8);
    EXPECT_LT((p - corner).norm(), 2.0f) << p.transpose();
  }

  auto missing = [](const Eigen::Vector3f& p) {
    return p.x() > 39.99f || (p.z() > 7.99f && (p.head<2>() - Eigen::Vector2f(20, 15)).norm() < 6);
  };
  PointCloud seen, unseen;
  for (std::size_t i = 0; i < whole.size(); ++i) {
    PointCloud& to = missing(whole.positions[i]) ? unseen : seen;
    to.positions.push_back(whole.positions[i]), to.normals.push_back(whole.normals[i]);
  }
  const AnalysedFragment holed = analyse(seen);
  // By how far a sample point is from what was not seen.
  const KnnIndex unseen_index(unseen.positions);
  long edge = 0, edge_found = 0, inner = 0, inner_found = 0;
  for (std::size_t i = 0; i < holed.sample.size(); ++i) {
    std::vector<std::uint32_t> nb;
    std::vector<float> d2;
    unseen_index.Knn(holed.sample.positions[i], 1, &nb, &d2);
    const float d = std::sqrt(d2[0]);
    if (d < 1.0f) ++edge, edge_found += holed.rim[i];
    if (d > 3.0f) ++inner, inner_found += holed.rim[i];
  }
  ASSERT_GT(edge, 50);
  EXPECT_GT(double(edge_found) / double(edge), 0.7) << edge_found << " of " << edge;
  EXPECT_LT(double(inner_found) / double(inner), 0.002) << inner_found << " of " << inner;

  PointCloud bare = seen;
  bare.normals.clear();
  EXPECT_THROW(FindRims(bare, KnnIndex(bare.positions)), InputError);
}

TEST(FragmentAnalysis, SampleSurfaceIsEvenAndBadFilesAreNamed) {
  TriangleMesh square;
  square.vertices = {{0, 0, 0}, {30, 0, 0}, {30, 30, 0}, {0, 30, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  const PointCloud s = SampleSurface(square, 1.0);
  EXPECT_NEAR(double(s.size()), 900, 120);  // one per 1 mm cell
  for (const auto& nrm : s.normals) EXPECT_GT(nrm.z(), 0.999f);

  // What splice counts to choose the spacing is the analysis's own sample, mesh or cloud.
  for (const bool cloud : {false, true}) {
    AnalysedFragment f;
    if (cloud)
      f.input = SampleSurface(square, 0.25);
    else
      f.mesh = square;
    for (const double spacing : {1.0, 0.8}) {
      const std::size_t counted = SampleSize(f, spacing);
      AnalysisOptions o;
      o.spacing_mm = spacing;
      AnalysedFragment g = f;
      AnalyseFragment(&g, o);
      EXPECT_EQ(counted, g.sample.size()) << (cloud ? "cloud" : "mesh") << " at " << spacing << " mm";
      EXPECT_GT(counted, std::size_t(600 / (spacing * spacing)));
    }
  }

  const fs::path dir = sherd::testing::ScratchDir("sherd_fragment_analysis_test");
  fs::create_directories(dir);
  PointCloud few;
  for (int i = 0; i < 20; ++i) few.positions.push_back({float(i), 0, 0});
  WritePly(dir / "few.ply", few);
  try {
    ReadFragment(dir / "few.ply");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("few.ply"), std::string::npos) << e.what();
  }
  WriteFileAtomically(dir / "broken.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n");
  EXPECT_THROW(ReadFragment(dir / "broken.ply"), InputError);
  AnalysisOptions bad;
  bad.spacing_mm = 0;
  EXPECT_THROW(bad.Check(), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sherd
