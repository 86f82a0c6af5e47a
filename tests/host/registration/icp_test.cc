// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/icp.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"

namespace sherd {
namespace {

// Two samplings of the built-in sherd: its vertices (target, with normals) and its
// triangles' centroids (source), so no source point coincides with a target point.
struct Pair {
  PointCloud source, target;
};

Pair MakePair() {
  TriangleMesh m = MakeSherd();
  m.ComputeVertexNormals();
  Pair p;
  p.target = m.ToPointCloud();
  for (const auto& t : m.triangles) p.source.positions.push_back((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3);
  return p;
}

Rigid3d Motion(double deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Rigid3d m = Rigid3d::Identity();
  m.linear() = Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix();
  m.translation() = t;
  return m;
}

PointCloud Moved(const PointCloud& c, const Rigid3d& t) {
  PointCloud out = c;
  for (auto& p : out.positions) p = (t * p.cast<double>()).cast<float>();
  return out;
}

TEST(Icp, RecoversAKnownMotion) {
  const Pair p = MakePair();
  const KnnIndex index(p.target.positions);
  // The source is the target's surface moved by 3 degrees and 2 mm; ICP must undo it.
  const Rigid3d moved_from_true = Motion(3, {1, 2, 0.5}, {1.5, -1.0, 0.8});
  const PointCloud src = Moved(p.source, moved_from_true);
  IcpOptions o;
  o.max_correspondence_mm = 6;
  o.kernel_scale_mm = 2;
  const IcpResult r = AlignPointToPlane(src, p.target, index, Rigid3d::Identity(), o);
  const Rigid3d error = r.target_from_source * moved_from_true;  // identity when exact
  EXPECT_TRUE(r.converged);
  EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.01);
  EXPECT_LT(error.translation().norm(), 0.01);
  EXPECT_GT(r.fitness, 0.99);
  EXPECT_LT(r.rmse_mm, 0.3);  // the two samplings are ~0.2 mm apart
}

// Coarse to fine is a shortcut, not another answer: a large source first aligned on a
// quarter of its points ends where ICP on every point alone ends; a small one has no
// coarse stage.
TEST(Icp, CoarseToFineEndsWhereEveryPointDoes) {
  const Pair p = MakePair();
  ASSERT_GE(long(p.source.size()), IcpOptions{}.coarse_min_points);
  const KnnIndex index(p.target.positions);
  const PointCloud src = Moved(p.source, Motion(3, {1, 2, 0.5}, {1.5, -1.0, 0.8}));
  IcpOptions o;
  o.max_correspondence_mm = 6;
  o.kernel_scale_mm = 2;
  const IcpResult coarse = AlignPointToPlane(src, p.target, index, Rigid3d::Identity(), o);
  o.coarse_stride = 1;
  const IcpResult fine = AlignPointToPlane(src, p.target, index, Rigid3d::Identity(), o);
  EXPECT_TRUE(coarse.converged && fine.converged);
  EXPECT_GT(coarse.coarse_iterations, 0);
  EXPECT_EQ(fine.coarse_iterations, 0);
  EXPECT_LT(coarse.iterations, fine.iterations);  // the every-point passes it saves
  const Rigid3d d = coarse.target_from_source.inverse() * fine.target_from_source;
  EXPECT_LT(RotationAngle(d) * 180 / M_PI, 1e-4);
  EXPECT_LT(d.translation().norm(), 1e-3);
  PointCloud small;
  for (std::size_t i = 0; i < src.size(); i += 16) small.positions.push_back(src.positions[i]);
  ASSERT_LT(long(small.size()), o.coarse_min_points);
  o.coarse_stride = 4;
  EXPECT_EQ(AlignPointToPlane(small, p.target, index, Rigid3d::Identity(), o).coarse_iterations, 0);
}

TEST(Icp, TukeyIgnoresOutliersThatPullL2Off) {
  const Pair p = MakePair();
  const KnnIndex index(p.target.positions);
  const Rigid3d moved_from_true = Motion(1, {0, 0, 1}, {0.5, 0.2, 0});
  PointCloud src = Moved(p.source, moved_from_true);
  // A third more points, all 0.5 to 1.5 mm above the surface on one side.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> off(0.5f, 1.5f);
  const std::size_t n = src.size();
  for (std::size_t i = 0; i < n; i += 3) {
    const Eigen::Vector3f q = p.source.positions[i];
    if (q.x() < 0) continue;
    src.positions.push_back((moved_from_true * (q + off(rng) * Eigen::Vector3f::UnitZ()).cast<double>()).cast<float>());
  }
  IcpOptions tukey;
  tukey.max_correspondence_mm = 4;
  tukey.kernel_scale_mm = 0.3;
  IcpOptions l2 = tukey;
  l2.kernel = RobustKernel::kL2;
  const Rigid3d e_tukey = AlignPointToPlane(src, p.target, index, Rigid3d::Identity(), tukey).target_from_source * moved_from_true;
  const Rigid3d e_l2 = AlignPointToPlane(src, p.target, index, Rigid3d::Identity(), l2).target_from_source * moved_from_true;
  EXPECT_LT(e_tukey.translation().norm(), 0.02);
  EXPECT_GT(e_l2.translation().norm(), 3 * e_tukey.translation().norm());
}

TEST(Icp, BadInputIsNamed) {
  const Pair p = MakePair();
  const KnnIndex index(p.target.positions);
  PointCloud bare = p.target;
  bare.normals.clear();
  EXPECT_THROW(AlignPointToPlane(p.source, bare, index, Rigid3d::Identity()), InputError);
  IcpOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(AlignPointToPlane(p.source, p.target, index, Rigid3d::Identity(), bad), InputError);
}

// Far beyond the correspondence distance: a failed result that says why, not an
// exception for every caller to swallow, and not a silent identity.
TEST(Icp, TooFewPairsIsAnOutcome) {
  const Pair p = MakePair();
  const KnnIndex index(p.target.positions);
  const Rigid3d far = Motion(0, {0, 0, 1}, {500, 0, 0});
  const IcpResult r = AlignPointToPlane(p.source, p.target, index, far);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.too_few_pairs);
  EXPECT_NE(r.failure.find("point pairs within"), std::string::npos) << r.failure;
  EXPECT_FALSE(r.converged);
  const IcpResult near = AlignPointToPlane(p.source, p.target, index, Rigid3d::Identity());
  EXPECT_TRUE(near.ok());
  EXPECT_TRUE(near.failure.empty());
}

TEST(Icp, EstimatedNormalsOfAPlaneFaceTheViewpoint) {
  PointCloud c;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-10, 10);
  for (int i = 0; i < 2000; ++i) c.positions.emplace_back(u(rng), u(rng), 0.3f * u(rng) / 10 + 0.05f * u(rng) / 10);
  for (auto& q : c.positions) q.z() = 0.01f * q.x();  // a slightly tilted plane
  EstimateNormals(&c, 16, {0, 0, 100});
  const Eigen::Vector3f expected = Eigen::Vector3f(-0.01f, 0, 1).normalized();
  for (const auto& n : c.normals) EXPECT_GT(n.dot(expected), 0.9999f);
  EstimateNormals(&c, 16, {0, 0, -100});
  for (const auto& n : c.normals) EXPECT_LT(n.dot(expected), -0.9999f);
}

}  // namespace
}  // namespace sherd
