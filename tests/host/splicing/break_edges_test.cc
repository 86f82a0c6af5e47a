// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/break_edges.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"
#include "host/synthetic/fracture.h"
#include "tests/host/splicing/amphora_pieces.h"

namespace sherd {
namespace {

AnalysedFragment Analysed(const TriangleMesh& m) {
  AnalysedFragment f;
  f.name = "piece";
  f.mesh = m;
  f.input = m.ToPointCloud();
  AnalyseFragment(&f);
  return f;
}

// The amphora (a 5 mm wall) broken in four; one piece and a neighbour, the neighbour moved.
class BreakEdgesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { pieces_ = new std::vector<Fragment>(sherd::testing::AmphoraInFourPieces()); }
  static void TearDownTestSuite() { delete pieces_; }
  static std::vector<Fragment>* pieces_;
};
std::vector<Fragment>* BreakEdgesTest::pieces_ = nullptr;

TEST_F(BreakEdgesTest, EdgePointsHaveAWallAFaceAndADirection) {
  const AnalysedFragment f = Analysed((*pieces_)[0].mesh);
  const KnnIndex index(f.sample.positions);
  const BreakEdges e = FindBreakEdges(f, index, {});
  ASSERT_GT(e.size(), 50u);
  ASSERT_EQ(e.wall.size(), e.size());
  ASSERT_EQ(e.tangent.size(), e.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    EXPECT_NEAR(e.wall[i].norm(), 1, 1e-4);
    EXPECT_NEAR(e.tangent[i].norm(), 1, 1e-4);
    EXPECT_NEAR(e.tangent[i].dot(e.wall[i]), 0, 1e-4);                       // along the wall
    EXPECT_GT(e.wall[i].cross(e.tangent[i]).dot(e.points().normals[i]), 0);  // turned into the face
    EXPECT_LT(std::abs(e.wall[i].dot(e.points().normals[i])), std::cos(25 * M_PI / 180) + 1e-4);
  }
  // The wall's normal is the vessel's own beside the edge: within a few degrees of the
  // original surface's nearest normal (the ring around an edge point reaches the other
  // face of the 5 mm wall too, whose normals must not be mixed in).
  TriangleMesh original = MakeAmphora();
  original.ComputeVertexNormals();
  const KnnIndex vertices(original.vertices);
  std::vector<double> off;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const std::uint32_t v = vertices.Nearest(e.points().positions[i]);
    off.push_back(std::acos(std::clamp(double(e.wall[i].dot(original.normals[v])), -1.0, 1.0)) * 180 / M_PI);
  }
  std::sort(off.begin(), off.end());
  const double median = off[off.size() / 2], p90 = off[off.size() * 9 / 10];
  std::printf("%zu edge points: wall normal off the vessel's by %.1f deg (median), %.1f (90th percentile)\n", e.size(),
              median, p90);
  EXPECT_LT(median, 5);
  EXPECT_LT(p90, 15);
}

TEST_F(BreakEdgesTest, FindsTheTruePoseOfTwoNeighbours) {
  const Fragment& a_piece = (*pieces_)[0];
  ASSERT_FALSE(a_piece.neighbours.empty());
  const Fragment& b_piece = (*pieces_)[std::size_t(a_piece.neighbours[0])];
  // B in a frame of its own: b_from_original.
  Rigid3d b_from_original = Rigid3d::Identity();
  b_from_original.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  b_from_original.translation() = Eigen::Vector3d(140, -60, 35);
  TriangleMesh moved = b_piece.mesh;
  for (auto& v : moved.vertices) v = (b_from_original * v.cast<double>()).cast<float>();
  const AnalysedFragment a = Analysed(a_piece.mesh), b = Analysed(moved);
  const KnnIndex ia(a.sample.positions), ib(b.sample.positions);
  const BreakEdgeOptions o;
  const BreakEdges ea = FindBreakEdges(a, ia, o), eb = FindBreakEdges(b, ib, o);
  const double s = a.spacing_mm;

  // At the truth, A's edge lies on B's all along their break; a few millimetres off, not.
  const long at_truth = EdgeSupport(ea, eb, b_from_original, s, o);
  Rigid3d off = b_from_original;
  off.translation() += Eigen::Vector3d(4, 0, 0);
  EXPECT_GT(at_truth, 20);
  EXPECT_GT(at_truth, 3 * EdgeSupport(ea, eb, off, s, o));

  const std::vector<EdgePose> poses = MatchBreakEdges(ea, eb, s, o);
  ASSERT_FALSE(poses.empty());
  EXPECT_LE(int(poses.size()), o.poses);
  for (std::size_t k = 1; k < poses.size(); ++k) EXPECT_LE(poses[k].support, poses[k - 1].support);
  // One of the few proposed is near the truth (ICP finishes the job in matching).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : ea.points().positions) centre += p.cast<double>();
  centre /= double(ea.size());
  double best_angle = 1e9, best_move = 1e9;
  for (const auto& p : poses) {
    const double angle = RotationAngle(b_from_original.inverse() * p.b_from_a) * 180 / M_PI;
    if (angle < best_angle) best_angle = angle, best_move = (p.b_from_a * centre - b_from_original * centre).norm();
  }
  for (const auto& p : poses) std::printf("  pose support %ld, %.1f deg\n", p.support, RotationAngle(b_from_original.inverse() * p.b_from_a) * 180 / M_PI);
  std::printf("edge points %zu / %zu, support at the truth %ld, best pose %.2f deg, %.2f mm off\n", ea.size(),
              eb.size(), at_truth, best_angle, best_move);
  EXPECT_LT(best_angle, 8);
  EXPECT_LT(best_move, 4 * s);
}

TEST(BreakEdges, NothingToMatchAndBadOptions) {
  const BreakEdges none;
  EXPECT_TRUE(MatchBreakEdges(none, none, 1.0, {}).empty());
  EXPECT_EQ(EdgeSupport(none, none, Rigid3d::Identity(), 1.0, {}), 0);
  BreakEdgeOptions o;
  o.side_outer = o.side_inner;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.tries = 0;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace sherd
