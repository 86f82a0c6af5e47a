// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/base/error.h"

namespace sherd {
namespace {

struct MeshSurface {
  std::vector<Eigen::Vector3d> vertices;  // object frame, double
  std::vector<Eigen::Vector3i> triangles;
  std::vector<float> vertex_albedo;       // or empty
  std::vector<Eigen::Vector3f> vertex_rgb;  // with vertex_albedo: the colours, 0..1
  Material material;
  unsigned geom_id = 0;
};

enum class Shape { kSphere, kRectangle, kDisc };

struct AnalyticSurface {
  Shape shape;
  Rigid3d object_from_local = Rigid3d::Identity();
  Rigid3d local_from_object = Rigid3d::Identity();
  double a = 0, b = 0;  // radius, or half sizes
  Material material;
};

// Ray against an analytic surface in double precision; t in (tmin, tmax).
bool IntersectAnalytic(const AnalyticSurface& s, const Ray& ray, double tmax, double* t_out,
                       Eigen::Vector3d* normal, double* albedo) {
  const Eigen::Vector3d o = s.local_from_object * ray.origin;
  const Eigen::Vector3d d = s.local_from_object.linear() * ray.direction;
  if (s.shape == Shape::kSphere) {
    // |o + t d|^2 = r^2 with |d| = 1; the stable form avoids cancellation.
    const double b = o.dot(d), c = o.squaredNorm() - s.a * s.a;
    const double disc = b * b - c;
    if (disc < 0) return false;
    const double q = -b - std::copysign(std::sqrt(disc), b);
    double t0 = q, t1 = c / q;
    if (q == 0) t0 = t1 = 0;
    if (t0 > t1) std::swap(t0, t1);
    double t = t0 > ray.tmin ? t0 : t1;
    if (!(t > ray.tmin && t < tmax)) return false;
    *t_out = t;
    *normal = s.object_from_local.linear() * ((o + t * d) / s.a);
    *albedo = s.material.albedo;
    return true;
  }
  if (d.z() == 0) return false;
  const double t = -o.z() / d.z();
  if (!(t > ray.tmin && t < tmax)) return false;
  const Eigen::Vector3d p = o + t * d;
  if (s.shape == Shape::kRectangle) {
    if (std::abs(p.x()) > s.a || std::abs(p.y()) > s.b) return false;
  } else if (p.x() * p.x() + p.y() * p.y() > s.a * s.a) {
    return false;
  }
  *t_out = t;
  *normal = s.object_from_local.linear().col(2);
  *albedo = s.material.albedo;
  if (s.material.print) {
    const PrintedImage& im = *s.material.print;
    const int col = std::clamp(int((p.x() + s.a) / (2 * s.a) * im.width), 0, im.width - 1);
    const int row = std::clamp(int((p.y() + s.b) / (2 * s.b) * im.height), 0, im.height - 1);
    const double w = im.values[std::size_t(row) * std::size_t(im.width) + std::size_t(col)] / 255.0;
    *albedo = s.material.checker_albedo + w * (s.material.albedo - s.material.checker_albedo);
  } else if (s.material.checker_mm > 0) {
    const long i = static_cast<long>(std::floor(p.x() / s.material.checker_mm));
    const long j = static_cast<long>(std::floor(p.y() / s.material.checker_mm));
    if ((i + j) & 1) *albedo = s.material.checker_albedo;
  }
  return true;
}

void EmbreeError(void*, RTCError code, const char* str) {
  // Errors surface from rtcGetDeviceError checks below; this only adds the text.
  (void)code;
  (void)str;
}

}  // namespace

struct Scene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  bool committed = false;
  std::vector<MeshSurface> meshes;
  std::vector<AnalyticSurface> analytic;
  std::vector<int> surface_of_mesh, surface_of_analytic;
  std::vector<int> mesh_of_geom;  // Embree geometry id -> mesh index
  int next_surface = 0;

  Impl() {
    device = rtcNewDevice("verbose=0");
    if (!device) throw Error("cannot create an Embree device (unsupported CPU?)");
    rtcSetDeviceErrorFunction(device, EmbreeError, nullptr);
  }
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Scene::Scene() : impl_(std::make_unique<Impl>()) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

int Scene::AddMesh(const TriangleMesh& mesh, const Rigid3d& object_from_mesh, const Material& material) {
  mesh.Check();
  SHERD_CHECK_INPUT(!mesh.triangles.empty(), "scene mesh has no triangles");
  MeshSurface m;
  m.material = material;
  m.vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) m.vertices.push_back(object_from_mesh * v.cast<double>());
  m.triangles = mesh.triangles;
  if (material.use_vertex_colors && !mesh.colors.empty()) {
    m.vertex_albedo.reserve(mesh.colors.size());
    for (const auto& c : mesh.colors) {  // Rec. 709 luminance: a monochrome camera's view
      m.vertex_albedo.push_back((0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]) / 255.0f);
      m.vertex_rgb.push_back(Eigen::Vector3f(c[0], c[1], c[2]) / 255.0f);
    }
  }
  impl_->meshes.push_back(std::move(m));
  impl_->surface_of_mesh.push_back(impl_->next_surface);
  impl_->committed = false;
  return impl_->next_surface++;
}

namespace {
AnalyticSurface MakeAnalytic(Shape shape, const Rigid3d& object_from_local, double a, double b,
                             const Material& m) {
  AnalyticSurface s;
  s.shape = shape;
  s.object_from_local = object_from_local;
  s.local_from_object = object_from_local.inverse();
  s.a = a;
  s.b = b;
  s.material = m;
  return s;
}
}  // namespace

int Scene::AddSphere(const Eigen::Vector3d& center, double radius, const Material& material) {
  SHERD_CHECK_INPUT(radius > 0, "sphere radius must be positive");
  Rigid3d t = Rigid3d::Identity();
  t.translation() = center;
  impl_->analytic.push_back(MakeAnalytic(Shape::kSphere, t, radius, 0, material));
  impl_->surface_of_analytic.push_back(impl_->next_surface);
  return impl_->next_surface++;
}

int Scene::AddRectangle(const Rigid3d& object_from_rect, double half_x, double half_y, const Material& material) {
  SHERD_CHECK_INPUT(half_x > 0 && half_y > 0, "rectangle half sizes must be positive");
  impl_->analytic.push_back(MakeAnalytic(Shape::kRectangle, object_from_rect, half_x, half_y, material));
  impl_->surface_of_analytic.push_back(impl_->next_surface);
  return impl_->next_surface++;
}

int Scene::AddDisc(const Rigid3d& object_from_disc, double radius, const Material& material) {
  SHERD_CHECK_INPUT(radius > 0, "disc radius must be positive");
  impl_->analytic.push_back(MakeAnalytic(Shape::kDisc, object_from_disc, radius, 0, material));
  impl_->surface_of_analytic.push_back(impl_->next_surface);
  return impl_->next_surface++;
}

void Scene::Commit() {
  if (impl_->committed) return;
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  // Robust mode: watertight triangle tests, so rays do not slip through shared edges.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  impl_->mesh_of_geom.clear();
  for (std::size_t i = 0; i < impl_->meshes.size(); ++i) {
    MeshSurface& m = impl_->meshes[i];
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), m.vertices.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), m.triangles.size()));
    if (!v || !idx) throw Error("Embree could not allocate the scene's buffers");
    for (std::size_t k = 0; k < m.vertices.size(); ++k)
      for (int c = 0; c < 3; ++c) v[3 * k + c] = static_cast<float>(m.vertices[k][c]);
    for (std::size_t k = 0; k < m.triangles.size(); ++k)
      for (int c = 0; c < 3; ++c) idx[3 * k + c] = static_cast<unsigned>(m.triangles[k][c]);
    rtcCommitGeometry(g);
    m.geom_id = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    if (impl_->mesh_of_geom.size() <= m.geom_id) impl_->mesh_of_geom.resize(m.geom_id + 1, -1);
    impl_->mesh_of_geom[m.geom_id] = static_cast<int>(i);
  }
  rtcCommitScene(impl_->scene);
  const RTCError err = rtcGetDeviceError(impl_->device);
  if (err != RTC_ERROR_NONE) throw Error(Cat("Embree failed to build the scene (error ", int(err), ")"));
  impl_->committed = true;
}

std::size_t Scene::TriangleCount() const {
  std::size_t n = 0;
  for (const auto& m : impl_->meshes) n += m.triangles.size();
  return n;
}

BoundingBox Scene::Bounds(SurfaceLabel label) const {
  BoundingBox b;
  for (const auto& m : impl_->meshes)
    if (m.material.label == label)
      for (const auto& v : m.vertices) b.Extend(v);
  for (const auto& s : impl_->analytic) {
    if (s.material.label != label) continue;
    const double bx = s.a, by = s.shape == Shape::kRectangle ? s.b : s.a, bz = s.shape == Shape::kSphere ? s.a : 0;
    for (int i = 0; i < 8; ++i)
      b.Extend(s.object_from_local * Eigen::Vector3d(i & 1 ? bx : -bx, i & 2 ? by : -by, i & 4 ? bz : -bz));
  }
  return b;
}

bool Scene::Intersect(const Ray& ray, Hit* hit) const {
  if (!impl_->committed) throw Error("Scene::Intersect before Commit()");
  double best = ray.tmax;
  bool found = false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = float(ray.origin.x());
  rh.ray.org_y = float(ray.origin.y());
  rh.ray.org_z = float(ray.origin.z());
  rh.ray.dir_x = float(ray.direction.x());
  rh.ray.dir_y = float(ray.direction.y());
  rh.ray.dir_z = float(ray.direction.z());
  rh.ray.tnear = float(ray.tmin);
  rh.ray.tfar = ray.tmax > 3e38 ? std::numeric_limits<float>::infinity() : float(ray.tmax);
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    const MeshSurface& m = impl_->meshes[impl_->mesh_of_geom[rh.hit.geomID]];
    const Eigen::Vector3i& tri = m.triangles[rh.hit.primID];
    const Eigen::Vector3d& a = m.vertices[tri[0]];
    const Eigen::Vector3d e1 = m.vertices[tri[1]] - a, e2 = m.vertices[tri[2]] - a;
    const Eigen::Vector3d n = e1.cross(e2);
    const double denom = n.dot(ray.direction);
    // Exact intersection with the plane of the triangle Embree found; fall back to
    // Embree's float t for a ray grazing the plane.
    double t = std::abs(denom) > 1e-300 ? n.dot(a - ray.origin) / denom : double(rh.ray.tfar);
    if (!(t > ray.tmin && t < best)) t = rh.ray.tfar;
    if (t > ray.tmin && t < best) {
      best = t;
      found = true;
      hit->t = t;
      hit->point = ray.origin + t * ray.direction;
      hit->normal = n.normalized();
      hit->rgb = Eigen::Vector3f::Constant(-1);
      hit->surface = impl_->surface_of_mesh[impl_->mesh_of_geom[rh.hit.geomID]];
      hit->label = m.material.label;
      hit->albedo = m.material.albedo;
      if (!m.vertex_albedo.empty()) {
        // Barycentrics of the double-precision point; clamped as the point may lie a
        // float's width outside the triangle.
        const Eigen::Vector3d q = hit->point - a;
        const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
        const double q1 = q.dot(e1), q2 = q.dot(e2), det = d11 * d22 - d12 * d12;
        double u = det > 0 ? (d22 * q1 - d12 * q2) / det : 0, v = det > 0 ? (d11 * q2 - d12 * q1) / det : 0;
        u = std::clamp(u, 0.0, 1.0);
        v = std::clamp(v, 0.0, 1.0 - u);
        hit->albedo = (1 - u - v) * m.vertex_albedo[tri[0]] + u * m.vertex_albedo[tri[1]] + v * m.vertex_albedo[tri[2]];
        hit->rgb = float(1 - u - v) * m.vertex_rgb[tri[0]] + float(u) * m.vertex_rgb[tri[1]] + float(v) * m.vertex_rgb[tri[2]];
      }
    }
  }
  for (std::size_t i = 0; i < impl_->analytic.size(); ++i) {
    double t, albedo;
    Eigen::Vector3d n;
    if (IntersectAnalytic(impl_->analytic[i], ray, best, &t, &n, &albedo)) {
      best = t;
      found = true;
      hit->t = t;
      hit->point = ray.origin + t * ray.direction;
      hit->normal = n;
      hit->albedo = albedo;
      hit->rgb = Eigen::Vector3f::Constant(-1);
      hit->surface = impl_->surface_of_analytic[i];
      hit->label = impl_->analytic[i].material.label;
    }
  }
  return found;
}

bool Scene::Occluded(const Ray& ray) const {
  if (!impl_->committed) throw Error("Scene::Occluded before Commit()");
  for (const auto& s : impl_->analytic) {
    double t, albedo;
    Eigen::Vector3d n;
    if (IntersectAnalytic(s, ray, ray.tmax, &t, &n, &albedo)) return true;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  r.org_x = float(ray.origin.x());
  r.org_y = float(ray.origin.y());
  r.org_z = float(ray.origin.z());
  r.dir_x = float(ray.direction.x());
  r.dir_y = float(ray.direction.y());
  r.dir_z = float(ray.direction.z());
  r.tnear = float(ray.tmin);
  r.tfar = ray.tmax > 3e38 ? std::numeric_limits<float>::infinity() : float(ray.tmax);
  r.mask = 0xFFFFFFFFu;
  r.flags = 0;
  r.time = 0;
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar < 0;  // Embree sets tfar to -inf on a hit
}

}  // namespace sherd
