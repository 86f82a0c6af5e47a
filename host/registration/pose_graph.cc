// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/pose_graph.h"

#include <Eigen/Cholesky>

#include "common/base/error.h"

namespace sherd {

void PoseGraphOptions::Check() const {
  SHERD_CHECK_INPUT(max_iterations >= 1, "pose graph: max iterations must be >= 1");
  SHERD_CHECK_INPUT(convergence > 0, "pose graph: convergence threshold must be positive");
}

namespace {

Vector6d Residual(const Rigid3d& xi, const Rigid3d& xj, const Rigid3d& z) { return LogRigid(xi.inverse() * xj * z.inverse()); }

double Cost(const std::vector<Rigid3d>& x, const std::vector<PoseGraphEdge>& edges) {
  double c = 0;
  for (const auto& e : edges) {
    const Vector6d r = Residual(x[e.i], x[e.j], e.i_from_j);
    c += r.dot(e.information * r);
  }
  return c;
}

}  // namespace

PoseGraphReport OptimisePoseGraph(std::vector<Rigid3d>* poses, const std::vector<PoseGraphEdge>& edges,
                                  const PoseGraphOptions& o) {
  o.Check();
  std::vector<Rigid3d>& x = *poses;
  const int n = int(x.size());
  SHERD_CHECK_INPUT(o.fixed_node >= 0 && o.fixed_node < n, "pose graph: fixed node ", o.fixed_node, " of ", n);
  for (const auto& e : edges)
    SHERD_CHECK_INPUT(e.i >= 0 && e.i < n && e.j >= 0 && e.j < n && e.i != e.j, "pose graph: edge ", e.i, "-", e.j,
                      " names a node outside 0..", n - 1);
  PoseGraphReport report;
  report.initial_cost = Cost(x, edges);
  // Numeric Jacobians (left perturbations X <- Exp(d) X): a graph of a few dozen views
  // makes this cost nothing, and it keeps the residual's exact form in one place.
  const double h = 1e-5;
  for (report.iterations = 1; report.iterations <= o.max_iterations; ++report.iterations) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6 * n, 6 * n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(6 * n);
    for (const auto& e : edges) {
      const Vector6d r = Residual(x[e.i], x[e.j], e.i_from_j);
      Eigen::Matrix<double, 6, 12> jac;
      for (int k = 0; k < 6; ++k) {
        Vector6d d = Vector6d::Zero();
        d[k] = h;
        jac.col(k) = (Residual(ExpRigid(d) * x[e.i], x[e.j], e.i_from_j) -
                      Residual(ExpRigid(-d) * x[e.i], x[e.j], e.i_from_j)) / (2 * h);
        jac.col(6 + k) = (Residual(x[e.i], ExpRigid(d) * x[e.j], e.i_from_j) -
                          Residual(x[e.i], ExpRigid(-d) * x[e.j], e.i_from_j)) / (2 * h);
      }
      const Eigen::Matrix<double, 12, 12> jtj = jac.transpose() * e.information * jac;
      const Eigen::Matrix<double, 12, 1> jtr = jac.transpose() * e.information * r;
      const int idx[2] = {6 * e.i, 6 * e.j};
      for (int u = 0; u < 2; ++u) {
        b.segment<6>(idx[u]) += jtr.segment<6>(6 * u);
        for (int v = 0; v < 2; ++v) a.block<6, 6>(idx[u], idx[v]) += jtj.block<6, 6>(6 * u, 6 * v);
      }
    }
    // The gauge: the fixed node's rows and columns become the identity with no right side.
    const int f = 6 * o.fixed_node;
    a.middleRows(f, 6).setZero();
    a.middleCols(f, 6).setZero();
    a.block<6, 6>(f, f).setIdentity();
    b.segment<6>(f).setZero();
    const Eigen::VectorXd step = a.ldlt().solve(-b);
    if (!step.allFinite()) throw Error("pose graph: the system is singular (a view joined by no edge?)");
    for (int k = 0; k < n; ++k) x[k] = ExpRigid(step.segment<6>(6 * k)) * x[k];
    if (step.norm() < o.convergence) break;
  }
  report.iterations = std::min(report.iterations, o.max_iterations);
  report.final_cost = Cost(x, edges);
  return report;
}

}  // namespace sherd
