// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/scan_pieces.h"

#include <gtest/gtest.h>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "host/registration/register.h"
#include "tests/cli_util.h"
#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::vector<std::string>& argv) {
  try {
    RunProgram(argv, "running the probe");
  } catch (const InputError& e) {
    return std::string("input: ") + e.what();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RunProgram, NamesTheProgramAndHowItFailed) {
  EXPECT_EQ(ErrorOf({"true"}), "");
  const std::string missing = ErrorOf({"/nonexistent/sherd-scan", "scan"});
  EXPECT_NE(missing.find("input: running the probe: cannot run /nonexistent/sherd-scan"), std::string::npos) << missing;
  const std::string failed = ErrorOf({"sh", "-c", "exit 3"});
  EXPECT_NE(failed.find("running the probe: sh exited with status 3"), std::string::npos) << failed;
  const std::string killed = ErrorOf({"sh", "-c", "kill -9 $$"});
  EXPECT_NE(killed.find("sh was killed by signal 9"), std::string::npos) << killed;
}

TEST(FindScanner, TakesTheGivenPathElseTheBuildTreesProgram) {
  EXPECT_EQ(FindScanner("/opt/rig/sherd-scan"), "/opt/rig/sherd-scan");
  // This test program is built under tests/, beside the build tree's host/ and device/.
  const fs::path found = FindScanner("");
  ASSERT_TRUE(fs::exists(found)) << found;
  EXPECT_TRUE(fs::equivalent(found, SHERD_SCAN_EXE)) << found;
}

// A block tilted on the platter, scanned by the device program: the registered cloud must
// lie on the block's mesh once moved by the transform ScanPiece gives. A frame off by the
// platter shift or by view 0's pose would put it millimetres away.
TEST(ScanPiece, TheCloudLiesOnItsMeshUnderTheTransformGiven) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_scan_piece_test");
  fs::remove_all(dir);
  fs::create_directories(dir);
  TriangleMesh block = sherd::testing::Box(40, 30, 12);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 0.5).normalized())).toRotationMatrix();
  for (auto& v : block.vertices) v = (r * v.cast<double>() + Eigen::Vector3d(70, -20, 300)).cast<float>();
  WritePly(dir / "block.ply", block);
  const PieceScan scan =
      ScanPiece(dir / "block.ply", dir / "session", dir / "block_scan.ply", {.scanner = SHERD_SCAN_EXE, .views = 12});
  const PointCloud cloud = ReadPointCloud(dir / "block_scan.ply");
  ASSERT_GT(cloud.size(), 5000u);
  EXPECT_TRUE(fs::exists(dir / "block_scan.json"));
  EXPECT_EQ(scan.registration["sessions"][0]["views"].size(), 12u);
  const MeshDistance distance(block);
  auto mean_distance = [&](const Rigid3d& mesh_from_model) {
    PointCloud moved = cloud;
    TransformCloud(&moved, mesh_from_model);
    return SummariseErrors(distance.Distances(moved.positions), 0.5);
  };
  // A frame off would put the cloud millimetres away. What is left is the registration's:
  // a box's flat faces over 12 views register to 0.04-0.3 degrees, as the sensor's noise
  // falls (measured over four start angles), which leaves points up to 0.25 mm off.
  const SurfaceErrorStats under_truth = mean_distance(scan.mesh_from_model);
  EXPECT_LT(under_truth.mean_mm, 0.05);                                // 0.035 measured
  EXPECT_LT(double(under_truth.beyond), 0.01 * double(cloud.size()));  // none measured
  EXPECT_GT(mean_distance(Rigid3d::Identity()).mean_mm, 10);  // the shift onto the platter is not nothing

  // Run again (as an interrupted set is): the complete session is kept, not scanned anew.
  const auto written = fs::last_write_time(dir / "session" / "session.json");
  const PieceScan again =
      ScanPiece(dir / "block.ply", dir / "session", dir / "block_scan.ply", {.scanner = SHERD_SCAN_EXE, .views = 12});
  EXPECT_EQ(fs::last_write_time(dir / "session" / "session.json"), written);
  EXPECT_TRUE(again.mesh_from_model.isApprox(scan.mesh_from_model, 1e-9));

  // A mesh the device program cannot read fails with its status, the piece named.
  WriteFileAtomically(dir / "broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  try {
    ScanPiece(dir / "broken.ply", dir / "broken_session", dir / "broken_scan.ply", {.scanner = SHERD_SCAN_EXE});
    ADD_FAILURE() << "a broken mesh was scanned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.ply on the virtual rig"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exited with status 2"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// A wall piece of the amphora over 12 views: SpliceSets.ReassemblesPiecesScannedOnTheVirtualRig
// checks each of its four scanned pieces stays registered.

}  // namespace
}  // namespace sherd
