// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/calib/opencv_import.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "common/base/error.h"
#include "common/sim/render.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;

// A stereo calibration as a tool writes it: its own key names, R and T of
// cv::stereoCalibrate (projector_from_camera), T in metres.
fs::path WriteStereo(const std::string& name, const Calibration& truth) {
  const fs::path p = fs::temp_directory_path() / name;
  cv::FileStorage fs(p.string(), cv::FileStorage::WRITE);
  cv::Mat K1, K2, R, T;
  cv::eigen2cv(truth.cameras[0].intrinsics.K(), K1);
  cv::eigen2cv(truth.projector.K(), K2);
  const Rigid3d pfc = truth.cameras[0].camera_from_projector.inverse();
  cv::eigen2cv(Eigen::Matrix3d(pfc.linear()), R);
  cv::eigen2cv(Eigen::Vector3d(pfc.translation() / 1000), T);
  fs << "cam_K" << K1 << "cam_kc" << cv::Mat(truth.cameras[0].intrinsics.distortion) << "proj_K" << K2
     << "proj_kc" << cv::Mat(truth.projector.distortion) << "R" << R << "T" << T;
  return p;
}

Calibration Truth() {
  Calibration t = VirtualRigModel::Default().TrueCalibration();
  t.cameras[0].intrinsics.distortion = {0.1, -0.02, 0.001, 0.0005, 0};
  t.projector.distortion = {0.05, 0.01, 0, 0, 0};
  return t;
}

OpenCvImport Keys() {
  OpenCvImport k;
  k.camera_matrix = "cam_K";
  k.camera_distortion = "cam_kc";
  k.projector_matrix = "proj_K";
  k.projector_distortion = "proj_kc";
  k.rotation = "R";
  k.translation = "T";
  k.millimetres_per_unit = 1000;
  k.camera_width = 1280;
  k.camera_height = 1024;
  k.projector_width = 1280;
  k.projector_height = 800;
  return k;
}

TEST(OpenCvImport, AStereoCalibrationWithItsKeysAndDirectionStated) {
  const Calibration truth = Truth();
  const fs::path file = WriteStereo("sherd_import_stereo.yml", truth);
  const Calibration got = ImportOpenCv(file, Keys(), VirtualRigModel::Default().TrueCalibration());
  EXPECT_NEAR(got.cameras[0].intrinsics.fx, truth.cameras[0].intrinsics.fx, 1e-9);
  EXPECT_EQ(got.cameras[0].intrinsics.distortion, truth.cameras[0].intrinsics.distortion);
  EXPECT_NEAR(got.projector.cy, truth.projector.cy, 1e-9);
  const Rigid3d d = got.cameras[0].camera_from_projector.inverse() * truth.cameras[0].camera_from_projector;
  EXPECT_LT(d.translation().norm(), 1e-9);
  EXPECT_LT(RotationAngle(d), 1e-6);  // acos near 1 resolves ~1e-8
  // Stated the other way round, the pose comes out inverted: the direction is the user's word.
  OpenCvImport flipped = Keys();
  flipped.rt = "camera_from_projector";
  const Calibration wrong = ImportOpenCv(file, flipped, VirtualRigModel::Default().TrueCalibration());
  EXPECT_GT((wrong.cameras[0].camera_from_projector.translation() -
             truth.cameras[0].camera_from_projector.translation()).norm(), 10);
  fs::remove(file);
}

TEST(OpenCvImport, AMissingKeyOrSizeIsNamed) {
  const fs::path file = WriteStereo("sherd_import_missing.yml", Truth());
  OpenCvImport k = Keys();
  k.rotation = "R_cam_proj";
  try {
    ImportOpenCv(file, k, VirtualRigModel::Default().TrueCalibration());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no matrix 'R_cam_proj'"), std::string::npos) << e.what();
  }
  k = Keys();
  k.camera_width = 0;
  try {
    ImportOpenCv(file, k, VirtualRigModel::Default().TrueCalibration());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("image size of 'cam_K'"), std::string::npos) << e.what();
  }
  fs::remove(file);
}

}  // namespace
}  // namespace sherd
