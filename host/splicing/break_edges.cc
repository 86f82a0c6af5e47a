// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/break_edges.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"

namespace sherd {

void BreakEdgeOptions::Check() const {
  SHERD_CHECK_INPUT(key_spacing > 0 && tangent_radius > 0 && reach > 0, "break edges: spacings must be positive");
  SHERD_CHECK_INPUT(side_inner >= 0 && side_outer > side_inner, "break edges: need 0 <= side inner < side outer");
  SHERD_CHECK_INPUT(min_dihedral_deg > 0 && min_dihedral_deg < 90, "break edges: min dihedral in (0, 90)");
  SHERD_CHECK_INPUT(dihedral_tolerance_deg > 0 && normal_tolerance_deg > 0, "break edges: tolerances must be positive");
  SHERD_CHECK_INPUT(vote_rotation_deg > 0 && vote_translation > 0, "break edges: vote bins must be positive");
  SHERD_CHECK_INPUT(tries >= 1 && poses >= 1 && refine_rounds >= 0,
                    "break edges: tries and poses must be >= 1, refine rounds >= 0");
}

BreakEdges FindBreakEdges(const AnalysedFragment& f, const KnnIndex& sample_index, const BreakEdgeOptions& o) {
  o.Check();
  const double s = f.spacing_mm;
  BreakEdges out;
  PointCloud line;
  for (std::size_t i = 0; i < f.sample.size(); ++i)
    if (f.feature_line[i]) line.positions.push_back(f.sample.positions[i]), line.normals.push_back(f.sample.normals[i]);
  if (line.empty()) return out;
  const PointCloud keys = SampleOnePerCell(line, o.key_spacing * s);
  const KnnIndex line_index(line.positions);
  const float min_sin = float(std::sin(o.min_dihedral_deg * M_PI / 180));
  const float inner2 = float(o.side_inner * o.side_inner * s * s);
  const float same_side = float(std::cos(45 * M_PI / 180));
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const Eigen::Vector3f& p = keys.positions[k];
    sample_index.Radius(p, float(o.side_outer * s), &nb, &d2, false);
    // Each side's normal: the mean over the side's points that face the way its nearest
    // point does. Across a thin wall the ring reaches the other face of the wall too, whose
    // normals would cancel the near face's (a wall of 4 spacings: 20-50 degrees off).
    std::uint32_t near_wall = 0, near_face = 0;
    float wall_d2 = 1e30f, face_d2 = 1e30f;
    for (std::size_t q = 0; q < nb.size(); ++q) {
      const std::uint32_t j = nb[q];
      if (f.feature_line[j] || d2[q] < inner2) continue;
      if (f.fracture[j] && d2[q] < face_d2) face_d2 = d2[q], near_face = j;
      if (!f.fracture[j] && d2[q] < wall_d2) wall_d2 = d2[q], near_wall = j;
    }
    if (face_d2 == 1e30f || wall_d2 == 1e30f) continue;
    Eigen::Vector3f wall = Eigen::Vector3f::Zero(), face = Eigen::Vector3f::Zero();
    for (std::size_t q = 0; q < nb.size(); ++q) {
      const std::uint32_t j = nb[q];
      if (f.feature_line[j] || d2[q] < inner2) continue;
      const Eigen::Vector3f& n = f.sample.normals[j];
      if (f.fracture[j] && n.dot(f.sample.normals[near_face]) > same_side) face += n;
      if (!f.fracture[j] && n.dot(f.sample.normals[near_wall]) > same_side) wall += n;
    }
    wall.normalize(), face.normalize();
    if (wall.cross(face).norm() < min_sin) continue;
    // The line's direction: its points' principal axis, in the wall's tangent plane,
    // turned so that wall x tangent points into the face.
    line_index.Radius(p, float(o.tangent_radius * s), &nb, &d2, false);
    if (nb.size() < 4) continue;
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (auto j : nb) mean += line.positions[j];
    mean /= float(nb.size());
    Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
    for (auto j : nb) cov += (line.positions[j] - mean) * (line.positions[j] - mean).transpose();
    Eigen::Vector3f tangent = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f>(cov).eigenvectors().col(2);
    tangent -= tangent.dot(wall) * wall;
    if (tangent.norm() < 0.5f) continue;  // the line runs along the wall's normal: no edge
    tangent.normalize();
    if (wall.cross(tangent).dot(face) < 0) tangent = -tangent;
    out.cloud->positions.push_back(p);
    out.cloud->normals.push_back(face);
    out.wall.push_back(wall);
    out.tangent.push_back(tangent);
  }
  if (!out.cloud->empty()) out.index = std::make_unique<KnnIndex>(out.cloud->positions);
  return out;
}

long EdgeSupport(const BreakEdges& a, const BreakEdges& b, const Rigid3d& b_from_a, double s,
                 const BreakEdgeOptions& o) {
  if (a.size() == 0 || b.size() == 0) return 0;
  const float reach2 = float(o.reach * o.reach * s * s);
  const float agree = float(std::cos(o.normal_tolerance_deg * M_PI / 180));
  const Eigen::Matrix3f r = b_from_a.linear().cast<float>();
  const Eigen::Vector3f t = b_from_a.translation().cast<float>();
  long support = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    float d2 = 0;
    std::uint32_t j = 0;
    support += b.index->NearestWithin(r * a.points().positions[i] + t, reach2, &j, &d2) &&
               (r * a.wall[i]).dot(b.wall[j]) >= agree &&
               (r * a.points().normals[i]).dot(b.points().normals[j]) <= -agree;
  }
  return support;
}

namespace {

// Columns: `first`, `second` made orthogonal to it, their cross product.
Eigen::Matrix3d Frame(const Eigen::Vector3f& first, const Eigen::Vector3f& second) {
  const Eigen::Vector3d x = first.cast<double>().normalized();
  const Eigen::Vector3d y = (second.cast<double>() - second.cast<double>().dot(x) * x).normalized();
  Eigen::Matrix3d f;
  f.col(0) = x, f.col(1) = y, f.col(2) = x.cross(y);
  return f;
}

// A bin's mean pose is still some degrees off: a few rounds of pairing each edge point with
// the nearest of B's (walls and faces agreeing loosely) and fitting the motion to them. Each
// point stands with a second one a few spacings out along its wall's normal, so that the
// fit also turns the walls onto each other, not only the lines.
Rigid3d RefineOnEdges(const BreakEdges& a, const BreakEdges& b, Rigid3d t, double s, const BreakEdgeOptions& o) {
  const float reach2 = float(4 * o.reach * o.reach * s * s);
  const float agree = float(std::cos(2 * o.normal_tolerance_deg * M_PI / 180));
  const float lever = float(3 * s);
  std::vector<Eigen::Vector3f> from, to;
  for (int round = 0; round < o.refine_rounds; ++round) {
    from.clear(), to.clear();
    const Eigen::Matrix3f r = t.linear().cast<float>();
    const Eigen::Vector3f tr = t.translation().cast<float>();
    for (std::size_t i = 0; i < a.size(); ++i) {
      float d2 = 0;
      std::uint32_t j = 0;
      if (!b.index->NearestWithin(r * a.points().positions[i] + tr, reach2, &j, &d2) ||
          (r * a.wall[i]).dot(b.wall[j]) < agree || (r * a.points().normals[i]).dot(b.points().normals[j]) > -agree)
        continue;
      from.push_back(a.points().positions[i]), to.push_back(b.points().positions[j]);
      from.push_back(a.points().positions[i] + lever * a.wall[i]),
          to.push_back(b.points().positions[j] + lever * b.wall[j]);
    }
    if (from.size() < 6) break;
    t = FitRigid(from, to);
  }
  return t;
}

struct Bin {
  long count = 0;
  Eigen::Vector4d q = Eigen::Vector4d::Zero();  // sum of the poses' quaternions, one hemisphere
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  // sum of where they put A's centre
};

}  // namespace

std::vector<EdgePose> MatchBreakEdges(const BreakEdges& a, const BreakEdges& b, double s, const BreakEdgeOptions& o) {
  o.Check();
  std::vector<EdgePose> out;
  if (a.size() < 5 || b.size() < 5) return out;
  const Eigen::Vector3d centre = Centroid(a.points().positions);
  // At a true pair R takes A's wall to B's wall and A's line direction to B's reversed
  // (A's face turns to face B's, so "wall x tangent into the face" flips).
  std::vector<Eigen::Matrix3d> frame_a(a.size()), frame_b(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) frame_a[i] = Frame(a.wall[i], a.tangent[i]).transpose();
  for (std::size_t j = 0; j < b.size(); ++j) frame_b[j] = Frame(b.wall[j], -b.tangent[j]);

  // Every pair whose wall and face meet at the same angle votes for its pose, binned by
  // rotation vector and by where it puts A's centre; each bin sums its poses, so that
  // its mean, not one noisy pair, is what gets counted.
  const float dihedral_tol = float(std::sin(o.dihedral_tolerance_deg * M_PI / 180));
  std::vector<float> cos_b(b.size());  // B's wall against its face turned over
  for (std::size_t j = 0; j < b.size(); ++j) cos_b[j] = -b.wall[j].dot(b.points().normals[j]);
  const double rot_bin = o.vote_rotation_deg * M_PI / 180, move_bin = o.vote_translation * s;
  std::unordered_map<std::uint64_t, Bin> votes;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const float ca = a.wall[i].dot(a.points().normals[i]);
    for (std::size_t j = 0; j < b.size(); ++j) {
      if (std::abs(ca - cos_b[j]) > dihedral_tol) continue;
      const Eigen::Matrix3d r = frame_b[j] * frame_a[i];
      const Eigen::Vector3d c =
          b.points().positions[j].cast<double>() + r * (centre - a.points().positions[i].cast<double>());
      // The rotation vector from the quaternion (w >= 0, as an angle-axis has it).
      Eigen::Quaterniond qr(r);
      if (qr.w() < 0) qr.coeffs() = -qr.coeffs();
      const double half = qr.vec().norm();
      const Eigen::Vector3d rv =
          half < 1e-12 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(2 * std::atan2(half, qr.w()) / half * qr.vec());
      std::uint64_t key = 0;
      for (int d = 0; d < 3; ++d) key = key * 4099 + std::uint64_t(std::int64_t(std::floor(rv[d] / rot_bin)) + 2048);
      for (int d = 0; d < 3; ++d)
        key = key * 1000003 + std::uint64_t(std::int64_t(std::floor(c[d] / move_bin)) + 500000);
      Bin& bin = votes[key];
      Eigen::Vector4d q = qr.coeffs();
      if (bin.count > 0 && q.dot(bin.q) < 0) q = -q;
      bin.count += 1, bin.q += q, bin.c += c;
    }
  }
  std::vector<const Bin*> bins;
  for (const auto& [key, bin] : votes)
    if (bin.count >= 2) bins.push_back(&bin);
  // Ties broken by position, so the result does not depend on the hash map's order.
  std::sort(bins.begin(), bins.end(), [](const Bin* x, const Bin* y) {
    if (x->count != y->count) return x->count > y->count;
    return std::lexicographical_compare(x->c.data(), x->c.data() + 3, y->c.data(), y->c.data() + 3);
  });
  if (int(bins.size()) > o.tries) bins.resize(std::size_t(o.tries));

  std::vector<EdgePose> found;
  for (const Bin* bin : bins) {
    Rigid3d t = Rigid3d::Identity();
    t.linear() = Eigen::Quaterniond(Eigen::Vector4d(bin->q.normalized())).toRotationMatrix();
    t.translation() = bin->c / double(bin->count) - t.linear() * centre;
    t = RefineOnEdges(a, b, t, s, o);
    const long support = EdgeSupport(a, b, t, s, o);
    if (support >= 3) found.push_back({t, support});
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const EdgePose& x, const EdgePose& y) { return x.support > y.support; });
  for (const auto& p : found) {
    bool distinct = true;
    for (const auto& q : out) distinct = distinct && !SamePose(q.b_from_a, p.b_from_a, centre, 5 * M_PI / 180, 3 * s);
    if (distinct) out.push_back(p);
    if (int(out.size()) >= o.poses) break;
  }
  return out;
}

}  // namespace sherd
