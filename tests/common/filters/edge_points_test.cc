// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/filters/edge_points.h"

#include <gtest/gtest.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <random>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"
#include "host/registration/icp.h"

namespace sherd {
namespace {

// A 100 x 100 grid, 0.5 mm apart, on a gentle slope (so z takes many grey levels),
// jittered so no neighbourhood is exactly symmetric.
PointCloud Grid(std::mt19937& rng) {
  std::uniform_real_distribution<float> j(-0.05f, 0.05f);
  PointCloud c;
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) {
      const float px = 0.5f * float(x) + j(rng), py = 0.5f * float(y) + j(rng);
      c.positions.emplace_back(px, py, 0.1f * px);
    }
  return c;
}

bool NearBorder(const Eigen::Vector3f& p, float within) {
  return p.x() < within || p.y() < within || p.x() > 49.5f - within || p.y() > 49.5f - within;
}

TEST(EdgePoints, OtsuFindsTheRimOfAPatch) {
  std::mt19937 rng(1);
  const PointCloud c = Grid(rng);
  const KnnIndex index(c.positions);
  EdgePointsReport r;
  const auto edges = EdgePointsOtsu(c, index, 16, &r);
  EXPECT_EQ(r.edge_points, long(edges.size()));
  EXPECT_GT(r.threshold_mm, 0);
  long on_rim = 0;
  for (auto i : edges) on_rim += NearBorder(c.positions[i], 1.6f);
  // The rim: 4 x 100 points in the outermost row, about as many in the next two.
  EXPECT_GT(edges.size(), 300u);
  EXPECT_LT(edges.size(), 1600u);
  EXPECT_GT(double(on_rim) / double(edges.size()), 0.95);
}

TEST(EdgePoints, BoundaryFlagsTheRimAndNotTheInside) {
  std::mt19937 rng(2);
  const PointCloud c = Grid(rng);
  const KnnIndex index(c.positions);
  const BoundaryTest flag(c, index);
  long rim = 0, rim_flagged = 0, inside_flagged = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (NearBorder(c.positions[i], 0.3f)) {
      ++rim;
      rim_flagged += flag(std::uint32_t(i));
    } else if (!NearBorder(c.positions[i], 1.6f)) {
      inside_flagged += flag(std::uint32_t(i));
    }
  }
  EXPECT_EQ(rim_flagged, rim);
  EXPECT_EQ(inside_flagged, 0);
}

TEST(EdgePoints, BoundaryTestAnswersTheSameInAnyOrder) {
  std::mt19937 rng(3);
  const PointCloud c = Grid(rng);
  const KnnIndex index(c.positions);
  const BoundaryTest in_order(c, index);
  std::vector<std::uint8_t> flag(c.size());
  for (std::uint32_t i = 0; i < flag.size(); ++i) flag[i] = in_order(i);
  const BoundaryTest test(c, index);
  ASSERT_EQ(test.size(), c.size());
  std::vector<std::uint32_t> order(c.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::uint8_t> asked(c.size(), 9);
  tbb::parallel_for(std::size_t(0), order.size(), [&](std::size_t k) {
    asked[order[k]] = test(order[k]);
    asked[order[k]] = test(order[k]);  // the kept answer
  });
  EXPECT_EQ(asked, flag);
  EXPECT_GT(std::count(flag.begin(), flag.end(), 1), 300);
}

TEST(EdgePoints, EdgeFirstIcpRecoversAMotion) {
  TriangleMesh m = MakeSherd();
  m.ComputeVertexNormals();
  const PointCloud target = m.ToPointCloud();
  PointCloud source;
  Rigid3d moved = Rigid3d::Identity();
  moved.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d(0.2, 1, 0.4).normalized()).toRotationMatrix();
  moved.translation() = Eigen::Vector3d(0.6, -0.4, 0.8);
  for (const auto& t : m.triangles)
    source.positions.push_back((moved * ((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3).cast<double>()).cast<float>());
  const KnnIndex source_index(source.positions), target_index(target.positions);
  IcpOptions o;
  o.max_correspondence_mm = 4;
  o.kernel_scale_mm = 1;
  EdgeIcpReport rep;
  const IcpResult r = AlignEdgePointsFirst(source, source_index, target, target_index, Rigid3d::Identity(), o, 5, &rep);
  EXPECT_GT(rep.edge_points, 0);
  EXPECT_LT(rep.edge_points, long(source.size()) / 2);
  const Rigid3d error = r.target_from_source * moved;
  EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.02);
  EXPECT_LT(error.translation().norm(), 0.02);
}

TEST(EdgePoints, BadInputIsRefused) {
  PointCloud c;
  c.positions.assign(20, Eigen::Vector3f::Zero());
  const KnnIndex index(c.positions);
  EXPECT_THROW(EdgePointsOtsu(c, index, 2), InputError);
  PointCloud other = c;
  other.positions.resize(10);
  EXPECT_THROW(BoundaryTest(other, index), InputError);
}

}  // namespace
}  // namespace sherd
