// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/mesh_distance.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <limits>

#include "common/base/error.h"

namespace sherd {

struct MeshDistance::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

struct Query {
  const std::vector<Eigen::Vector3d>* vertices;
  const std::vector<std::array<std::uint32_t, 3>>* triangles;
  Eigen::Vector3d p;
  double best2;
  Eigen::Vector3d closest;
  bool found = false;
};

bool VisitTriangle(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<Query*>(args->userPtr);
  const auto& t = (*q->triangles)[args->primID];
  const auto& v = *q->vertices;
  const Eigen::Vector3d c = ClosestPointOnTriangle(q->p, v[t[0]], v[t[1]], v[t[2]]);
  const double d2 = (c - q->p).squaredNorm();
  if (d2 >= q->best2) return false;
  q->best2 = d2;
  q->closest = c;
  q->found = true;
  // Shrink the sphere (with a float margin) so the BVH skips what can no longer win.
  args->query->radius = float(std::sqrt(d2) * (1 + 1e-6) + 1e-6);
  return true;
}

}  // namespace

MeshDistance::MeshDistance(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  mesh.Check();
  SHERD_CHECK_INPUT(!mesh.triangles.empty(), "distance to a mesh without triangles");
  auto& m = *impl_;
  m.vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) m.vertices.push_back(v.cast<double>());
  m.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    m.triangles.push_back({std::uint32_t(t[0]), std::uint32_t(t[1]), std::uint32_t(t[2])});
  m.device = rtcNewDevice("verbose=0");
  if (!m.device) throw Error("cannot create an Embree device (unsupported CPU?)");
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), mesh.triangles.size()));
  if (!v || !idx) throw Error("Embree could not allocate the distance BVH's buffers");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh.vertices[i][k];
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) idx[3 * i + k] = mesh.triangles[i][k];
  rtcCommitGeometry(g);
  rtcAttachGeometry(m.scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(m.scene);
  if (rtcGetDeviceError(m.device) != RTC_ERROR_NONE) throw Error("Embree failed to build the distance BVH");
}

MeshDistance::~MeshDistance() = default;
MeshDistance::MeshDistance(MeshDistance&&) noexcept = default;
MeshDistance& MeshDistance::operator=(MeshDistance&&) noexcept = default;

double MeshDistance::Distance(const Eigen::Vector3d& p, double max_mm, Eigen::Vector3d* closest) const {
  Query q{&impl_->vertices, &impl_->triangles, p, max_mm >= 1e30 ? std::numeric_limits<double>::infinity() : max_mm * max_mm, p};
  RTCPointQuery query;
  query.x = float(p.x());
  query.y = float(p.y());
  query.z = float(p.z());
  query.time = 0;
  // Embree grows nothing: start from max_mm, or from an upper bound (the distance to a
  // vertex) so the traversal is pruned from the first node on.
  double start = max_mm;
  if (max_mm >= 1e30) {
    const auto& t = impl_->triangles[0];
    start = (impl_->vertices[t[0]] - p).norm();
    q.best2 = std::numeric_limits<double>::infinity();
  }
  query.radius = float(start * (1 + 1e-6) + 1e-6);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, VisitTriangle, &q);
  if (!q.found) return std::numeric_limits<double>::infinity();
  if (closest) *closest = q.closest;
  return std::sqrt(q.best2);
}

std::vector<double> MeshDistance::Distances(const std::vector<Eigen::Vector3f>& points, double max_mm) const {
  std::vector<double> d(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i)
                        d[i] = Distance(points[i].cast<double>(), max_mm);
                    });
  return d;
}

SurfaceErrorStats SummariseErrors(const std::vector<double>& distances, double threshold_mm) {
  SurfaceErrorStats s;
  double sum = 0, sum2 = 0;
  for (double d : distances) {
    ++s.points;
    sum += d;
    sum2 += d * d;
    s.max_mm = std::max(s.max_mm, d);
    s.beyond += d > threshold_mm;
  }
  if (s.points > 0) {
    s.mean_mm = sum / double(s.points);
    s.rms_mm = std::sqrt(sum2 / double(s.points));
  }
  return s;
}

}  // namespace sherd
