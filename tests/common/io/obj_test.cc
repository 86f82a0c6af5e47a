// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/obj.h"

#include <gtest/gtest.h>

#include "tests/cli_util.h"

#include <filesystem>

#include "common/base/error.h"
#include "common/io/ply.h"

namespace sherd {
namespace {

TriangleMesh Parse(const std::string& s) { return ParseObj(s.data(), s.size(), "t.obj"); }

TEST(Obj, AllFaceForms) {
  const TriangleMesh m = Parse(
      "# cube corner\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "f 1 2 3\nf 1/1 3/1 4/1\nf 1//1 2//1 3//1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -3 -2\n");
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 1u + 1 + 1 + 2 + 1);
  EXPECT_EQ(m.triangles.back(), Eigen::Vector3i(0, 1, 2));
  ASSERT_EQ(m.normals.size(), 4u);
  EXPECT_EQ(m.normals[0], Eigen::Vector3f(0, 0, 1));
}

TEST(Obj, VertexColours) {
  const TriangleMesh m = Parse("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n");
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[1], (Rgb{0, 255, 0}));
}

TEST(Obj, ErrorsNameTheLine) {
  auto expect = [](const std::string& s, const std::string& part) {
    try {
      Parse(s);
      FAIL() << "accepted: " << s;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "line 3: vertex index 3 is out of range");
  expect("v 0 0\n", "line 1");
  expect("v 0 0 x\n", "'x' is not a number");
  expect("v 0 0 0\nv 1 1 1\nf 1 2\n", "face with 2 vertices");
  expect("v 0 0 nan\n", "non-finite");
  expect("# nothing\n", "no vertices");
  expect(std::string("v 0 0 0\n\0\0\0", 11), "binary data");
  expect("v 0 0 0\x1a\n", "not a PLY or OBJ file");
}

TEST(Obj, WriteReadRoundTripAndDispatch) {
  TriangleMesh m = Parse("v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  m.ComputeVertexNormals();
  const auto dir = sherd::testing::ScratchDir("sherd_obj_test");
  std::filesystem::create_directories(dir);
  WriteObj(dir / "t.obj", m);
  const TriangleMesh back = ReadMesh(dir / "t.obj");  // chosen by content: OBJ
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.vertices, m.vertices);
  ASSERT_EQ(back.normals.size(), m.normals.size());
  WritePly(dir / "t.ply", m);
  EXPECT_EQ(ReadMesh(dir / "t.ply").triangles, m.triangles);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sherd
