// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/ply.h"

#include <gtest/gtest.h>

#include "tests/cli_util.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/base/error.h"
#include "common/base/file_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
const fs::path kFixtures = SHERD_FIXTURES;

PointCloud SampleCloud(bool normals, bool colors, bool quality, int n = 50) {
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    c.positions.emplace_back(0.1f * i - 3, std::sin(0.3f * i) * 100, 400.f + i * 0.001f);
    if (normals) c.normals.push_back(Eigen::Vector3f(std::cos(0.1f * i), std::sin(0.1f * i), 0.5f).normalized());
    if (colors) c.colors.push_back({std::uint8_t(i), std::uint8_t(255 - i), std::uint8_t(i * 3)});
    if (quality) c.quality.push_back(0.01f * i);
  }
  return c;
}

// What a test expects the reader to throw: an InputError whose message holds `part`.
void ExpectRejected(const std::string& bytes, const std::string& part) {
  try {
    ParsePly(bytes.data(), bytes.size(), "bad.ply");
    FAIL() << "accepted; expected an error containing '" << part << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.ply"), std::string::npos) << what;
    EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

struct RoundTripCase {
  PlyFormat format;
  bool dbl, normals, colors, quality, faces;
};

class PlyRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(PlyRoundTrip, ReadsBackWhatItWrote) {
  const auto p = GetParam();
  // Binary bodies are written in parallel blocks of 16384 vertices: several of them.
  PointCloud c = SampleCloud(p.normals, p.colors, p.quality, p.format == PlyFormat::kAscii ? 50 : 40000);
  std::vector<Eigen::Vector3i> tris;
  if (p.faces)
    for (int i = 0; i + 2 < int(c.size()); i += 3) tris.emplace_back(i, i + 1, i + 2);
  PlyWriteOptions o;
  o.format = p.format;
  o.double_precision = p.dbl;
  const std::string bytes = SerializePly(c, tris, o);
  const PlyData d = ParsePly(bytes.data(), bytes.size(), "mem.ply");
  ASSERT_EQ(d.cloud.size(), c.size());
  EXPECT_EQ(d.header.format, p.format);
  EXPECT_EQ(d.cloud.HasNormals(), p.normals);
  EXPECT_EQ(d.cloud.HasColors(), p.colors);
  EXPECT_EQ(d.cloud.HasQuality(), p.quality);
  for (std::size_t i = 0; i < c.size(); ++i) {
    // Binary and shortest-round-trip ASCII are both exact for float data.
    EXPECT_EQ(d.cloud.positions[i], c.positions[i]) << i;
    if (p.normals) {
      EXPECT_EQ(d.cloud.normals[i], c.normals[i]);
    }
    if (p.colors) {
      EXPECT_EQ(d.cloud.colors[i], c.colors[i]);
    }
    if (p.quality) {
      EXPECT_EQ(d.cloud.quality[i], c.quality[i]);
    }
  }
  EXPECT_EQ(d.triangles, tris);
}

std::vector<RoundTripCase> AllCases() {
  std::vector<RoundTripCase> v;
  for (PlyFormat f : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii})
    for (int bits = 0; bits < 32; ++bits)
      v.push_back({f, bool(bits & 1), bool(bits & 2), bool(bits & 4), bool(bits & 8), bool(bits & 16)});
  return v;
}
INSTANTIATE_TEST_SUITE_P(AllLayouts, PlyRoundTrip, ::testing::ValuesIn(AllCases()));

TEST(Ply, WritesAtomicallyToDisk) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_ply_test");
  fs::create_directories(dir);
  const fs::path f = dir / "cloud.ply";
  WritePly(f, SampleCloud(true, true, true));
  const PlyData d = ReadPly(f);
  EXPECT_EQ(d.cloud.size(), 50u);
  for (const auto& e : fs::directory_iterator(dir))  // no temporary left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  fs::remove_all(dir);
}

std::vector<Eigen::Vector3d> ReferencePoints() {
  std::ifstream in(kFixtures / "reference_points.txt");
  std::vector<Eigen::Vector3d> pts;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Eigen::Vector3d p;
    s >> p.x() >> p.y() >> p.z();
    pts.push_back(p);
  }
  return pts;
}

TEST(PlyFixtures, Open3dClouds) {
  const auto ref = ReferencePoints();
  ASSERT_EQ(ref.size(), 25u);
  for (const char* name : {"open3d_cloud_binary.ply", "open3d_cloud_ascii.ply"}) {
    const PlyData d = ReadPly(kFixtures / name);
    ASSERT_EQ(d.cloud.size(), 25u) << name;
    EXPECT_TRUE(d.cloud.HasNormals());
    EXPECT_TRUE(d.cloud.HasColors());
    for (std::size_t i = 0; i < ref.size(); ++i)
      EXPECT_LT((d.cloud.positions[i].cast<double>() - ref[i]).norm(), 1e-4) << name << " " << i;
    for (const auto& n : d.cloud.normals) EXPECT_NEAR(n.norm(), 1.0, 1e-5);
  }
}

TEST(PlyFixtures, Open3dMeshes) {
  for (const char* name : {"open3d_box_mesh.ply", "open3d_box_mesh_ascii.ply"}) {
    const PlyData d = ReadPly(kFixtures / name);
    EXPECT_EQ(d.cloud.size(), 8u) << name;
    EXPECT_EQ(d.triangles.size(), 12u) << name;
    const BoundingBox b = d.cloud.Bounds();
    EXPECT_LT((b.Size() - Eigen::Vector3d(10, 20, 30)).norm(), 1e-9) << name;
  }
}

TEST(PlyFixtures, PclCloudsWithCameraElement) {
  const auto ref = ReferencePoints();
  for (const char* name : {"pcl_cloud_binary.ply", "pcl_cloud_ascii.ply"}) {
    const PlyData d = ReadPly(kFixtures / name);
    ASSERT_EQ(d.cloud.size(), 25u) << name;
    EXPECT_TRUE(d.cloud.HasNormals());
    ASSERT_NE(d.header.Find("camera"), nullptr);
    for (std::size_t i = 0; i < ref.size(); ++i)
      EXPECT_LT((d.cloud.positions[i].cast<double>() - ref[i]).norm(), 1e-4) << name << " " << i;
  }
}

TEST(PlyFixtures, PclOrganisedNaNsRejectedOrDropped) {
  EXPECT_THROW(ReadPly(kFixtures / "pcl_organised_nan_ascii.ply"), InputError);
  PlyReadOptions o;
  o.drop_nonfinite = true;
  const PlyData d = ReadPly(kFixtures / "pcl_organised_nan_ascii.ply", o);
  EXPECT_EQ(d.cloud.size(), 4u);
  EXPECT_EQ(d.dropped_nonfinite, 2u);
  EXPECT_EQ(d.cloud.positions[3], Eigen::Vector3f(10, 11, 12));
}

TEST(PlyFixtures, BigEndianWithQuad) {
  const auto ref = ReferencePoints();
  const PlyData d = ReadPly(kFixtures / "bigendian_quad.ply");
  ASSERT_EQ(d.cloud.size(), 25u);
  EXPECT_TRUE(d.cloud.HasColors());
  for (std::size_t i = 0; i < ref.size(); ++i)
    EXPECT_LT((d.cloud.positions[i].cast<double>() - ref[i]).norm(), 1e-4);
  ASSERT_EQ(d.triangles.size(), 3u);  // a triangle and a quad split in two
  EXPECT_EQ(d.triangles[1], Eigen::Vector3i(3, 4, 5));
  EXPECT_EQ(d.triangles[2], Eigen::Vector3i(3, 5, 6));
}

TEST(PlyFixtures, CloudCompareAndMeshLabLayouts) {
  const PlyData cc = ReadPly(kFixtures / "cloudcompare_style.ply");
  ASSERT_TRUE(cc.cloud.HasQuality());
  EXPECT_EQ(cc.cloud.quality[7], 7.f);
  const PlyData ml = ReadPly(kFixtures / "meshlab_style_ascii.ply");
  EXPECT_EQ(ml.cloud.size(), 4u);
  EXPECT_EQ(ml.triangles.size(), 2u);
  EXPECT_EQ(ml.cloud.quality[1], 0.25f);
  EXPECT_EQ(ml.cloud.colors[3], (Rgb{10, 20, 30}));
}

// ---- corrupt input ----------------------------------------------------------------------

std::string Header(const std::string& body_format, const std::string& elements) {
  return "ply\nformat " + body_format + " 1.0\n" + elements + "end_header\n";
}

std::string BinaryCloud(int n) {
  std::string s = Header("binary_little_endian", "element vertex " + std::to_string(n) +
                                                     "\nproperty float x\nproperty float y\nproperty float z\n");
  for (int i = 0; i < 3 * n; ++i) {
    const float v = float(i);
    s.append(reinterpret_cast<const char*>(&v), 4);
  }
  return s;
}

TEST(PlyCorrupt, TruncatedBody) {
  std::string s = BinaryCloud(100);
  s.resize(s.size() - 600);
  ExpectRejected(s, "claims 100 records");
}

TEST(PlyCorrupt, TruncatedFaceList) {
  std::string s = Header("binary_little_endian",
                         "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1\nproperty list uchar int vertex_indices\n");
  s.append(36, '\0');
  s.push_back(char(200));  // 200 indices claimed, none present
  ExpectRejected(s, "truncated: face 0");
}

TEST(PlyCorrupt, HeaderClaimsTooFew) {
  std::string s = BinaryCloud(100);
  s.replace(s.find("vertex 100"), 10, "vertex 90 ");
  ExpectRejected(s, "bytes follow the last element");
}

TEST(PlyCorrupt, HugeCountIsNotAllocated) {
  std::string s = BinaryCloud(2);
  const std::size_t at = s.find("vertex 2");
  s.replace(at, 8, "vertex 1000000000000");
  ExpectRejected(s, "claims 1000000000000 records");
  std::string a = Header("ascii", "element vertex 18446744073709551615\nproperty float x\nproperty float y\nproperty float z\n") + "1 2 3\n";
  ExpectRejected(a, "claims 18446744073709551615");
  ExpectRejected(Header("ascii", "element vertex 99999999999999999999999\nproperty float x\n"), "invalid count");
}

TEST(PlyCorrupt, UnknownPropertyType) {
  ExpectRejected(Header("binary_little_endian", "element vertex 1\nproperty float128 x\n"), "unknown property type 'float128'");
  ExpectRejected(Header("binary_little_endian", "element face 1\nproperty list float int vertex_indices\n"),
                 "list count type must be an integer");
}

TEST(PlyCorrupt, NonFiniteValues) {
  std::string s = BinaryCloud(3);
  const float nan = std::nanf("");
  std::memcpy(&s[s.size() - 8], &nan, 4);
  ExpectRejected(s, "vertex 2 has a non-finite position");
  ExpectRejected(Header("ascii", "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n") + "1 inf 3\n",
                 "non-finite");
}

TEST(PlyCorrupt, BadHeaders) {
  ExpectRejected("plx\n", "not a PLY file");
  ExpectRejected("", "not a PLY file");
  ExpectRejected("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no 'end_header'");
  ExpectRejected("ply\nend_header\n", "no 'format'");
  ExpectRejected("ply\nformat ascii 2.0\nend_header\n", "unsupported PLY version");
  ExpectRejected("ply\nformat ebcdic 1.0\nend_header\n", "unknown format");
  ExpectRejected(Header("ascii", "property float x\n"), "property before any element");
  ExpectRejected(Header("ascii", "element vertex 1\nproperty float x\nproperty float x\n"), "declared twice");
  ExpectRejected(Header("ascii", "element vertex 1\nproperty float x\nbogus line\n"), "unknown keyword 'bogus'");
  ExpectRejected(Header("ascii", "element vertex 1\nproperty float y\nproperty float z\n") + "1 2\n", "no property 'x'");
}

TEST(PlyCorrupt, BadBodies) {
  const std::string xyz = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
  ExpectRejected(Header("ascii", xyz) + "1 2 zebra\n", "'zebra' is not a valid float");
  ExpectRejected(Header("ascii", xyz + "element face 1\nproperty list uchar int vertex_indices\n") + "1 2 3\n3 0 0 7\n",
                 "face index 7");
  ExpectRejected(Header("ascii", xyz + "element face 1\nproperty list uchar int vertex_indices\n") + "1 2 3\n2 0 0\n",
                 "has 2 vertices");
  ExpectRejected(Header("ascii", xyz + "element face 1\nproperty list char int vertex_indices\n") + "1 2 3\n-3 0 0 0\n",
                 "negative list length");
  ExpectRejected(Header("ascii", xyz + "element face 1\nproperty list uchar int vertex_indices\n") + "1 2 3\n3 0 -1 0\n",
                 "out of range");
}

TEST(PlyCorrupt, DropNonFiniteRefusedWithFaces) {
  const std::string s = Header("ascii",
                               "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar int vertex_indices\n") +
                        "0 0 0\nnan 0 0\n1 1 1\n3 0 1 2\n";
  PlyReadOptions o;
  o.drop_nonfinite = true;
  EXPECT_THROW(ParsePly(s.data(), s.size(), "bad.ply", o), InputError);
}

TEST(Ply, MissingFileNamesIt) {
  try {
    ReadPly("/nonexistent/dir/cloud.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/cloud.ply"), std::string::npos);
  }
}

}  // namespace
}  // namespace sherd
