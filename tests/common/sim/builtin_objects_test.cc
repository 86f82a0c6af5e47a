// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/builtin_objects.h"

#include <gtest/gtest.h>

#include <map>

#include "common/base/error.h"
#include "common/sim/mesh_distance.h"
#include "common/sim/object_scene.h"

namespace sherd {
namespace {

// A closed, consistently oriented mesh uses every directed edge exactly once and its
// reverse exactly once. Returns the number of edges that break this.
long BadEdges(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  long bad = 0;
  for (const auto& [e, n] : directed) {
    auto rev = directed.find({e.second, e.first});
    if (n != 1 || rev == directed.end() || rev->second != 1) ++bad;
  }
  return bad;
}

TEST(BuiltinObjects, AmphoraIsClosedOutwardAndTheRightSize) {
  AmphoraOptions o;
  o.segments = 96;
  o.rows = 80;
  const TriangleMesh m = MakeAmphora(o);
  EXPECT_NO_THROW(m.Check());
  EXPECT_EQ(BadEdges(m), 0);
  EXPECT_GT(SignedVolume(m), 0);
  const BoundingBox b = m.Bounds();
  EXPECT_NEAR(b.min.z(), 0, 1e-4);
  EXPECT_NEAR(b.max.z(), 150, 1e-3);
  EXPECT_GT(b.Size().x(), 100);  // handles stick out beyond the ~100 mm body
  EXPECT_LT(b.Size().y(), 105);
  EXPECT_EQ(m.colors.size(), m.vertices.size());
  // The wall: volume of the solid is far less than that of the filled outline.
  EXPECT_LT(SignedVolume(m), 0.5 * 3.14159 * 50 * 50 * 150);
}

TEST(BuiltinObjects, DefaultAmphoraIsAMillionTriangles) {
  const TriangleMesh m = MakeAmphora();
  EXPECT_GT(m.triangles.size(), 1000000u);
  EXPECT_EQ(BadEdges(m), 0);
}

// The stamp is the amphora's one feature that does not repeat every half turn: with it,
// the vessel turned by 180 degrees is a different shape; without it, the same.
TEST(BuiltinObjects, TheStampBreaksTheHalfTurnSymmetry) {
  for (const bool stamp : {true, false}) {
    AmphoraOptions o;
    o.segments = 360, o.rows = 300, o.stamp = stamp;
    const TriangleMesh m = MakeAmphora(o);
    const MeshDistance distance(m);
    std::vector<Eigen::Vector3f> turned;
    for (const auto& v : m.vertices) turned.emplace_back(-v.x(), -v.y(), v.z());
    double worst = 0;
    for (double d : distance.Distances(turned)) worst = std::max(worst, d);
    if (stamp) {
      EXPECT_GT(worst, 0.6);
    } else {
      EXPECT_LT(worst, 0.05);
    }
  }
}

TEST(BuiltinObjects, SherdIsClosedOutwardAndRough) {
  SherdOptions o;
  o.segments = 180;
  o.rings = 30;
  const TriangleMesh m = MakeSherd(o);
  EXPECT_EQ(BadEdges(m), 0);
  const double v = SignedVolume(m);
  EXPECT_GT(v, 0);
  // About area x thickness: a ~70 mm piece of an 8 mm wall.
  EXPECT_GT(v, 0.5 * 3.14159 * 30 * 30 * 8);
  EXPECT_LT(v, 1.5 * 3.14159 * 40 * 40 * 8);
  EXPECT_NEAR(m.Bounds().min.z(), 0, 1e-4);
  // Different seeds give different fragments.
  SherdOptions o2 = o;
  o2.seed = 8;
  EXPECT_NE(MakeSherd(o2).vertices[500], m.vertices[500]);
}

// The stone: closed, outward, standing on z = 0, and like no turned copy of itself (the
// registration of scans without a prior needs an object no rotation maps onto itself).
TEST(BuiltinObjects, StoneIsClosedOutwardAndHasNoSymmetry) {
  StoneOptions o;
  o.rows = 60, o.segments = 120;
  const TriangleMesh m = MakeStone(o);
  EXPECT_NO_THROW(m.Check());
  EXPECT_EQ(BadEdges(m), 0);
  EXPECT_GT(SignedVolume(m), 0);
  const BoundingBox b = m.Bounds();
  EXPECT_NEAR(b.min.z(), 0, 1e-4);
  EXPECT_NEAR(b.Size().z(), o.height_mm, 0.25 * o.height_mm);
  const MeshDistance distance(m);
  const Eigen::Vector3f centre = (0.5 * (b.min + b.max)).cast<float>();
  for (const auto& axis : {Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY()})
    for (float angle : {float(M_PI / 2), float(M_PI)}) {
      const Eigen::Matrix3f r = Eigen::AngleAxisf(angle, axis).toRotationMatrix();
      double sum = 0;
      for (const auto& v : m.vertices) sum += distance.Distance((r * (v - centre) + centre).cast<double>());
      EXPECT_GT(sum / double(m.vertices.size()), 2.0) << "turned " << angle << " rad about " << axis.transpose();
    }
}

TEST(BuiltinObjects, ObjectScenes) {
  for (const auto& name : BuiltinObjectNames()) {
    if (name == "amphora") continue;  // covered above; slow under sanitizers
    const ObjectScene s = MakeObjectScene("builtin:" + name);
    EXPECT_FALSE(s.scene.Bounds(name == "board" ? SurfaceLabel::kBoard : SurfaceLabel::kObject).empty) << name;
  }
  EXPECT_THROW(MakeObjectScene("builtin:teapot"), InputError);
  EXPECT_THROW(MakeObjectScene("/nonexistent/mesh.ply"), InputError);
}

}  // namespace
}  // namespace sherd
