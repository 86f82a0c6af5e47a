// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/contour.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include <Eigen/Geometry>
#include "common/sim/glass_objects.h"
#include "host/splicing/assembly.h"
#include "host/splicing/contour_match.h"
#include "host/splicing/thin_shell.h"
#include "common/sim/builtin_objects.h"
#include "host/synthetic/fracture.h"

namespace sherd {
namespace {

std::vector<Eigen::Vector3d> Circle(double r, int n) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(r * std::cos(2 * M_PI * i / n), r * std::sin(2 * M_PI * i / n), 0);
  return p;
}

TEST(Contour, GeodesicLengthOfACircleIsItsCircumference) {
  EXPECT_NEAR(GeodesicLength(Circle(10, 2000), true), 2 * M_PI * 10, 1e-3);
  EXPECT_NEAR(GeodesicLength(Circle(10, 2000), false), 2 * M_PI * 10 * 1999 / 2000, 1e-3);
}

TEST(Contour, CurvatureOfACircleAndAHelix) {
  for (double k : Curvature(ResampleCurve(Circle(10, 720), true, 0.5), true, 4)) EXPECT_NEAR(k, 0.1, 0.002);
  // A helix of radius r and pitch 2 pi c: kappa = r / (r^2 + c^2).
  std::vector<Eigen::Vector3d> helix;
  const double r = 8, c = 3;
  for (int i = 0; i <= 2000; ++i) {
    const double t = 4 * M_PI * i / 2000;
    helix.emplace_back(r * std::cos(t), r * std::sin(t), c * t);
  }
  const auto p = ResampleCurve(helix, false, 0.4);
  for (double k : Curvature(p, false, 3)) EXPECT_NEAR(k, r / (r * r + c * c), 0.002);
}

TEST(Contour, CuspsAreTheCornersOfASquareNotItsSides) {
  const std::vector<Eigen::Vector3d> square = {{0, 0, 0}, {40, 0, 0}, {40, 40, 0}, {0, 40, 0}};
  const auto p = ResampleCurve(square, true, 0.5);
  const auto cusps = FindCusps(Curvature(p, true, 4), true, 4, 0.5, 40);
  ASSERT_EQ(cusps.size(), 4u);
  for (int i : cusps) {
    const Eigen::Vector3d v = p[std::size_t(i)];
    EXPECT_LT(std::min(v.x(), 40 - v.x()), 0.6);
    EXPECT_LT(std::min(v.y(), 40 - v.y()), 0.6);
  }
  // A gentle arc has none.
  EXPECT_TRUE(FindCusps(Curvature(ResampleCurve(Circle(30, 720), true, 0.5), true, 4), true, 4, 0.5, 40).empty());
}

TEST(Contour, LtsaEmbedsACurveAlikeWhereverItLies) {
  std::vector<Eigen::Vector3d> arc;
  for (int i = 0; i < 40; ++i) {
    const double t = 0.02 * i;
    arc.emplace_back(20 * std::cos(t), 20 * std::sin(t), 3 * t * t);
  }
  const Eigen::MatrixXd e = Ltsa(arc, 2, 8);
  ASSERT_EQ(e.rows(), 40);
  ASSERT_EQ(e.cols(), 2);
  // The first coordinate runs along the curve, as its arc length does.
  for (int i = 1; i < 40; ++i) EXPECT_GT(e(i, 0), e(i - 1, 0));
  EXPECT_NEAR(e.col(0).squaredNorm() / 40, 1, 1e-6);
  // Moved and turned, the same embedding (up to the second coordinate's sign).
  const Eigen::Matrix3d r = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> moved;
  for (const auto& p : arc) moved.push_back(r * p + Eigen::Vector3d(40, -7, 12));
  // LTSA's embedding is only defined up to a map of the plane: aligned, the same.
  const Eigen::MatrixXd f = AlignEmbedding(Ltsa(moved, 2, 8), e);
  EXPECT_LT((e - f).norm() / std::sqrt(80.0), 1e-3);
  EXPECT_GT(CompareEmbeddings(e, Ltsa(moved, 2, 8)).iou, 0.95);
}

// Why the IoU of eq. 3.4 hardly tells segments apart: for any smooth curve, each local
// neighbourhood's two coordinates are about (s, s^2) in its arc length, so LTSA's plane is
// spanned by s and s^2 whatever the curve -- a flat arc and a twisted helix embed alike.
TEST(Contour, LtsaEmbedsEverySmoothCurveAlike) {
  std::vector<Eigen::Vector3d> arc, helix;
  for (int i = 0; i < 40; ++i) {
    arc.emplace_back(30 * std::cos(0.015 * i), 30 * std::sin(0.015 * i), 0);
    helix.emplace_back(5 * std::cos(0.1 * i), 5 * std::sin(0.1 * i), 0.4 * i);
  }
  EXPECT_GT(CompareEmbeddings(Ltsa(arc, 2, 8), Ltsa(helix, 2, 8)).iou, 0.8);
}

TEST(Contour, IntersectionOverUnionOfRasterisedPolygons) {
  Eigen::MatrixXd a(4, 2), b(4, 2), c(4, 2);
  a << -1, -1, 1, -1, 1, 1, -1, 1;
  b << 0, -1, 2, -1, 2, 1, 0, 1;  // half of a over a
  c << -2.4, -2.4, -1.8, -2.4, -1.8, -1.8, -2.4, -1.8;
  EXPECT_DOUBLE_EQ(RasterIoU(RasterisePolygon(a), RasterisePolygon(a)), 1);
  EXPECT_NEAR(RasterIoU(RasterisePolygon(a), RasterisePolygon(b)), 1.0 / 3, 0.03);
  EXPECT_DOUBLE_EQ(RasterIoU(RasterisePolygon(a), RasterisePolygon(c)), 0);
  // A segment against itself traversed the other way: the same polygon, reversed.
  std::vector<Eigen::Vector3d> s, r;
  for (int i = 0; i < 40; ++i) s.emplace_back(i, 0.02 * i * i, 0.001 * i * i * i);
  r.assign(s.rbegin(), s.rend());
  const SegmentIoU back = CompareEmbeddings(Ltsa(s, 2, 8), Ltsa(r, 2, 8));
  EXPECT_GT(back.iou, 0.95);
  EXPECT_TRUE(back.reversed);
  EXPECT_FALSE(CompareEmbeddings(Ltsa(s, 2, 8), Ltsa(s, 2, 8)).reversed);
}

TEST(Contour, MinimumSpanningTreeLeavesOutWhatScoresUnderTau) {
  // Four shards in a loop and an intruder (4) scoring under tau with all of them.
  const std::vector<ScoredEdge> edges = {{0, 1, 0.9}, {1, 2, 0.8}, {2, 3, 0.95}, {3, 0, 0.7},
                                         {0, 2, 0.3}, {4, 1, 0.4}, {4, 3, 0.2}};
  const std::vector<int> tree = MinimumSpanningTree(5, edges, 0.5);
  EXPECT_EQ(tree, (std::vector<int>{2, 0, 1}));  // best first, the loop's weakest edge left out
  EXPECT_EQ(MinimumSpanningTree(5, edges, 0.35).size(), 4u);  // a looser tau lets the intruder in
}

TEST(Contour, TreeAssemblyComposesThePosesAlongTheTree) {
  // Three shards in a row, 0 - 1 - 2, and a weak match 0 - 2 under tau.
  const auto shift = [](double x) {
    Rigid3d t = Rigid3d::Identity();
    t.translation() = Eigen::Vector3d(x, 0, 0);
    return t;
  };
  std::vector<PairMatch> m(3);
  m[0].a = 0, m[0].b = 1, m[0].b_from_a = shift(-10), m[0].score = 0.9, m[0].credible = true;
  m[1].a = 1, m[1].b = 2, m[1].b_from_a = shift(-20), m[1].score = 0.8, m[1].credible = true;
  m[2].a = 0, m[2].b = 2, m[2].b_from_a = shift(5), m[2].score = 0.3, m[2].credible = true;
  const Assembly as = TreeAssembly(4, m, 0.5);
  EXPECT_EQ(as.components, 1);
  EXPECT_EQ(as.component, (std::vector<int>{0, 0, 0, -1}));  // shard 3 matched nothing
  EXPECT_EQ(as.edge_use[0], EdgeUse::kTree);
  EXPECT_EQ(as.edge_use[1], EdgeUse::kTree);
  EXPECT_EQ(as.edge_use[2], EdgeUse::kNotCredible);
  // assembly_from_1 = assembly_from_0 * (1_from_0)^-1: shard 1 sits 10 along x from shard 0.
  EXPECT_NEAR(as.assembly_from_fragment[1].translation().x(), 10, 1e-12);
  EXPECT_NEAR(as.assembly_from_fragment[2].translation().x(), 30, 1e-12);
}

// A thin curved shard: the built-in sherd made 2 mm thick with a smooth break all round.
AnalysedFragment ThinShard(double spacing) {
  SherdOptions so;
  so.thickness_mm = 2;
  so.roughness_mm = 0;
  AnalysedFragment f;
  f.name = "shard";
  f.mesh = MakeSherd(so);
  f.input = f.mesh.ToPointCloud();
  AnalysisOptions ao;
  ao.spacing_mm = spacing;
  AnalyseFragment(&f, ao);
  return f;
}

TEST(ThinShell, FindsTheWallAndItsBreakAllRound) {
  AnalysedFragment f = ThinShard(0.5);
  const ShellEstimate e = EstimateShell(f);
  EXPECT_NEAR(e.thickness, 2, 0.2);
  EXPECT_GT(e.share, 0.8);
  ASSERT_TRUE(IsThinShell(e));
  SegmentThinShell(&f, e.thickness);
  // The break: the points near the outline (seen along the shard's mean normal), not the skins'.
  Eigen::Vector3d axis = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < f.sample.size(); ++i)
    axis += f.sample.normals[i].cast<double>() * (f.sample.normals[i].z() > 0 ? 1 : -1), centre += f.sample.positions[i].cast<double>();
  axis.normalize(), centre /= double(f.sample.size());
  double rim = 0;
  for (const auto& p : f.sample.positions) rim = std::max(rim, ((p.cast<double>() - centre) - (p.cast<double>() - centre).dot(axis) * axis).norm());
  int inner_labelled = 0, labelled = 0;
  for (std::size_t i = 0; i < f.sample.size(); ++i) {
    const Eigen::Vector3d d = f.sample.positions[i].cast<double>() - centre;
    labelled += f.fracture[i];
    inner_labelled += f.fracture[i] && (d - d.dot(axis) * axis).norm() < 0.5 * rim;
  }
  EXPECT_GT(labelled, 500);
  EXPECT_EQ(inner_labelled, 0);
  // Its contour: one closed curve round the shard, in the middle of the wall.
  const auto contours = ExtractContours(f);
  ASSERT_EQ(contours.size(), 1u);
  const BreakContour& c = contours.front();
  EXPECT_TRUE(c.closed);
  EXPECT_NEAR(ContourThickness(contours), 2, 0.25);
  int inward = 0;
  for (std::size_t i = 0; i < c.size(); ++i) inward += c.inward[i].dot(centre - c.points[i]) > 0;
  EXPECT_GT(inward, int(0.95 * double(c.size())));
  // A thick one is no shell.
  SherdOptions thick;
  AnalysedFragment g;
  g.mesh = MakeSherd(thick);
  g.input = g.mesh.ToPointCloud();
  AnalyseFragment(&g);
  EXPECT_FALSE(IsThinShell(EstimateShell(g)));
}

// A thin shard broken in two, the second half moved: its contours find the pose; the shard
// against a copy of itself (the same side of the same break) finds nothing.
TEST(Contour, MatchesTheTwoHalvesOfAThinShard) {
  SherdOptions so;
  so.thickness_mm = 2;
  so.roughness_mm = 0;
  FractureOptions fo;
  fo.pieces = 2;
  fo.voxel_mm = 0.4;
  fo.roughness_mm = kGlassRoughnessMm;
  auto pieces = FractureMesh(MakeSherd(so), fo);
  ASSERT_EQ(pieces.size(), 2u);
  std::mt19937 rng(3);
  const Rigid3d original_from_b = RandomPose(&pieces[1].mesh, 80, rng);
  std::vector<std::vector<BreakContour>> contours;
  for (auto& p : pieces) {
    AnalysedFragment f;
    f.mesh = p.mesh;
    f.input = p.mesh.ToPointCloud();
    AnalysisOptions ao;
    ao.spacing_mm = 0.5;
    AnalyseFragment(&f, ao);
    const ShellEstimate e = EstimateShell(f);
    ASSERT_TRUE(IsThinShell(e));
    SegmentThinShell(&f, e.thickness);
    contours.push_back(ExtractContours(f));
    ASSERT_FALSE(contours.back().empty());
  }
  const auto found = MatchContours(contours[0], contours[1]);
  ASSERT_FALSE(found.empty());
  // The contours alone: within a few tenths of a millimetre of their own noise (the
  // surfaces' refinement in `sherd splice` takes it further), and the best by a margin.
  const Rigid3d error = original_from_b * found.front().b_from_a;  // original_from_a is the identity
  EXPECT_LT(RotationAngle(error) * 180 / M_PI, 3);
  EXPECT_LT(error.translation().norm(), 1);
  EXPECT_GT(found.front().overlap, 40);
  EXPECT_GT(found.front().thickness_ratio, 0.9);
  const Eigen::Vector3d centre = contours[0].front().points.front();
  for (std::size_t k = 1; k < found.size(); ++k) {
    if (!SamePose(found[k].b_from_a, found.front().b_from_a, centre, 5 * M_PI / 180, 3)) {
      EXPECT_LT(found[k].overlap * 1.3, found.front().overlap);
    }
  }
}

}  // namespace
}  // namespace sherd
