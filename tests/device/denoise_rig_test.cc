// SPDX-License-Identifier: GPL-3.0-or-later
// Outlier removal on what the rig really produces: one virtual-rig view of the amphora,
// scanned without on-device denoising, plus injected scattered outliers and small
// outlier clusters. Ground truth: a point is an outlier when it lies farther than
// kArtefactMm from the true mesh (the rig's own artefacts) or was injected. Precision
// and recall of each method are printed for each kind of outlier.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "common/base/file_util.h"
#include "common/filters/denoise_pipeline.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "common/sl/calibration.h"
#include "device/scan.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kArtefactMm = 0.25;  // ~12 sigma of the rig's depth noise
enum Kind : std::uint8_t { kInlier = 0, kArtefact = 1, kScattered = 2, kCluster = 3 };

struct RigCloud {
  PointCloud cloud;  // object frame
  std::vector<std::uint8_t> kind;
  long count[4] = {0, 0, 0, 0};
};

const RigCloud& Scanned() {
  static const RigCloud rc = [] {
    const fs::path dir = sherd::testing::ScratchDir("sherd_denoise_rig_test");
    fs::remove_all(dir);
    ScanOptions o;
    o.rig.views = 1;
    o.rig.start_deg = 30;
    // The raw view, its artefacts left in: no on-device denoising, no depth-discontinuity
    // cut, and 2 x 2 rays per pixel so silhouettes give mixed pixels.
    o.rig.denoise.clear();
    o.processing.triangulate.jump_floor_mm = 1e6;
    o.rig.sim["camera"] = {{"supersampling", 2}};
    o.out = dir;
    const json s = Scan(o).ToJson();
    const Rigid3d object_from_camera = TransformFromJson(s["ground_truth"]["views"][0]["camera_from_object"], "truth").inverse();
    const TriangleMesh mesh = ReadMesh(dir / "truth" / "object.ply");
    PointCloud view = ReadPly(dir / "views" / "000.ply").cloud;
    fs::remove_all(dir);
    RigCloud r;
    for (const auto& p : view.positions) r.cloud.positions.push_back((object_from_camera * p.cast<double>()).cast<float>());
    const MeshDistance truth(mesh);
    for (double d : truth.Distances(r.cloud.positions)) r.kind.push_back(d > kArtefactMm ? kArtefact : kInlier);
    // Injected: scattered points in the view's box (grown by 5 mm) at least 1 mm off the
    // surface, 0.5 % of the view; and 25 clusters of 20 points, 3 to 10 mm off the
    // surface along its normal, 0.15 mm spread.
    std::mt19937 rng(11);
    const BoundingBox box = r.cloud.Bounds();
    std::uniform_real_distribution<float> ux(box.min.x() - 5, box.max.x() + 5), uy(box.min.y() - 5, box.max.y() + 5),
        uz(box.min.z() - 5, box.max.z() + 5), off(3, 10);
    const long scattered = long(r.cloud.size() / 200);
    for (long i = 0; i < scattered;) {
      const Eigen::Vector3f p(ux(rng), uy(rng), uz(rng));
      if (truth.Distance(p.cast<double>(), 1.0) <= 1.0) continue;
      r.cloud.positions.push_back(p);
      r.kind.push_back(kScattered);
      ++i;
    }
    std::uniform_int_distribution<std::size_t> pick(0, view.size() - 1);
    std::normal_distribution<float> spread(0, 0.15f);
    for (int c = 0; c < 25; ++c) {
      const std::size_t i = pick(rng);
      const Eigen::Vector3f n = object_from_camera.linear().cast<float>() * view.normals[i];
      const Eigen::Vector3f centre = r.cloud.positions[i] - off(rng) * n;  // normals face the camera
      for (int k = 0; k < 20; ++k) {
        r.cloud.positions.push_back(centre + Eigen::Vector3f(spread(rng), spread(rng), spread(rng)));
        r.kind.push_back(kCluster);
      }
    }
    for (auto k : r.kind) ++r.count[k];
    return r;
  }();
  return rc;
}

struct Score {
  double precision = 0, recall[4] = {0, 0, 0, 0}, recall_all = 0, f1 = 0;
  long removed = 0;
};

Score Evaluate(const char* name, const std::vector<std::uint8_t>& keep) {
  const RigCloud& r = Scanned();
  long removed[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < keep.size(); ++i) removed[r.kind[i]] += !keep[i];
  Score s;
  const long tp = removed[1] + removed[2] + removed[3], outliers = r.count[1] + r.count[2] + r.count[3];
  s.removed = tp + removed[0];
  s.precision = s.removed ? double(tp) / s.removed : 1.0;
  for (int k = 1; k < 4; ++k) s.recall[k] = r.count[k] ? double(removed[k]) / r.count[k] : 1.0;
  s.recall_all = outliers ? double(tp) / outliers : 1.0;
  s.f1 = s.precision + s.recall_all > 0 ? 2 * s.precision * s.recall_all / (s.precision + s.recall_all) : 0;
  std::printf("%-26s removed %6ld  precision %.3f  recall: artefacts %.3f scattered %.3f clusters %.3f all %.3f  F1 %.3f\n",
              name, s.removed, s.precision, s.recall[1], s.recall[2], s.recall[3], s.recall_all, s.f1);
  return s;
}

DenoiseStep Step(DenoiseStep::Method m) {
  DenoiseStep s;
  s.method = m;
  return s;
}

TEST(DenoiseOnTheRig, TheViewHasEachKindOfOutlier) {
  const RigCloud& r = Scanned();
  std::printf("view: %ld inliers, %ld artefacts (> %.2f mm off the true surface), %ld scattered, %ld in clusters\n",
              r.count[0], r.count[1], kArtefactMm, r.count[2], r.count[3]);
  EXPECT_GT(r.count[0], 100000);
  EXPECT_LT(r.count[1], r.count[0] / 100) << "the rig's artefacts are a small fraction";
  EXPECT_EQ(r.count[3], 25 * 20);
}

TEST(DenoiseOnTheRig, StatisticalRemovesScatteredOutliers) {
  const Score s = Evaluate("statistical k16 2.0", DenoiseKeep(Scanned().cloud, {Step(DenoiseStep::Method::kStatistical)}));
  EXPECT_GT(s.recall[kScattered], 0.97);
  EXPECT_GT(s.precision, 0.2);
}

TEST(DenoiseOnTheRig, RadiusRemovesScatteredOutliers) {
  const Score s = Evaluate("radius 1 mm / 6", DenoiseKeep(Scanned().cloud, {Step(DenoiseStep::Method::kRadius)}));
  EXPECT_GT(s.recall[kScattered], 0.97);
  EXPECT_GT(s.precision, 0.5);
}

TEST(DenoiseOnTheRig, ComponentsRemoveClusters) {
  const Score s =
      Evaluate("components 1.5 mm / 50", DenoiseKeep(Scanned().cloud, {Step(DenoiseStep::Method::kComponents)}));
  EXPECT_GT(s.recall[kCluster], 0.99);
  EXPECT_GT(s.recall[kScattered], 0.97);
  EXPECT_GT(s.precision, 0.95);
}

TEST(DenoiseOnTheRig, KMeansSmallerKrRemovesMore) {
  long last = -1;
  for (double kr : {3.0, 2.5, 2.0, 1.5}) {
    DenoiseStep k = Step(DenoiseStep::Method::kKMeans);
    k.kmeans.k_r = kr;
    const Score s = Evaluate(Cat("kmeans K_r ", kr).c_str(), DenoiseKeep(Scanned().cloud, {k}));
    EXPECT_GT(s.removed, last) << "K_r " << kr;
    last = s.removed;
    if (kr == 2.0) {
      EXPECT_GT(s.recall[kScattered], 0.5);
    }
  }
}

// What the rig does by default after each view.
TEST(DenoiseOnTheRig, TheDefaultPipelineRemovesAlmostAllAndLittleElse) {
  const Score s = Evaluate("default (rig configuration)", DenoiseKeep(Scanned().cloud, DefaultRigConfig().denoise));
  EXPECT_GT(s.recall[kCluster], 0.99);
  EXPECT_GT(s.recall[kScattered], 0.97);
  EXPECT_GT(s.precision, 0.97);
  EXPECT_GT(s.f1, 0.97);
}

}  // namespace
}  // namespace sherd
