// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/pose_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/base/error.h"

namespace sherd {
namespace {

Rigid3d RandomMotion(std::mt19937& rng, double deg, double mm) {
  std::normal_distribution<double> g(0, 1);
  Vector6d xi;
  xi.head<3>() = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * deg * M_PI / 180;
  xi.tail<3>() = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * mm;
  return ExpRigid(xi);
}

// A ring of n poses around a turntable, 400 mm out, as the views of a scan.
std::vector<Rigid3d> Ring(int n) {
  std::vector<Rigid3d> x;
  for (int k = 0; k < n; ++k) {
    Rigid3d t = Rigid3d::Identity();
    t.translation() = Eigen::Vector3d(400, 0, 100);
    x.push_back(RotZ(2 * M_PI * k / n) * t);
  }
  return x;
}

double MaxRotationErrorDeg(const std::vector<Rigid3d>& a, const std::vector<Rigid3d>& b) {
  double m = 0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, RotationAngle(a[k].inverse() * b[k]) * 180 / M_PI);
  return m;
}

TEST(PoseGraph, LogAndExpAreInverse) {
  std::mt19937 rng(1);
  for (int k = 0; k < 20; ++k) {
    const Rigid3d t = RandomMotion(rng, 170.0 * k / 20, 50);
    EXPECT_LT((ExpRigid(LogRigid(t)).matrix() - t.matrix()).norm(), 1e-9);
  }
}

TEST(PoseGraph, ExactEdgesRecoverEveryPoseFromAPerturbedStart) {
  const int n = 24;
  const auto truth = Ring(n);
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i < n; ++i)
    for (int d = 1; d <= 2; ++d) {
      PoseGraphEdge e;
      e.i = i, e.j = (i + d) % n;
      e.i_from_j = truth[std::size_t(e.i)].inverse() * truth[std::size_t(e.j)];
      edges.push_back(e);
    }
  std::mt19937 rng(2);
  auto x = truth;
  for (int k = 1; k < n; ++k) x[std::size_t(k)] = RandomMotion(rng, 3, 5) * x[std::size_t(k)];
  const auto report = OptimisePoseGraph(&x, edges);
  EXPECT_LT(report.final_cost, 1e-12);
  EXPECT_GT(report.initial_cost, 1.0);
  EXPECT_LT(MaxRotationErrorDeg(x, truth), 1e-5);
  for (int k = 0; k < n; ++k) EXPECT_LT((x[std::size_t(k)].translation() - truth[std::size_t(k)].translation()).norm(), 1e-5);
}

// Edges with a steady bias (a turntable whose steps are a little short) and noise:
// chaining piles the loop's error up towards the last view; the graph closes the loop and
// spreads what is left.
TEST(PoseGraph, LoopClosureBeatsChainingBiasedEdges) {
  const int n = 24;
  const auto truth = Ring(n);
  std::mt19937 rng(3);
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i < n; ++i) {
    PoseGraphEdge e;
    e.i = i, e.j = (i + 1) % n;
    Vector6d bias = Vector6d::Zero();
    bias[2] = 0.03 * M_PI / 180;
    e.i_from_j = ExpRigid(bias) * RandomMotion(rng, 0.03, 0.03) * truth[std::size_t(e.i)].inverse() * truth[std::size_t(e.j)];
    // Information as the noise has it: 0.05 deg in rotation, 0.05 mm in translation.
    e.information.diagonal() << Eigen::Vector3d::Constant(std::pow(0.05 * M_PI / 180, -2)), Eigen::Vector3d::Constant(400);
    edges.push_back(e);
  }
  std::vector<Rigid3d> chained = {truth[0]};
  for (int i = 0; i + 1 < n; ++i) chained.push_back(chained.back() * edges[std::size_t(i)].i_from_j);
  auto x = chained;
  OptimisePoseGraph(&x, edges);
  const double chained_error = MaxRotationErrorDeg(chained, truth), graph_error = MaxRotationErrorDeg(x, truth);
  EXPECT_LT(graph_error, 0.5 * chained_error) << graph_error << " vs " << chained_error;
  EXPECT_GT(chained_error, 0.4);
  EXPECT_LT((x[0].matrix() - truth[0].matrix()).norm(), 1e-12);  // the gauge stays put
}

// The information matrix decides who gives way: a firm edge barely moves, a loose one
// takes the disagreement.
TEST(PoseGraph, InformationWeighsTheEdges) {
  auto truth = Ring(3);
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i < 3; ++i) {
    PoseGraphEdge e;
    e.i = i, e.j = (i + 1) % 3;
    e.i_from_j = truth[std::size_t(e.i)].inverse() * truth[std::size_t(e.j)];
    edges.push_back(e);
  }
  Vector6d bump = Vector6d::Zero();
  bump[2] = 0.01;
  edges[2].i_from_j = ExpRigid(bump) * edges[2].i_from_j;  // the loop edge disagrees by 0.57 deg
  edges[0].information *= 1e6;
  edges[1].information *= 1e6;
  auto x = truth;
  OptimisePoseGraph(&x, edges);
  EXPECT_LT(MaxRotationErrorDeg(x, truth), 1e-3);
}

TEST(PoseGraph, BadEdgesAreNamed) {
  std::vector<Rigid3d> x(3, Rigid3d::Identity());
  PoseGraphEdge e;
  e.i = 0, e.j = 5;
  try {
    OptimisePoseGraph(&x, {e});
    FAIL();
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("0-5"), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace sherd
