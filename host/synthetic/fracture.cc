// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/fracture.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <random>
#include <set>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/progress.h"
#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/glass_objects.h"
#include "common/sim/mesh_distance.h"
#include "common/sim/object_scene.h"
#include "common/sim/scene.h"
#include "common/sl/calibration.h"
#include "host/meshing/surface_nets.h"
#include "host/registration/register.h"
#include "host/registration/session.h"
#include "host/synthetic/scan_pieces.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

void FractureOptions::Check() const {
  SHERD_CHECK_INPUT(pieces >= 2 && pieces <= 64, "fracture: pieces must be 2..64");
  SHERD_CHECK_INPUT(voxel_mm > 0, "fracture: voxel size must be positive");
  SHERD_CHECK_INPUT(roughness_mm >= 0 && wavelength_mm > 0, "fracture: roughness must be >= 0, wavelength > 0");
  SHERD_CHECK_INPUT(pose_shift_mm >= 0, "fracture: pose shift must be >= 0");
  SHERD_CHECK_INPUT(drop >= 0 && drop <= pieces - 2, "fracture: can drop 0..", pieces - 2, " of ", pieces, " pieces, not ", drop);
  SHERD_CHECK_INPUT(intruders >= 0 && intruders <= 16, "fracture: intruders must be 0..16");
  SHERD_CHECK_INPUT(points >= 0 && views >= 1 && noise_mm >= 0, "fracture: points >= 0, views >= 1, noise >= 0");
  SHERD_CHECK_INPUT(!(scan && points > 0),
                    "fracture: scanning on the virtual rig and sampling points exclude each other");
  SHERD_CHECK_INPUT(scan_views >= 0, "fracture: scan views must be >= 0");
}

namespace {

constexpr float kFar = std::numeric_limits<float>::max();

// Value noise on the integer lattice, smoothly interpolated, in [-1, 1].
double LatticeValue(long x, long y, long z, unsigned seed) {
  std::uint64_t h = std::uint64_t(x) * 0x9E3779B97F4A7C15ull ^ std::uint64_t(y) * 0xC2B2AE3D27D4EB4Full ^
                    std::uint64_t(z) * 0x165667B19E3779F9ull ^ std::uint64_t(seed) * 0xD6E8FEB86659FD93ull;
  h ^= h >> 31;
  h *= 0x7FB5D329728EA185ull;
  h ^= h >> 27;
  return double(h >> 11) / double(1ull << 52) - 1.0;
}

double ValueNoise(const Eigen::Vector3d& p, unsigned seed) {
  const Eigen::Vector3d f = p.array().floor();
  const Eigen::Vector3d t = p - f;
  const Eigen::Vector3d s = t.array() * t.array() * (3.0 - 2.0 * t.array());
  const long x = long(f.x()), y = long(f.y()), z = long(f.z());
  double v = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? s.x() : 1 - s.x()) * (dy ? s.y() : 1 - s.y()) * (dz ? s.z() : 1 - s.z());
    v += w * LatticeValue(x + dx, y + dy, z + dz, seed);
  }
  return v;
}

// Four octaves, the largest at `wavelength`: rough at every scale down to a sixteenth of it.
double Fbm(const Eigen::Vector3d& p, double wavelength, unsigned seed) {
  double v = 0, amplitude = 1, total = 0, scale = 1 / wavelength;
  for (int o = 0; o < 4; ++o) {
    v += amplitude * ValueNoise(p * scale, seed + 101u * unsigned(o));
    total += amplitude;
    amplitude *= 0.5, scale *= 2;
  }
  return v / total;
}

// The grid coordinates of sample s.
std::array<int, 3> GridCoords(const VoxelField& f, std::uint32_t s) {
  const unsigned nx = unsigned(f.nx), ny = unsigned(f.ny);
  return {int(s % nx), int((s / nx) % ny), int(s / (nx * ny))};
}

// One of the 26 moves on the grid, and its length (the same float for every use).
struct GridStep {
  int dx, dy, dz;
  float length;
};

std::vector<GridStep> NeighbourSteps(double voxel_mm) {
  std::vector<GridStep> steps;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) steps.push_back({dx, dy, dz, float(voxel_mm * std::sqrt(double(dx * dx + dy * dy + dz * dz)))});
  return steps;
}

// Distance from the nearest of the domain samples `sources` to every other through the
// domain (Dijkstra on the 26-neighbour grid); d holds kFar where the domain does not reach.
// With `bound`, a sample farther than bound + slack is not expanded: what lies beyond it
// through it is left at kFar or more, which is exact wherever the distance is within bound +
// slack of its bound (a shortest path through a sample beyond that is beyond it too).
void GridGeodesic(const VoxelField& sdf, const std::vector<std::uint32_t>& domain, const std::vector<int>& slot,
                  const std::vector<GridStep>& steps, const std::vector<std::uint32_t>& sources,
                  const std::vector<float>* bound, float slack, std::vector<float>* d) {
  using Item = std::pair<float, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (auto source : sources) (*d)[source] = 0, heap.push({0.0f, source});
  while (!heap.empty()) {
    const auto [dist, u] = heap.top();
    heap.pop();
    if (dist > (*d)[u] || (bound && dist > (*bound)[u] + slack)) continue;
    const auto c = GridCoords(sdf, domain[u]);
    for (const GridStep& st : steps) {
      const int x = c[0] + st.dx, y = c[1] + st.dy, z = c[2] + st.dz;
      if (x < 0 || y < 0 || z < 0 || x >= sdf.nx || y >= sdf.ny || z >= sdf.nz) continue;
      const int v = slot[sdf.Index(x, y, z)];
      if (v < 0) continue;
      const float nd = dist + st.length;
      if (nd < (*d)[std::size_t(v)]) (*d)[std::size_t(v)] = nd, heap.push({nd, std::uint32_t(v)});
    }
  }
}

// Inside/outside by the parity of crossings along rays through the grid's rows, in each
// of the three axes, and a majority of the three: a ray that grazes an edge of the mesh
// can miss a crossing or count it twice, and would flip a whole row. Distance from the
// exact point-to-mesh query near the surface.
}  // namespace

VoxelField SignedDistanceField(const TriangleMesh& mesh, double step) {
  const BoundingBox b = mesh.Bounds();
  VoxelField f;
  f.step = step;
  f.origin = b.min.cast<double>() - Eigen::Vector3d::Constant(3 * step);
  const Eigen::Vector3d size = (b.max - b.min).cast<double>() + Eigen::Vector3d::Constant(6 * step);
  f.nx = int(std::ceil(size.x() / step)) + 1, f.ny = int(std::ceil(size.y() / step)) + 1, f.nz = int(std::ceil(size.z() / step)) + 1;
  const double samples = double(f.nx) * f.ny * f.nz;
  SHERD_CHECK_INPUT(samples <= 80e6, "fracture: a ", f.nx, "x", f.ny, "x", f.nz, " grid is too large; use a coarser voxel");
  f.values.assign(std::size_t(samples), 0.0f);
  Scene scene;
  scene.AddMesh(mesh, Rigid3d::Identity(), Material{});
  scene.Commit();
  std::vector<std::uint8_t> votes(f.values.size(), 0);
  const int n[3] = {f.nx, f.ny, f.nz};
  for (int a = 0; a < 3; ++a) {
    const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
    tbb::parallel_for(0, n[b1] * n[b2], [&](int row) {
      int c[3];
      c[b1] = row % n[b1], c[b2] = row / n[b1], c[a] = 0;
      Ray ray;
      Eigen::Vector3d dir = Eigen::Vector3d::Zero();
      dir[a] = 1, dir[b1] = 1e-7, dir[b2] = 2e-7;  // a hair off the axis, off the mesh's own grid lines
      ray.direction = dir.normalized();
      ray.origin = f.Position(c[0], c[1], c[2]) - step * ray.direction;
      std::vector<double> hits;
      Hit hit;
      while (scene.Intersect(ray, &hit)) {
        hits.push_back(hit.t);
        // Past this hit by more than float's resolution at this range (Embree's rays are
        // float): a step of 1e-7 would find the same triangle again and count it twice.
        ray.tmin = hit.t + 1e-4;
      }
      std::size_t next = 0;
      bool inside = false;
      for (c[a] = 0; c[a] < n[a]; ++c[a]) {
        const double t = (c[a] + 1) * step;
        while (next < hits.size() && hits[next] < t) inside = !inside, ++next;
        if (inside) ++votes[f.Index(c[0], c[1], c[2])];  // each sample is on one row per axis
      }
    });
  }
  const MeshDistance distance(mesh);
  const float band = float(2 * step);
  tbb::parallel_for(0, f.nz, [&](int k) {
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const std::size_t s = f.Index(i, j, k);
        const double d = distance.Distance(f.Position(i, j, k), band);
        f.values[s] = (votes[s] >= 2 ? -1.0f : 1.0f) * std::min(float(d), band);
      }
  });
  return f;
}

std::vector<Fragment> FractureMesh(const TriangleMesh& solid, const FractureOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(!solid.triangles.empty(), "fracture: the mesh has no triangles");
  const VoxelField sdf = SignedDistanceField(solid, o.voxel_mm);
  const int nx = sdf.nx, ny = sdf.ny, nz = sdf.nz;
  // The domain: the solid and a thin band outside it, where the cells are needed too.
  std::vector<std::uint32_t> domain;
  std::vector<int> slot(sdf.values.size(), -1);
  for (std::size_t s = 0; s < sdf.values.size(); ++s)
    if (sdf.values[s] < 1.5 * o.voxel_mm) slot[s] = int(domain.size()), domain.push_back(std::uint32_t(s));
  std::vector<std::uint32_t> inside;
  for (auto s : domain)
    if (sdf.values[s] < 0) inside.push_back(s);
  SHERD_CHECK_INPUT(long(inside.size()) >= 8L * o.pieces, "fracture: only ", inside.size(),
                    " grid samples inside the solid at ", o.voxel_mm, " mm; is the mesh closed?");
  auto coords = [&](std::uint32_t s) { return GridCoords(sdf, s); };
  auto pos = [&](std::uint32_t s) { const auto c = coords(s); return sdf.Position(c[0], c[1], c[2]); };

  // Seeds spread through the solid: farthest-point picks among random inside samples.
  std::mt19937 rng(o.seed);
  std::vector<std::uint32_t> candidates;
  for (int c = 0; c < 4000; ++c) candidates.push_back(inside[std::uniform_int_distribution<std::size_t>(0, inside.size() - 1)(rng)]);
  std::vector<std::uint32_t> seeds = {candidates[0]};
  std::vector<double> nearest(candidates.size(), 1e300);
  while (int(seeds.size()) < o.pieces) {
    std::size_t best = 0;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      nearest[c] = std::min(nearest[c], (pos(candidates[c]) - pos(seeds.back())).squaredNorm());
      if (nearest[c] > nearest[best]) best = c;
    }
    seeds.push_back(candidates[best]);
  }

  // Distance from each seed through the domain. Only where a seed comes within reach of
  // the nearest one is its distance needed: the noise below moves costs by at most the
  // roughness each way, and a sample that loses by more than twice that and a few steps
  // is neither in the seed's piece nor next to its surface. So first the distance to the
  // nearest seed, in one pass, then each seed's out to that bound.
  const std::size_t n = domain.size();
  const std::vector<GridStep> steps = NeighbourSteps(o.voxel_mm);
  std::vector<std::uint32_t> sources;
  for (auto seed : seeds) sources.push_back(std::uint32_t(slot[seed]));
  std::vector<float> nearest_seed(n, kFar);
  GridGeodesic(sdf, domain, slot, steps, sources, nullptr, 0, &nearest_seed);
  const float slack = float(4 * o.roughness_mm + 8 * o.voxel_mm);
  std::vector<std::vector<float>> geo(seeds.size(), std::vector<float>(n, kFar));
  tbb::parallel_for(std::size_t(0), seeds.size(), [&](std::size_t p) {
    GridGeodesic(sdf, domain, slot, steps, {sources[p]}, &nearest_seed, slack, &geo[p]);
  });
  // Each seed's distance perturbed by its own noise: the cells' borders become rough, and
  // still partition the solid, so the two sides of a break are one surface.
  std::vector<std::vector<float>> cost = geo;
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t u) {
    const Eigen::Vector3d x = pos(domain[u]);
    for (std::size_t p = 0; p < seeds.size(); ++p)
      if (cost[p][u] < kFar) cost[p][u] += float(o.roughness_mm * Fbm(x, o.wavelength_mm, o.seed * 7919u + unsigned(p)));
  });
  std::vector<int> label(n, -1);
  for (std::size_t u = 0; u < n; ++u) {
    float best = kFar;
    for (std::size_t p = 0; p < seeds.size(); ++p)
      if (cost[p][u] < best) best = cost[p][u], label[u] = int(p);
  }

  std::vector<Fragment> out(seeds.size());
  std::vector<std::set<int>> adjacent(seeds.size());
  for (std::size_t u = 0; u < n; ++u) {
    if (label[u] < 0 || sdf.values[domain[u]] >= 0) continue;
    const auto c = coords(domain[u]);
    for (int a = 0; a < 3; ++a) {
      auto q = c;
      if (++q[std::size_t(a)] >= (a == 0 ? nx : a == 1 ? ny : nz)) continue;
      const int v = slot[sdf.Index(q[0], q[1], q[2])];
      if (v >= 0 && label[std::size_t(v)] >= 0 && label[std::size_t(v)] != label[u] && sdf.values[domain[std::size_t(v)]] < 0) {
        adjacent[std::size_t(label[u])].insert(label[std::size_t(v)]);
        adjacent[std::size_t(label[std::size_t(v)])].insert(label[u]);
      }
    }
  }
  tbb::parallel_for(std::size_t(0), seeds.size(), [&](std::size_t p) {
    // Piece p = the solid cut by its cell: max(solid's distance, half the margin to the
    // nearest other cell's cost), on the box around the cell.
    int lo[3] = {nx, ny, nz}, hi[3] = {0, 0, 0};
    for (std::size_t u = 0; u < n; ++u)
      if (label[u] == int(p)) {
        const auto c = coords(domain[u]);
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[std::size_t(a)]), hi[a] = std::max(hi[a], c[std::size_t(a)]);
      }
    VoxelField f;
    f.step = o.voxel_mm;
    for (int a = 0; a < 3; ++a) lo[a] = std::max(0, lo[a] - 2), hi[a] = std::min((a == 0 ? nx : a == 1 ? ny : nz) - 1, hi[a] + 2);
    f.origin = sdf.Position(lo[0], lo[1], lo[2]);
    f.nx = hi[0] - lo[0] + 1, f.ny = hi[1] - lo[1] + 1, f.nz = hi[2] - lo[2] + 1;
    f.values.assign(std::size_t(f.nx) * std::size_t(f.ny) * std::size_t(f.nz), float(2 * o.voxel_mm));
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const std::size_t s = sdf.Index(lo[0] + i, lo[1] + j, lo[2] + k);
          const int u = slot[s];
          if (u < 0 || cost[p][std::size_t(u)] >= kFar) continue;
          float other = kFar;
          for (std::size_t q = 0; q < seeds.size(); ++q)
            if (q != p) other = std::min(other, cost[q][std::size_t(u)]);
          const float cell = other >= kFar ? -1.0f : 0.5f * (cost[p][std::size_t(u)] - other);
          f.values[f.Index(i, j, k)] = std::max(sdf.values[s], cell);
        }
    // The box's border must read "outside" for the mesh to close.
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i)
          if (i == 0 || j == 0 || k == 0 || i == f.nx - 1 || j == f.ny - 1 || k == f.nz - 1)
            f.values[f.Index(i, j, k)] = std::max(f.values[f.Index(i, j, k)], float(o.voxel_mm));
    out[p].mesh = SurfaceNets(f);
    out[p].mesh.ComputeVertexNormals();
    out[p].volume_mm3 = SignedVolume(out[p].mesh);
    out[p].neighbours.assign(adjacent[p].begin(), adjacent[p].end());
  });
  return out;
}

namespace {

TriangleMesh LoadSolid(const std::string& source) {
  if (source.rfind("builtin:", 0) != 0) return ReadMesh(source);
  ObjectScene scene = MakeObjectScene(source);
  SHERD_CHECK_INPUT(scene.mesh.has_value(), source, ": not a mesh (only the meshes among the built-ins can be fractured)");
  return std::move(*scene.mesh);
}

// Strays come from another object of the same kind: another glass for a glass.
std::string IntruderSource(const std::string& source) {
  if (IsGlass(source)) return source == "builtin:wineglass" ? "builtin:beaker" : "builtin:wineglass";
  return source == "builtin:sherd" ? "builtin:amphora" : "builtin:sherd";
}

}  // namespace

double GlassVoxel(const std::string& source) {
  SHERD_CHECK_INPUT(IsGlass(source), source, " is not a built-in glass");
  return std::min(0.5, GlassWall(ParseGlassKind(source.substr(std::string("builtin:").size()))) / 5);
}

bool IsGlass(const std::string& source) {
  for (const auto& g : GlassNames())
    if (source == "builtin:" + g) return true;
  return false;
}

Rigid3d RandomPose(TriangleMesh* m, double shift, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  Rigid3d original_from_fragment = Rigid3d::Identity();
  original_from_fragment.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  original_from_fragment.translation() = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * shift * std::cbrt(u(rng));
  const Rigid3d fragment_from_original = original_from_fragment.inverse();
  for (auto& v : m->vertices) v = (fragment_from_original * v.cast<double>()).cast<float>();
  for (auto& nrm : m->normals) nrm = (fragment_from_original.linear() * nrm.cast<double>()).cast<float>();
  return original_from_fragment;
}

PointCloud ScanLikeSample(const TriangleMesh& m, const FractureOptions& o, std::mt19937& rng, double* coverage) {
  SHERD_CHECK_INPUT(!m.triangles.empty(), "scan-like sample: the mesh has no triangles");
  std::vector<double> area;
  for (const auto& t : m.triangles)
    area.push_back(double((m.vertices[std::size_t(t[1])] - m.vertices[std::size_t(t[0])])
                              .cross(m.vertices[std::size_t(t[2])] - m.vertices[std::size_t(t[0])])
                              .norm()));
  std::discrete_distribution<std::size_t> pick(area.begin(), area.end());
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector3d> directions;
  for (int v = 0; v < o.views; ++v) directions.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  Scene scene;
  scene.AddMesh(m, Rigid3d::Identity(), Material{});
  scene.Commit();
  PointCloud out;
  for (int i = 0; i < o.points; ++i) {
    const auto& t = m.triangles[pick(rng)];
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Eigen::Vector3d p0 = m.vertices[std::size_t(t[0])].cast<double>(), p1 = m.vertices[std::size_t(t[1])].cast<double>(),
                          p2 = m.vertices[std::size_t(t[2])].cast<double>();
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0).normalized();
    const Eigen::Vector3d p = p0 + a * (p1 - p0) + b * (p2 - p0);
    bool seen = false;
    for (const auto& d : directions) {
      if (n.dot(d) < 0.2) continue;  // grazing or facing away: the scanner gets nothing
      Ray ray;
      ray.origin = p;
      ray.direction = d;
      ray.tmin = 0.01;
      if (!scene.Occluded(ray)) {
        seen = true;
        break;
      }
    }
    if (!seen) continue;
    out.positions.push_back((p + o.noise_mm * g(rng) * n).cast<float>());
    out.normals.push_back(n.cast<float>());
  }
  if (coverage) *coverage = o.points ? double(out.size()) / double(o.points) : 0;
  return out;
}

namespace {

// The share of the piece's surface that the scan saw: its mesh's vertices (Surface Nets
// spreads them evenly) within 1 mm of a scanned point.
double ScanCoverage(const TriangleMesh& mesh, PointCloud scan, const Rigid3d& mesh_from_scan) {
  if (mesh.vertices.empty() || scan.positions.empty()) return 0;
  TransformCloud(&scan, mesh_from_scan);
  const KnnIndex index(scan.positions);
  long seen = 0;
  std::uint32_t nearest = 0;
  float sq = 0;
  for (const auto& v : mesh.vertices) seen += index.NearestWithin(v, 1.0f, &nearest, &sq);
  return double(seen) / double(mesh.vertices.size());
}

}  // namespace

json WriteFractureSet(const std::string& source, const fs::path& dir, const FractureOptions& o) {
  o.Check();
  const TriangleMesh solid = LoadSolid(source);
  const std::vector<Fragment> pieces = FractureMesh(solid, o);
  fs::create_directories(dir);
  std::mt19937 rng(o.seed ^ 0x5bd1e995u);
  std::vector<std::size_t> order(pieces.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), rng);
  const std::set<std::size_t> dropped(order.begin(), order.begin() + o.drop);
  json fragments = json::array(), dropped_names = json::array(), intruders = json::array();
  auto name = [](const char* stem, std::size_t k) { return Cat(stem, k < 10 ? "0" : "", k); };
  // Every file gets a neutral name in shuffled order, intruders among the rest, so that
  // nothing but truth.json tells which piece is which.
  const std::size_t files = pieces.size() - dropped.size() + std::size_t(o.intruders);
  std::vector<std::size_t> label(files);
  for (std::size_t k = 0; k < files; ++k) label[k] = k;
  std::shuffle(label.begin(), label.end(), rng);
  std::vector<std::string> piece_name(pieces.size());
  std::size_t next = 0;
  for (std::size_t k = 0; k < pieces.size(); ++k)
    piece_name[k] = dropped.count(k) ? name("missing_", k) : name("fragment_", label[next++]);
  fs::create_directories(dir / "truth");
  if (o.scan) {
    // Scans take minutes: run again with the same arguments, an interrupted set continues
    // with the sessions it has. Sessions of another set must not be taken for this one's.
    const json key = {{"source", source},
                      {"pieces", o.pieces},
                      {"seed", o.seed},
                      {"voxel_mm", o.voxel_mm},
                      {"roughness_mm", o.roughness_mm},
                      {"wavelength_mm", o.wavelength_mm},
                      {"pose_shift_mm", o.pose_shift_mm},
                      {"drop", o.drop},
                      {"intruders", o.intruders},
                      {"scan_views", o.scan_views}};
    const fs::path recorded = dir / "scans" / "set.json";
    if (fs::exists(recorded)) {
      const json theirs = ReadJsonFile(recorded);
      SHERD_CHECK_INPUT(theirs == key, recorded.string(), ": the sessions here were scanned for another set (",
                        theirs.dump(), "); give a new --out");
    } else {
      fs::create_directories(dir / "scans");
      WriteFileAtomically(recorded, key.dump(2) + "\n");
    }
  }
  ProgressBar bar("fracture", o.quiet || !o.scan);
  long scanned = 0;
  // Writes one piece's file; returns mesh_from_file, which is not the identity only for a
  // scan (the registered cloud has the rig's frame).
  auto write = [&](const TriangleMesh& m, const std::string& stem, double* coverage) -> Rigid3d {
    const fs::path file = dir / (stem + ".ply");
    if (o.points > 0) {
      WritePly(file, ScanLikeSample(m, o, rng, coverage));
      return Rigid3d::Identity();
    }
    if (!o.scan) {
      WritePly(file, m);
      return Rigid3d::Identity();
    }
    bar.Update(scanned++, long(files), Cat("scanning ", stem, " on the virtual rig"));
    const fs::path mesh_file = dir / "truth" / (stem + ".ply");
    WritePly(mesh_file, m);
    const PieceScan scan = ScanPiece(mesh_file, dir / "scans" / stem, dir / "scans" / (stem + ".ply"),
                                     {.scanner = o.scanner, .views = o.scan_views});
    fs::rename(dir / "scans" / (stem + ".ply"), file);
    if (coverage) *coverage = ScanCoverage(m, ReadPointCloud(file), scan.mesh_from_model);
    return scan.mesh_from_model;
  };
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    TriangleMesh m = pieces[k].mesh;
    const Rigid3d original_from_fragment = RandomPose(&m, o.pose_shift_mm, rng);
    if (dropped.count(k)) {
      dropped_names.push_back(piece_name[k]);
      continue;
    }
    double coverage = 1;
    const Rigid3d mesh_from_file = write(m, piece_name[k], &coverage);
    json nb = json::array();
    for (int j : pieces[k].neighbours) nb.push_back(piece_name[std::size_t(j)]);
    fragments.push_back({{"file", piece_name[k] + ".ply"},
                         {"name", piece_name[k]},
                         {"original_from_fragment", TransformToJson(original_from_fragment * mesh_from_file)},
                         {"volume_mm3", pieces[k].volume_mm3},
                         {"triangles", m.triangles.size()},
                         {"coverage", coverage},
                         {"neighbours", nb}});
    if (o.scan) {  // the piece's own mesh, to measure the scan against
      fragments.back()["session"] = "scans/" + piece_name[k];
      fragments.back()["mesh"] = "truth/" + piece_name[k] + ".ply";
      fragments.back()["mesh_from_fragment"] = TransformToJson(mesh_from_file);
    }
  }
  if (o.intruders > 0) {
    // Pieces of another object, broken the same way, that share no break with one another:
    // strays that fit nothing in the set (two that fit each other would rightly be
    // assembled, as a second object).
    const std::string other = IntruderSource(source);
    FractureOptions io = o;
    io.pieces = 3 * o.intruders + 1;
    io.seed = o.seed * 31u + 17u;
    io.drop = io.intruders = 0;
    const std::vector<Fragment> foreign = FractureMesh(LoadSolid(other), io);
    std::vector<int> chosen;
    for (int k = 0; k < int(foreign.size()) && int(chosen.size()) < o.intruders; ++k) {
      bool apart = true;
      for (int c : chosen)
        for (int nb : foreign[std::size_t(k)].neighbours) apart = apart && nb != c;
      if (apart) chosen.push_back(k);
    }
    SHERD_CHECK_INPUT(int(chosen.size()) == o.intruders, "fracture: ", other, " in ", io.pieces, " pieces has only ",
                      chosen.size(), " that share no break; ask for fewer intruders");
    for (int k : chosen) {
      TriangleMesh m = foreign[std::size_t(k)].mesh;
      RandomPose(&m, o.pose_shift_mm, rng);
      const std::string stem = name("fragment_", label[next++]);
      write(m, stem, nullptr);
      intruders.push_back({{"file", stem + ".ply"}, {"name", stem}, {"source", other}});
    }
  }
  const json truth = {{"format", "sherd-fracture/1"},
                      {"units", "mm"},
                      {"source", source},
                      {"pieces", o.pieces},
                      {"seed", o.seed},
                      {"voxel_mm", o.voxel_mm},
                      {"roughness_mm", o.roughness_mm},
                      {"original_volume_mm3", SignedVolume(solid)},
                      {"representation", o.scan         ? "scans"
                                         : o.points > 0 ? "points"
                                                        : "mesh"},
                      {"noise_mm", o.points > 0 ? o.noise_mm : 0.0},
                      {"fragments", fragments},
                      {"dropped", dropped_names},
                      {"intruders", intruders}};
  // The uncut solid goes into a folder of its own: the set's folder holds only the puzzle,
  // and `sherd splice DIR` takes every PLY and OBJ in it.
  WritePly(dir / "truth" / "original.ply", solid);
  WriteFileAtomically(dir / "truth.json", truth.dump(2) + "\n");
  return truth;
}

}  // namespace sherd
