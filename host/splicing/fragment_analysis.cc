// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/fragment_analysis.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <opencv2/core.hpp>
#include <random>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"
#include "common/io/obj.h"
#include "host/registration/icp.h"

namespace sherd {

void AnalysisOptions::Check() const {
  SHERD_CHECK_INPUT(spacing_mm > 0, "fragment analysis: spacing must be positive");
  SHERD_CHECK_INPUT(!scales.empty(), "fragment analysis: needs at least one scale");
  for (double s : scales) SHERD_CHECK_INPUT(s >= 2, "fragment analysis: scales are radii in spacings, >= 2");
  SHERD_CHECK_INPUT(smoothing_passes >= 0, "fragment analysis: smoothing passes must be >= 0");
  SHERD_CHECK_INPUT(strip_radius >= 3, "fragment analysis: strip radius is in spacings, >= 3");
  SHERD_CHECK_INPUT(smooth_strip_cut >= 0 && noise_floor_factor >= 0,
                    "fragment analysis: smooth strip cut and noise floor factor must be >= 0");
  SHERD_CHECK_INPUT(small_face_width >= 0 && small_face_points >= 0,
                    "fragment analysis: small face width and points must be >= 0 (0: no small-face test)");
  SHERD_CHECK_INPUT(0 <= min_fracture_share && min_fracture_share < max_fracture_share && max_fracture_share <= 1,
                    "fragment analysis: need 0 <= min share < max share <= 1");
}

AnalysedFragment ReadFragment(const std::filesystem::path& file) {
  AnalysedFragment f;
  f.file = file;
  f.name = file.stem().string();
  f.mesh = ReadMesh(file);
  if (f.mesh.triangles.empty()) {
    f.input.positions = std::move(f.mesh.vertices);
    f.input.normals = std::move(f.mesh.normals);
    f.mesh = {};
  } else {
    f.mesh.Check();
    f.input = f.mesh.ToPointCloud();
  }
  f.input.Check();
  SHERD_CHECK_INPUT(f.input.size() >= 100, file.string(), ": only ", f.input.size(), " points; a fragment needs 100 or more");
  return f;
}

PointCloud SampleSurface(const TriangleMesh& mesh, double spacing) {
  // Four candidates per cell on average, then the one nearest each cell's centre: even
  // spacing without the clumps of plain random sampling.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  PointCloud dense;
  const double per_area = 4 / (spacing * spacing);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[std::size_t(t[0])].cast<double>(), b = mesh.vertices[std::size_t(t[1])].cast<double>(),
                          c = mesh.vertices[std::size_t(t[2])].cast<double>();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    if (area <= 0) continue;
    const Eigen::Vector3f n = (cr / (2 * area)).cast<float>();
    const double expected = area * per_area;
    int count = int(expected);
    if (u(rng) < expected - count) ++count;
    for (int k = 0; k < count; ++k) {
      double s = u(rng), r = u(rng);
      if (s + r > 1) s = 1 - s, r = 1 - r;
      dense.positions.push_back((a + s * (b - a) + r * (c - a)).cast<float>());
      dense.normals.push_back(n);
    }
  }
  return SampleOnePerCell(dense, spacing);
}

double AutoSpacing(const std::vector<AnalysedFragment>& fragments, int points_per_fragment) {
  SHERD_CHECK_INPUT(!fragments.empty() && points_per_fragment > 0, "auto spacing: no fragments");
  double area = 0;
  for (const auto& f : fragments) {
    if (!f.mesh.empty()) {
      area += f.mesh.SurfaceArea();
      continue;
    }
    // A cloud's area from its mean neighbour distance, on a subset.
    const KnnIndex index(f.input.positions);
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    double sum = 0;
    int n = 0;
    const std::size_t step = std::max<std::size_t>(1, f.input.size() / 500);
    for (std::size_t i = 0; i < f.input.size(); i += step, ++n) {
      index.Knn(f.input.positions[i], 2, &idx, &d2);
      sum += d2.size() > 1 ? std::sqrt(double(d2[1])) : 0;
    }
    const double d = sum / std::max(1, n);
    area += double(f.input.size()) * d * d;
  }
  return std::sqrt(area / (double(fragments.size()) * points_per_fragment));
}

namespace {

// Outward normals for a cloud that has none (Hoppe et al. 1992): principal axes of 16
// neighbours, then one orientation carried over a maximum spanning tree of the
// neighbour graph weighted by |n_i . n_j|, so that it turns with the surface rather than
// jumping across a thin wall, from a seed whose normal must point out: the point
// farthest along +x, whose normal has a positive x. Each connected part gets its own seed.
void OrientOutward(PointCloud* cloud, const KnnIndex& index) {
  EstimateNormals(cloud, index, 16);
  const std::size_t n = cloud->size();
  std::vector<std::vector<std::uint32_t>> nbs(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    std::vector<float> d2;
    index.Knn(cloud->positions[i], 10, &nbs[i], &d2);
  });
  std::vector<std::uint8_t> done(n, 0);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t a, std::uint32_t b) { return cloud->positions[a].x() > cloud->positions[b].x(); });
  using Item = std::pair<float, std::pair<std::uint32_t, std::uint32_t>>;  // weight, (from, to)
  for (std::uint32_t seed : order) {
    if (done[seed]) continue;
    if (cloud->normals[seed].x() < 0) cloud->normals[seed] = -cloud->normals[seed];
    done[seed] = 1;
    std::priority_queue<Item> heap;
    auto push = [&](std::uint32_t i) {
      for (auto j : nbs[i])
        if (!done[j]) heap.push({std::abs(cloud->normals[i].dot(cloud->normals[j])), {i, j}});
    };
    push(seed);
    while (!heap.empty()) {
      const auto [from, to] = heap.top().second;
      heap.pop();
      if (done[to]) continue;
      if (cloud->normals[to].dot(cloud->normals[from]) < 0) cloud->normals[to] = -cloud->normals[to];
      done[to] = 1;
      push(to);
    }
  }
}

struct LocalShape {
  float k1 = 0, k2 = 0, residual = 0;  // residual: RMS of the quadric fit, mm
};

// z = a x^2 + b xy + c y^2 + d x + e y + f in the tangent frame of point i: the
// curvatures are the eigenvalues of the second fundamental form [2a b; b 2c] (sign:
// convex along the outward normal is positive), the fit's residual is the roughness.
LocalShape FitQuadric(const PointCloud& s, std::size_t i, const std::vector<std::uint32_t>& nb,
                      const std::vector<float>& d2, float r2) {
  LocalShape out;
  const Eigen::Vector3d p = s.positions[i].cast<double>();
  Eigen::Vector3d n = s.normals[i].cast<double>().normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
  // Only neighbours facing about the same way: across a fragment's edge (the crease where
  // a break meets the intact surface) or through a thin wall, a quadric cannot fit, and
  // every point near an edge would look rough.
  double ztz = 0;
  std::size_t same = 0;
  for (std::size_t k = 0; k < nb.size(); ++k) {
    const std::uint32_t j = nb[k];
    if (d2[k] >= r2 || s.normals[j].dot(s.normals[i]) <= 0.6f) continue;
    const Eigen::Vector3d d = s.positions[j].cast<double>() - p;
    const double x = d.dot(u), y = d.dot(v), z = d.dot(n);
    Eigen::Matrix<double, 6, 1> row;
    row << x * x, x * y, y * y, x, y, 1;
    ata += row * row.transpose();
    atb += row * z;
    ztz += z * z;
    ++same;
  }
  if (same < 10) return out;
  const Eigen::Matrix<double, 6, 1> q = (ata + 1e-9 * ata.trace() * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(atb);
  // The residual from the normal equations, |Aq - z|^2 = z'z - 2 q'A'z + q'A'Aq, without a
  // second pass over the neighbours.
  const double sse = std::max(0.0, ztz - 2 * q.dot(atb) + q.dot(ata * q));
  Eigen::Matrix2d h;
  h << -2 * q[0], -q[1], -q[1], -2 * q[2];
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(h).eigenvalues();
  out.k1 = float(ev[1]), out.k2 = float(ev[0]);
  out.residual = float(std::sqrt(sse / double(same)));
  return out;
}

// The cut between smooth and rough: k-means with two clusters (OpenCV; paper 000 §3.4
// uses k-means to split its points too) on the logarithm of roughness, which spans
// decades; the cut is the geometric mean of the two centres.
double RoughnessCut(const std::vector<float>& values) {
  cv::Mat logs(int(values.size()), 1, CV_32F);
  for (std::size_t i = 0; i < values.size(); ++i) logs.at<float>(int(i)) = std::log(std::max(1e-6f, values[i]));
  cv::Mat labels, centres;
  cv::setRNGSeed(1);  // k-means++ seeding: the same fragment gives the same cut
  cv::kmeans(logs, 2, labels, cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4), 3,
             cv::KMEANS_PP_CENTERS, centres);
  return std::exp(0.5 * (centres.at<float>(0) + centres.at<float>(1)));
}

// How smooth a face is between its creases: the median RMS residual (mm) of quadrics fitted
// over the face's own points within `radius`, on every third point. Across a crease the
// neighbours' normals blend, so the roughness over all neighbours calls any narrow strip
// rough, a lip as much as a break.
double OwnResidual(const AnalysedFragment& f, const KnnIndex& index, const std::vector<int>& region, int id,
                   const std::vector<std::uint32_t>& face, double radius) {
  const float r = float(radius);
  std::vector<std::uint32_t> nb, own;
  std::vector<float> d2, own_d2, values;
  for (std::size_t q = 0; q < face.size(); q += 3) {
    index.Radius(f.sample.positions[face[q]], r, &nb, &d2, false);
    own.clear(), own_d2.clear();
    for (std::size_t k = 0; k < nb.size(); ++k)
      if (region[nb[k]] == id) own.push_back(nb[k]), own_d2.push_back(d2[k]);
    const LocalShape shape = FitQuadric(f.sample, face[q], own, own_d2, r * r);
    if (shape.residual > 0) values.push_back(shape.residual);
  }
  if (values.empty()) return INFINITY;
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(values.size() / 2), values.end());
  return values[values.size() / 2];
}

// Faces, then labels (after Huang et al., SIGGRAPH 2006: a broken piece's surface is faces
// bounded by sharp creases, and a face is intact or fracture as a whole). Faces grow as
// in PCL's RegionGrowing, smoothest seeds first: to a neighbour whose normal (principal
// axis of 16 neighbours: see AnalyseFragment) turns by less than max_turn_deg. A face
// large enough is intact when its median
// roughness is under the cut: a median over hundreds of points separates the two kinds
// far better than any single point. Small faces are what a rough break crumbles into, and
// narrow ones are the strips a break leaves across a wall, unless smooth along their length
// (OwnResidual), for a scan up to its noise: a lip. Returns 1 for fracture.
std::vector<std::uint8_t> LabelFaces(const AnalysedFragment& f, const KnnIndex& index,
                                     const std::vector<std::vector<std::uint32_t>>& nbs, const AnalysisOptions& o) {
  const std::size_t n = f.sample.size();
  const float min_cos = float(std::cos(o.max_turn_deg * M_PI / 180));
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return f.roughness[a] < f.roughness[b]; });
  // Surface variation over the 12 neighbours: high on a crease. Crease points join a face
  // but do not carry it on, so a face does not leak round a rounded edge (PCL's
  // curvature test).
  std::vector<float> variation(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (auto j : nbs[i]) mean += f.sample.positions[j].cast<double>();
    mean /= double(nbs[i].size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (auto j : nbs[i]) {
      const Eigen::Vector3d d = f.sample.positions[j].cast<double>() - mean;
      cov += d * d.transpose();
    }
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov, Eigen::EigenvaluesOnly).eigenvalues();
    variation[i] = float(ev[0] / std::max(1e-30, ev.sum()));
  });
  std::vector<int> region(n, -1);
  std::vector<std::vector<std::uint32_t>> faces;
  for (std::uint32_t seed : order) {
    if (region[seed] >= 0) continue;
    const int id = int(faces.size());
    std::vector<std::uint32_t> face(1, seed);
    region[seed] = id;
    for (std::size_t q = 0; q < face.size(); ++q) {
      const std::uint32_t i = face[q];
      if (q > 0 && variation[i] > o.crease_variation) continue;
      for (auto j : nbs[i])
        if (region[j] < 0 && std::abs(f.sample.normals[i].dot(f.sample.normals[j])) >= min_cos)
          region[j] = id, face.push_back(j);
    }
    faces.push_back(std::move(face));
  }
  // A face's width: twice the largest hop distance (in spacings) from its border, found
  // by a breadth-first sweep inward from the border. A break across a vessel wall is a
  // strip as wide as the wall is thick; an intact face, even one cut up by grooves or
  // handles, is much wider.
  std::vector<int> hops(n, -1);
  std::vector<std::uint32_t> queue;
  for (std::uint32_t i = 0; i < n; ++i) {
    bool border = region[i] < 0;
    for (auto j : nbs[i]) border = border || region[j] != region[i];
    if (border) hops[i] = 0, queue.push_back(i);
  }
  for (std::size_t q = 0; q < queue.size(); ++q)
    for (auto j : nbs[queue[q]])
      if (hops[j] < 0 && region[j] == region[queue[q]]) hops[j] = hops[queue[q]] + 1, queue.push_back(j);
  std::vector<int> width(faces.size(), 0);
  for (std::size_t k = 0; k < faces.size(); ++k)
    for (auto i : faces[k]) width[k] = std::max(width[k], 2 * hops[i]);
  const int widest = faces.empty() ? 0 : *std::max_element(width.begin(), width.end());
  const std::size_t big = std::max<std::size_t>(std::size_t(o.min_region_points), std::size_t(o.min_region_share * double(n)));
  std::vector<std::uint8_t> label(n, 1);
  std::vector<std::size_t> narrow;
  int widest_intact = -1;
  std::vector<float> r;
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const auto& face = faces[k];
    if (face.size() < std::size_t(o.min_region_points)) continue;
    if (face.size() < big && width[k] < o.min_width_share * widest) {
      narrow.push_back(k);
      continue;
    }
    r.clear();
    for (auto i : face) r.push_back(f.roughness[i]);
    std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
    if (r[r.size() / 2] > f.threshold) continue;
    for (auto i : face) label[i] = 0;
    if (widest_intact < 0 || width[k] > width[std::size_t(widest_intact)]) widest_intact = int(k);
  }
  // On a small fragment the walls are hardly wider than the breaks, and a break face can
  // be as wide as the widest: every small face but the widest intact one must be smooth
  // along its length too.
  std::vector<std::size_t> small;
  for (std::size_t k = 0; k < faces.size(); ++k)
    if (int(k) != widest_intact && label[faces[k].front()] == 0 && width[k] < o.small_face_width &&
        faces[k].size() < std::size_t(o.small_face_points))
      small.push_back(k);
  if (narrow.empty() && small.empty()) return label;
  const double radius = o.strip_radius * o.spacing_mm;
  double strip_cut = o.smooth_strip_cut * radius;
  if (widest_intact >= 0) {
    const double floor =
        OwnResidual(f, index, region, widest_intact, faces[std::size_t(widest_intact)], 3 * o.spacing_mm);
    if (std::isfinite(floor)) strip_cut = std::max(strip_cut, o.noise_floor_factor * floor);
  }
  for (std::size_t k : narrow)
    if (OwnResidual(f, index, region, int(k), faces[k], radius) <= strip_cut)
      for (auto i : faces[k]) label[i] = 0;
  for (std::size_t k : small)
    if (OwnResidual(f, index, region, int(k), faces[k], radius) > strip_cut)
      for (auto i : faces[k]) label[i] = 1;
  return label;
}

}  // namespace

std::vector<std::uint8_t> FindRims(const PointCloud& s, const KnnIndex& index, int neighbours, double gap_deg) {
  SHERD_CHECK_INPUT(s.HasNormals(), "rims: the sample has no normals");
  std::vector<std::uint8_t> rim(s.size(), 0);
  const float gap = float(gap_deg * M_PI / 180);
  tbb::parallel_for(std::size_t(0), s.size(), [&](std::size_t i) {
    std::vector<std::uint32_t> nb;
    std::vector<float> d2, angle;
    index.Knn(s.positions[i], neighbours + 1, &nb, &d2);
    const Eigen::Vector3f n = s.normals[i].normalized(), u = n.unitOrthogonal(), v = n.cross(u);
    for (auto j : nb) {
      const Eigen::Vector3f d = s.positions[j] - s.positions[i];
      const float x = d.dot(u), y = d.dot(v);
      if (x * x + y * y > 1e-12f) angle.push_back(std::atan2(y, x));
    }
    if (angle.size() < 3) return;
    std::sort(angle.begin(), angle.end());
    float widest = angle.front() + float(2 * M_PI) - angle.back();
    for (std::size_t k = 1; k < angle.size(); ++k) widest = std::max(widest, angle[k] - angle[k - 1]);
    rim[i] = widest > gap;
  });
  return rim;
}

namespace {

PointCloud Sample(const AnalysedFragment& f, double spacing_mm) {
  if (!f.mesh.empty()) return SampleSurface(f.mesh, spacing_mm);
  PointCloud s = SampleOnePerCell(f.input, spacing_mm);
  s.colors.clear(), s.quality.clear();
  return s;
}

}  // namespace

std::size_t SampleSize(const AnalysedFragment& f, double spacing_mm) { return Sample(f, spacing_mm).size(); }

namespace {

// How far a fracture point lies from its nearest neighbour's tangent plane (a robust
// sigma: 1.4826 x the median): what a true contact leaves at this spacing, from the data's
// noise, roughness and resolution alone. `nbs` are nearest first, the point itself first.
double PlaneSpread(const PointCloud& sample, const std::vector<std::vector<std::uint32_t>>& nbs,
                   const std::vector<std::uint8_t>& fracture) {
  std::vector<float> d;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    if (!fracture[i] || nbs[i].size() < 2) continue;
    const std::uint32_t j = nbs[i][1];
    d.push_back(std::abs(sample.normals[j].dot(sample.positions[i] - sample.positions[j])));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return 1.4826 * double(d[d.size() / 2]);
}

// The labels and what follows from them: the noise on the breaks, the feature lines, the
// fracture faces and areas.
void ApplyLabels(AnalysedFragment* f, const std::vector<std::vector<std::uint32_t>>& nbs, std::vector<std::uint8_t> label) {
  const std::size_t n = f->sample.size();
  f->fracture = label;
  f->noise_mm = PlaneSpread(f->sample, nbs, f->fracture);

  f->feature_line.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (label[i])
      for (auto j : nbs[i]) f->feature_line[i] |= !label[j];
  // Fracture faces: connected fracture regions (flood fill over the neighbour lists),
  // those of 20 points or more counted.
  std::vector<int> region(n, -1);
  f->fracture_faces = 0;
  std::vector<std::uint32_t> stack;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (!label[seed] || region[seed] >= 0) continue;
    int size = 0;
    stack.assign(1, std::uint32_t(seed));
    region[seed] = int(seed);
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      ++size;
      for (auto j : nbs[i])
        if (label[j] && region[j] < 0) region[j] = int(seed), stack.push_back(j);
    }
    f->fracture_faces += size >= 20;
  }
  const double cell = f->spacing_mm * f->spacing_mm;
  f->area_mm2 = double(n) * cell;
  f->fracture_area_mm2 = double(std::accumulate(label.begin(), label.end(), 0L)) * cell;
}

}  // namespace

void AnalyseFragment(AnalysedFragment* f, const AnalysisOptions& o) {
  o.Check();
  f->spacing_mm = o.spacing_mm;
  f->sample = Sample(*f, o.spacing_mm);
  SHERD_CHECK_INPUT(f->sample.size() >= 50, f->file.string(), ": only ", f->sample.size(), " points at ", o.spacing_mm,
                    " spacing (in the file's units); the fragment is too small for it");
  const KnnIndex index(f->sample.positions);
  if (!f->sample.HasNormals()) {
    OrientOutward(&f->sample, index);
  } else {
    // The principal axes of 16 neighbours, turned to the given normals' side: a mesh's
    // facet normals (and a scanner's) are noisy, and point pair features and face growing
    // both compare normals directly.
    PointCloud smooth;
    smooth.positions = f->sample.positions;
    EstimateNormals(&smooth, index, 16);
    for (std::size_t i = 0; i < smooth.size(); ++i)
      f->sample.normals[i] = smooth.normals[i].dot(f->sample.normals[i]) < 0 ? Eigen::Vector3f(-smooth.normals[i]) : smooth.normals[i];
  }
  for (auto& n : f->sample.normals) n.normalize();
  const std::size_t n = f->sample.size();
  f->k1.assign(n, 0), f->k2.assign(n, 0), f->roughness.assign(n, 0);
  if (!o.shape) {  // labels to come from elsewhere (host/thin_shell.h)
    Relabel(f, std::vector<std::uint8_t>(n, 0));
    f->rim = FindRims(f->sample, index);
    return;
  }
  const double largest = *std::max_element(o.scales.begin(), o.scales.end());
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    std::vector<std::uint32_t> nb;
    std::vector<float> d2;
    float sum = 0;
    // One search, at the largest scale, that each smaller one filters.
    index.Radius(f->sample.positions[i], float(largest * o.spacing_mm), &nb, &d2, false);
    for (std::size_t s = 0; s < o.scales.size(); ++s) {
      const double r = o.scales[s] * o.spacing_mm;
      const LocalShape shape = FitQuadric(f->sample, i, nb, d2, float(r * r));
      if (s == 0) f->k1[i] = shape.k1, f->k2[i] = shape.k2;
      sum += shape.residual / float(r);
    }
    f->roughness[i] = sum / float(o.scales.size());
  });

  f->threshold = o.rough_cut > 0 ? o.rough_cut : RoughnessCut(f->roughness);
  std::vector<std::vector<std::uint32_t>> nbs(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    std::vector<float> d2;
    index.Knn(f->sample.positions[i], 12, &nbs[i], &d2);
  });
  std::vector<std::uint8_t> label = LabelFaces(*f, index, nbs, o);
  for (int pass = 0; pass < o.smoothing_passes; ++pass) {
    std::vector<std::uint8_t> next(n);
    for (std::size_t i = 0; i < n; ++i) {
      int votes = 0;
      for (auto j : nbs[i]) votes += label[j];
      next[i] = 2 * votes > int(nbs[i].size()) ? 1 : 2 * votes < int(nbs[i].size()) ? 0 : label[i];
    }
    label.swap(next);
  }
  const double share = double(std::accumulate(label.begin(), label.end(), 0L)) / double(n);
  f->segmented = share >= o.min_fracture_share && share <= o.max_fracture_share;
  if (!f->segmented) std::fill(label.begin(), label.end(), std::uint8_t(1));
  ApplyLabels(f, nbs, std::move(label));
  f->rim = FindRims(f->sample, index);
}

void Relabel(AnalysedFragment* f, std::vector<std::uint8_t> label) {
  SHERD_CHECK_INPUT(label.size() == f->sample.size(), "relabel: one label per sample point");
  const KnnIndex index(f->sample.positions);
  std::vector<std::vector<std::uint32_t>> nbs(f->sample.size());
  tbb::parallel_for(std::size_t(0), f->sample.size(), [&](std::size_t i) {
    std::vector<float> d2;
    index.Knn(f->sample.positions[i], 12, &nbs[i], &d2);
  });
  f->segmented = true;
  ApplyLabels(f, nbs, std::move(label));
}

}  // namespace sherd
