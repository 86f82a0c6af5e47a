// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/object_scene.h"

#include <algorithm>
#include <filesystem>

#include "common/base/error.h"
#include "common/io/obj.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/glass_objects.h"

namespace sherd {
namespace {

// Upright target facing the default camera (which stands on the -y side).
Rigid3d FacingCamera(double tilt_rad, double center_z) {
  Rigid3d t = Rigid3d::Identity();
  // local +z (the normal) -> object -y; local x -> object x.
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  t.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * r;
  t.translation() = Eigen::Vector3d(0, 0, center_z);
  return t;
}

InputError UnknownObject(const std::string& spec) {
  std::string names;
  for (const auto& n : BuiltinObjectNames()) names += " " + n;
  return InputError(Cat("unknown object '", spec, "'; builtin objects are:", names));
}

}  // namespace

Eigen::Vector3d PlatterShift(const TriangleMesh& m) {
  const BoundingBox b = m.Bounds();
  return {-(b.min.x() + b.max.x()) / 2, -(b.min.y() + b.max.y()) / 2, -b.min.z()};
}

void CheckObjectSpec(const std::string& spec) {
  const std::string prefix = "builtin:";
  if (spec.rfind(prefix, 0) != 0) {
    SHERD_CHECK_INPUT(std::filesystem::is_regular_file(spec), spec, ": no such mesh file");
    return;
  }
  const auto names = BuiltinObjectNames();
  if (std::find(names.begin(), names.end(), spec.substr(prefix.size())) == names.end()) throw UnknownObject(spec);
}

ObjectScene MakeObjectScene(const std::string& spec, const ObjectSceneOptions& o) {
  ObjectScene out;
  out.spec = spec;
  Material object;
  object.albedo = o.object_albedo;
  object.label = SurfaceLabel::kObject;
  const std::string prefix = "builtin:";
  if (spec.rfind(prefix, 0) == 0) {
    const std::string name = spec.substr(prefix.size());
    const auto glasses = GlassNames();
    const bool glass = std::find(glasses.begin(), glasses.end(), name) != glasses.end();
    if (name == "amphora" || name == "sherd" || name == "stone" || name == "bowl" || glass) {
      TriangleMesh m = glass               ? MakeGlass({.kind = ParseGlassKind(name)})
                       : name == "amphora" ? MakeAmphora()
                       : name == "sherd"   ? MakeSherd()
                       : name == "stone"   ? MakeStone()
                                           : MakeBowl();
      object.use_vertex_colors = true;
      out.scene.AddMesh(m, Rigid3d::Identity(), object);
      out.mesh = std::move(m);
    } else if (name == "sphere") {
      out.scene.AddSphere(Eigen::Vector3d(0, 0, 40), 40, object);
    } else if (name == "plane") {
      out.scene.AddRectangle(FacingCamera(0.2, 80), 100, 80, object);
    } else if (name == "board") {
      Material board = object;
      board.albedo = 0.85;
      board.checker_mm = 15;
      board.checker_albedo = 0.06;
      board.label = SurfaceLabel::kBoard;
      out.scene.AddRectangle(FacingCamera(0.2, 80), 67.5, 52.5, board);
    } else {
      throw UnknownObject(spec);
    }
  } else {
    TriangleMesh m = ReadMesh(spec);
    SHERD_CHECK_INPUT(!m.triangles.empty(), spec, ": has no faces; the virtual rig needs a triangle mesh");
    m.Check();
    const Eigen::Vector3f shift = PlatterShift(m).cast<float>();
    for (auto& v : m.vertices) v += shift;
    object.use_vertex_colors = !m.colors.empty();
    out.scene.AddMesh(m, Rigid3d::Identity(), object);
    out.mesh = std::move(m);
  }
  AddPlatter(o, &out.scene);
  out.scene.Commit();
  return out;
}

void AddPlatter(const ObjectSceneOptions& o, Scene* scene) {
  if (!o.platter) return;
  Material platter;
  platter.albedo = o.platter_albedo;
  platter.label = SurfaceLabel::kPlatter;
  scene->AddDisc(Rigid3d::Identity(), o.platter_radius_mm, platter);
}

}  // namespace sherd
