// SPDX-License-Identifier: GPL-3.0-or-later
// The full default scan: 24 views of the amphora on the virtual rig, denoised on the
// device, put into the object frame with the ground-truth poses and measured against the
// true mesh.
#include <gtest/gtest.h>

#include <cstdio>

#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "common/sl/calibration.h"
#include "device/scan.h"
#include "tests/cli_util.h"
#include "tests/device/default_session.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(ScanAccuracy, TwentyFourViewsOfTheAmphoraLieOnTheTrueSurface) {
  // The default rig: builtin:amphora, 24 views, on-device denoising.
  const fs::path dir = sherd::testing::DefaultSession();
  const json s = ReadSessionFile(dir / "session.json").ToJson();
  ASSERT_EQ(s["status"], "complete");
  ASSERT_EQ(s["views"].size(), 24u);
  const TriangleMesh mesh = ReadMesh(dir / "truth" / "object.ply");
  const MeshDistance truth(mesh);
  std::vector<Eigen::Vector3f> all;
  std::vector<double> d_all;
  for (int k = 0; k < 24; ++k) {
    const Rigid3d object_from_camera = TransformFromJson(s["ground_truth"]["views"][k]["camera_from_object"], "truth").inverse();
    const PlyData d = ReadPly(dir / s["views"][k]["file"].get<std::string>());
    std::vector<Eigen::Vector3f> pts;
    for (const auto& p : d.cloud.positions) pts.push_back((object_from_camera * p.cast<double>()).cast<float>());
    const auto dist = truth.Distances(pts);
    const auto st = SummariseErrors(dist, 0.5);
    EXPECT_GT(st.points, 50000) << "view " << k;
    EXPECT_LE(st.rms_mm, 0.06) << "view " << k;
    all.insert(all.end(), pts.begin(), pts.end());
    d_all.insert(d_all.end(), dist.begin(), dist.end());
  }
  const auto st = SummariseErrors(d_all, 0.5);
  // Coverage: the mesh's vertices with a scanned point within 1 mm. The inside of the
  // neck and the foot on the platter cannot be seen from the rig.
  const KnnIndex index(all);
  long covered = 0;
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (const auto& v : mesh.vertices) {
    index.Knn(v, 1, &idx, &d2);
    covered += !d2.empty() && d2[0] <= 1.0f;
  }
  const double coverage = double(covered) / double(mesh.vertices.size());
  std::printf("24 views: %ld points, RMS %.4f mm, mean %.4f mm, max %.3f mm, %ld (%.4f %%) beyond 0.5 mm; "
              "%.1f %% of the mesh's vertices within 1 mm of a point\n",
              st.points, st.rms_mm, st.mean_mm, st.max_mm, st.beyond, 100.0 * st.beyond / st.points, 100 * coverage);
  EXPECT_LE(st.rms_mm, 0.06);
  EXPECT_LT(double(st.beyond) / st.points, 1e-4);
  EXPECT_GT(coverage, 0.6);
  // The shared scan stays for the other cases that read it.
}

}  // namespace
}  // namespace sherd
