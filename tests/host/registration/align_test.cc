// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd align` end to end: files in, transform file out, bad input named.
#include "host/registration/align.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common/base/error.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "common/sl/calibration.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using sherd::testing::RunCommand;

TEST(Align, CommandLineRecoversTheMotionAndNamesBadInput) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_align_test");
  fs::create_directories(dir);
  TriangleMesh m = MakeSherd();
  PointCloud target = m.ToPointCloud();  // no normals: align estimates them
  target.normals.clear();
  PointCloud source;
  Rigid3d moved = Rigid3d::Identity();
  moved.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  moved.translation() = Eigen::Vector3d(0.8, -0.5, 1.0);
  for (const auto& t : m.triangles)
    source.positions.push_back(
        (moved * ((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3).cast<double>()).cast<float>());
  WritePly(dir / "src.ply", source);
  WritePly(dir / "tgt.ply", target);
  const std::string exe = SHERD_SHERD_EXE;
  auto r = RunCommand(exe + " align " + (dir / "src.ply").string() + " " + (dir / "tgt.ply").string() +
                      " --max-distance 4 --kernel-scale 1 --out " + (dir / "t.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const Rigid3d t = ReadTransformFile(dir / "t.json");
  const Rigid3d error = t * moved;
  EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.02);
  EXPECT_LT(error.translation().norm(), 0.02);
  // --init takes the output of a previous run: starting at the answer, it stays there.
  r = RunCommand(exe + " align " + (dir / "src.ply").string() + " " + (dir / "tgt.ply").string() + " --init " +
                 (dir / "t.json").string() + " --out " + (dir / "t2.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LT(RotationAngle(ReadTransformFile(dir / "t2.json") * moved) * 180 / M_PI, 0.02);
  std::ofstream(dir / "bad.json") << "{\"target_from_source\": [1, 0, 0]}";
  r = RunCommand(exe + " align " + (dir / "src.ply").string() + " " + (dir / "tgt.ply").string() + " --init " +
                 (dir / "bad.json").string() + " --out " + (dir / "t3.json").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "t3.json"));
  std::ofstream(dir / "broken.ply") << "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nend_header\n1\n";
  r = RunCommand(exe + " align " + (dir / "broken.ply").string() + " " + (dir / "tgt.ply").string() + " --out " +
                 (dir / "t4.json").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("broken.ply"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// From a start 40 degrees off, ICP alone fails and says so (exit 1, its figures, no file);
// --global finds the motion, in metres as in millimetres.
TEST(Align, FarFromTheTruthGlobalFindsItAndICPAloneSaysItFailed) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_align_far_test");
  fs::create_directories(dir);
  TriangleMesh m = MakeSherd();
  m.ComputeVertexNormals();
  const PointCloud target = m.ToPointCloud();
  Rigid3d moved = Rigid3d::Identity();
  moved.linear() = Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  moved.translation() = Eigen::Vector3d(30, -20, 15);
  PointCloud source;
  for (std::size_t i = 0; i < target.size(); i += 2)
    source.positions.push_back((moved * target.positions[i].cast<double>()).cast<float>());
  const std::string exe = SHERD_SHERD_EXE;
  for (double scale : {1.0, 0.001}) {
    PointCloud s = source, t = target;
    for (auto& p : s.positions) p *= float(scale);
    for (auto& p : t.positions) p *= float(scale);
    WritePly(dir / "src.ply", s);
    WritePly(dir / "tgt.ply", t);
    const std::string files = (dir / "src.ply").string() + " " + (dir / "tgt.ply").string();
    if (scale == 1) {  // in metres the default reach (2 units) spans the whole object
      const auto r = RunCommand(exe + " align " + files + " --out " + (dir / "icp.json").string());
      EXPECT_EQ(r.status, 1) << r.output;
      EXPECT_NE(r.output.find("fitness"), std::string::npos) << r.output;
      EXPECT_FALSE(fs::exists(dir / "icp.json"));
    }
    const auto r = RunCommand(exe + " align " + files + " --global --out " + (dir / "global.json").string());
    ASSERT_EQ(r.status, 0) << r.output;
    Rigid3d moved_here = moved;
    moved_here.translation() *= scale;
    const Rigid3d error = ReadTransformFile(dir / "global.json") * moved_here;
    EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.02) << "scale " << scale;
    EXPECT_LT(error.translation().norm(), 0.02 * scale) << "scale " << scale;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sherd
