// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/multiview.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"
#include "common/sim/builtin_objects.h"
#include "host/registration/register.h"
#include "tests/host/registration/perturbation.h"

namespace sherd {
namespace {

struct Views {
  std::vector<PointCloud> clouds;           // camera frames
  std::vector<Rigid3d> object_from_camera;  // the truth
};

// n views around a turntable of a coarse amphora: random points on the triangles that
// face the camera (occlusion ignored), 0.02 mm of noise, in each camera's frame.
Views MakeTurntableViews(int n, int points_per_view, std::mt19937& rng) {
  AmphoraOptions ao;
  ao.segments = 240, ao.rows = 200;
  const TriangleMesh m = MakeAmphora(ao);
  const Rigid3d turntable_from_camera = LookAt({0, -400, 200}, {0, 0, 70}, {0, 0, 1});
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.02);
  Views v;
  for (int k = 0; k < n; ++k) {
    // The platter turns by angle; the camera, seen from the object, turns the other way.
    const Rigid3d object_from_camera = RotZ(-2 * M_PI * k / n) * turntable_from_camera;
    const Eigen::Vector3d eye = object_from_camera.translation();
    std::vector<int> facing;
    std::vector<double> area;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tri = m.triangles[t];
      const Eigen::Vector3d a = m.vertices[tri[0]].cast<double>(), b = m.vertices[tri[1]].cast<double>(),
                            c = m.vertices[tri[2]].cast<double>();
      const Eigen::Vector3d cr = (b - a).cross(c - a);
      if (cr.dot((eye - a).normalized()) > 0.3 * cr.norm()) facing.push_back(int(t)), area.push_back(cr.norm());
    }
    std::discrete_distribution<int> pick(area.begin(), area.end());
    PointCloud c;
    const Rigid3d camera_from_object = object_from_camera.inverse();
    for (int i = 0; i < points_per_view; ++i) {
      const auto& tri = m.triangles[std::size_t(facing[std::size_t(pick(rng))])];
      double s = u(rng), r = u(rng);
      if (s + r > 1) s = 1 - s, r = 1 - r;
      const Eigen::Vector3d a = m.vertices[tri[0]].cast<double>(), b = m.vertices[tri[1]].cast<double>(),
                            cc = m.vertices[tri[2]].cast<double>();
      const Eigen::Vector3d nrm = (b - a).cross(cc - a).normalized();
      const Eigen::Vector3d p = a + s * (b - a) + r * (cc - a) + noise(rng) * nrm;
      c.positions.push_back((camera_from_object * p).cast<float>());
      c.normals.push_back((camera_from_object.linear() * nrm).cast<float>());
    }
    v.clouds.push_back(std::move(c));
    v.object_from_camera.push_back(object_from_camera);
  }
  return v;
}

TEST(Multiview, SamplingKeepsOnePointPerCell) {
  PointCloud c;
  for (int i = 0; i < 100; ++i) c.positions.emplace_back(0.1f * float(i), 0, 0);  // 0 .. 9.9 mm
  c.quality.assign(100, 1.0f);
  const PointCloud s = SampleOnePerCell(c, 1.0);
  EXPECT_EQ(s.size(), 10u);
  EXPECT_EQ(s.quality.size(), 10u);
  EXPECT_EQ(SampleOnePerCell(c, 0).size(), 100u);
}

TEST(Multiview, TheRigsPriorStaysExact) {
  std::mt19937 rng(1);
  const Views v = MakeTurntableViews(12, 30000, rng);
  const MultiviewResult r = RegisterViews(v.clouds, v.object_from_camera);
  const PoseErrors e = ComparePoses(r.object_from_camera, v.object_from_camera);
  EXPECT_LT(e.max_rotation_deg, 0.02);
  EXPECT_LT(e.max_translation_mm, 0.1);
  for (const auto& edge : r.edges) EXPECT_TRUE(edge.used) << edge.i << "-" << edge.j;
}

// Every view's prior off by 3 degrees and 5 mm, in random directions: the registration
// finds the true relative poses again.
TEST(Multiview, RecoversFromAPriorOffByThreeDegreesAndFiveMillimetres) {
  std::mt19937 rng(2);
  const Views v = MakeTurntableViews(12, 30000, rng);
  std::vector<Rigid3d> prior;
  for (const auto& t : v.object_from_camera) prior.push_back(sherd::testing::Perturbation(rng, 3, 5) * t);
  const PoseErrors before = ComparePoses(prior, v.object_from_camera);
  const MultiviewResult r = RegisterViews(v.clouds, prior);
  const PoseErrors after = ComparePoses(r.object_from_camera, v.object_from_camera);
  std::printf("prior: max %.3f deg / %.3f mm; registered: max %.4f deg / %.4f mm\n", before.max_rotation_deg,
              before.max_translation_mm, after.max_rotation_deg, after.max_translation_mm);
  EXPECT_GT(before.max_rotation_deg, 3);
  EXPECT_LT(after.max_rotation_deg, 0.05);
  EXPECT_LT(after.max_translation_mm, 0.2);
}

TEST(Multiview, BadInputIsNamed) {
  std::mt19937 rng(3);
  Views v = MakeTurntableViews(3, 2000, rng);
  EXPECT_THROW(RegisterViews({v.clouds[0]}, {v.object_from_camera[0]}), InputError);
  EXPECT_THROW(RegisterViews(v.clouds, {v.object_from_camera[0]}), InputError);
  v.clouds[1].normals.clear();
  try {
    RegisterViews(v.clouds, v.object_from_camera);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sherd
