// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd info` on good and corrupt files, through the command line.
#include "host/cli/info.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/io/ply.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using sherd::testing::RunCommand;

const fs::path kFixtures = SHERD_FIXTURES;

class Info : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sherd::testing::ScratchDir("sherd_info_test");
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  fs::path dir_;
};

std::string GoodCloud(int n) {
  PointCloud c;
  for (int i = 0; i < n; ++i) c.positions.emplace_back(float(i), float(2 * i), float(-i));
  return SerializePly(c, {});
}

TEST_F(Info, DescribesFixtures) {
  const auto r = RunCommand(std::string(SHERD_SHERD_EXE) + " info " + (kFixtures / "pcl_cloud_binary.ply").string() + " " +
                            (kFixtures / "open3d_box_mesh.ply").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("element camera 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("points: 25 (normals yes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("triangles: 12"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("size (10.0000, 20.0000, 30.0000)"), std::string::npos) << r.output;
  const auto j = FileInfo(Write("g.ply", GoodCloud(5)));
  EXPECT_EQ(j["points"], 5);
  EXPECT_EQ(j["bounding_box"]["max"][1], 8.0);
}

// Every kind of damage: exit status 2, and stderr names the file and the fault.
TEST_F(Info, CorruptFilesExitWithStatus2AndSayWhy) {
  std::string truncated = GoodCloud(1000);
  truncated.resize(truncated.size() / 2);
  std::string lies_more = GoodCloud(10);
  lies_more.replace(lies_more.find("vertex 10"), 9, "vertex 99");
  std::string lies_less = GoodCloud(10);
  lies_less.replace(lies_less.find("vertex 10"), 9, "vertex 5 ");
  std::string huge = GoodCloud(2);
  huge.replace(huge.find("vertex 2"), 8, "vertex 1000000000000");
  std::string nan = GoodCloud(3);
  const float q = std::nanf("");
  std::memcpy(&nan[nan.size() - 4], &q, 4);
  const std::pair<std::string, std::string> cases[] = {
      {truncated, "claims 1000 records"},
      {lies_more, "claims 99 records"},
      {lies_less, "bytes follow the last element"},
      {huge, "claims 1000000000000 records"},
      {nan, "non-finite position"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown property type 'quad'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no 'end_header'"},
      {"v 0 0 0\nf 1 2 3\n", "out of range"},
      {"\x89PNG\r\n\x1a\n", "not a PLY or OBJ file"},
  };
  int i = 0;
  for (const auto& [bytes, why] : cases) {
    const fs::path f = Write("bad" + std::to_string(i++) + ".ply", bytes);
    const auto r = RunCommand(std::string(SHERD_SHERD_EXE) + " info " + f.string());
    EXPECT_EQ(r.status, 2) << why << "\n" << r.output;
    EXPECT_NE(r.output.find(f.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(why), std::string::npos) << r.output;
  }
}

TEST_F(Info, UsageErrorsExitWith2) {
  EXPECT_EQ(RunCommand(std::string(SHERD_SHERD_EXE) + " info").status, 2);
  EXPECT_EQ(RunCommand(std::string(SHERD_SHERD_EXE) + " info /nonexistent.ply").status, 2);
  EXPECT_EQ(RunCommand(std::string(SHERD_SHERD_EXE) + " --help").status, 0);
  const auto r = RunCommand(std::string(SHERD_SHERD_EXE) + " info --drop-nonfinite --json " +
                            (kFixtures / "pcl_organised_nan_ascii.ply").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"dropped_nonfinite\": 2"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace sherd
