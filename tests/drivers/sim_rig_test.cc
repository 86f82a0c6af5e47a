// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/sim/sim_rig.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "drivers/devices.h"

namespace sherd {
namespace {

using nlohmann::json;

// A light scene keeps the tests quick under sanitizers.
json Params(json extra = json::object()) {
  json p = {{"object", "builtin:sphere"}};
  p.update(extra);
  return p;
}

std::vector<cv::Mat> Patterns(int n) {
  std::vector<cv::Mat> v;
  for (int k = 0; k < n; ++k) v.emplace_back(800, 1280, CV_8U, cv::Scalar(40 * k));
  return v;
}

TEST(SimRig, FactoryKnowsSimAndNamesTheOthers) {
  BackendContext ctx;
  EXPECT_NE(std::find(CameraBackends().begin(), CameraBackends().end(), "sim"), CameraBackends().end());
  try {
    MakeCamera("v4l3", {}, ctx);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("known: libcamera sim v4l2"), std::string::npos) << e.what();
  }
}

TEST(SimRig, SharesOneWorldAndRunsATriggeredSequence) {
  BackendContext ctx;
  auto cam = MakeCamera("sim", Params(), ctx);
  auto proj = MakeProjector("sim", Params(), ctx);
  auto tt = MakeTurntable("sim", Params(), ctx);
  // One world, held by the context, the three devices and this expression.
  EXPECT_EQ(sim::WorldOf(ctx, Params()).use_count(), 5);
  tt->Home(std::chrono::seconds(1));
  tt->MoveTo(0.5);
  EXPECT_NEAR(tt->Status().angle_rad, 0.5, 2 * std::numbers::pi / sim::WorldConfig().steps_per_turn);
  proj->Upload(Patterns(4));
  EXPECT_EQ(proj->PatternCount(), 4);
  cam->Configure({});
  cam->Start();
  proj->StartSequence({});
  std::vector<double> means;
  std::int64_t last_ts = -1;
  for (int k = 0; k < 4; ++k) {
    const CameraFrame f = cam->Capture(std::chrono::milliseconds(100));
    EXPECT_EQ(f.pattern_index, k);
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(k));
    EXPECT_GT(f.timestamp_ns, last_ts);
    last_ts = f.timestamp_ns;
    means.push_back(cv::mean(f.image)[0]);
  }
  for (int k = 1; k < 4; ++k) EXPECT_GT(means[k], means[k - 1]) << "brighter patterns give brighter frames";
  // After the sequence the projector is dark.
  EXPECT_EQ(cam->Capture(std::chrono::milliseconds(100)).pattern_index, -1);
}

TEST(SimRig, SameViewRendersIdentically) {
  auto capture_once = [](double angle) {
    BackendContext ctx;
    auto cam = MakeCamera("sim", Params(), ctx);
    auto proj = MakeProjector("sim", Params(), ctx);
    auto tt = MakeTurntable("sim", Params(), ctx);
    tt->Home(std::chrono::seconds(1));
    tt->MoveTo(angle);
    proj->Upload(Patterns(2));
    proj->Show(1);
    cam->Start();
    return cam->Capture(std::chrono::milliseconds(100)).image;
  };
  const cv::Mat a = capture_once(1.0), b = capture_once(1.0);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
}

TEST(SimRig, InjectedFaults) {
  {
    BackendContext ctx;
    auto cam = MakeCamera("sim", Params({{"faults", {{"camera_timeout_at_frame", 1}}}}), ctx);
    cam->Start();
    EXPECT_NO_THROW(cam->Capture(std::chrono::milliseconds(10)));
    try {
      cam->Capture(std::chrono::milliseconds(10));
      FAIL();
    } catch (const DeviceFault& f) {
      EXPECT_EQ(f.kind(), FaultKind::kTimeout);
      EXPECT_EQ(f.device(), "camera sim0");
    }
    EXPECT_NO_THROW(cam->Capture(std::chrono::milliseconds(10)));  // a timeout is transient
  }
  {
    BackendContext ctx;
    auto cam = MakeCamera("sim", Params({{"faults", {{"camera_disconnect_at_frame", 0}}}}), ctx);
    cam->Start();
    for (int i = 0; i < 2; ++i) {
      try {
        cam->Capture(std::chrono::milliseconds(10));
        FAIL();
      } catch (const DeviceFault& f) {
        EXPECT_EQ(f.kind(), FaultKind::kDisconnected);
      }
    }
  }
  {
    BackendContext ctx;
    auto cam = MakeCamera("sim", Params({{"faults", {{"corrupt_frame_at", 0}}}}), ctx);
    cam->Start();
    try {
      cam->Capture(std::chrono::milliseconds(10));
      FAIL();
    } catch (const DeviceFault& f) {
      EXPECT_EQ(f.kind(), FaultKind::kCorruptFrame);
    }
  }
  {
    BackendContext ctx;
    auto tt = MakeTurntable("sim", Params({{"faults", {{"turntable_stall_at_move", 1}}}}), ctx);
    tt->Home(std::chrono::seconds(1));
    tt->MoveTo(0.2);
    try {
      tt->MoveTo(0.4);
      FAIL();
    } catch (const DeviceFault& f) {
      EXPECT_EQ(f.kind(), FaultKind::kStall);
    }
    EXPECT_FALSE(tt->Status().homed);
    EXPECT_NEAR(tt->Status().angle_rad, 0.2, 1e-3);  // it stayed where it was
  }
  {
    BackendContext ctx;
    auto tt = MakeTurntable("sim", Params({{"faults", {{"home_not_found", true}}}}), ctx);
    try {
      tt->Home(std::chrono::seconds(5));
      FAIL();
    } catch (const DeviceFault& f) {
      EXPECT_EQ(f.kind(), FaultKind::kHomeNotFound);
    }
    EXPECT_THROW(tt->MoveTo(1.0), DeviceFault);
  }
}

TEST(SimRig, ConfigErrorsNameTheKey) {
  try {
    sim::WorldConfig::FromJson({{"camera", {{"read_noise", 2}}}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera.read_noise"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sim::WorldConfig::FromJson({{"camera", {{"bits", "eight"}}}}), InputError);
  EXPECT_THROW(sim::WorldConfig::FromJson({{"camera", {{"bits", 9}}}}), InputError);
  const auto c = sim::WorldConfig::FromJson({{"layout", {{"standoff_mm", 500}}}, {"projector", {{"gamma", 2.2}}}});
  EXPECT_EQ(c.rig.projector.gamma, 2.2);
  EXPECT_NEAR((c.rig.camera_from_turntable * Eigen::Vector3d(0, 0, 70)).norm(), 500, 1e-9);
}

TEST(SimRig, WrongPatternSizeNamesThePattern) {
  BackendContext ctx;
  auto proj = MakeProjector("sim", Params(), ctx);
  std::vector<cv::Mat> p = Patterns(3);
  p[2] = cv::Mat(100, 100, CV_8U);
  try {
    proj->Upload(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pattern 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(proj->Show(5), DeviceFault);
}

// The world is built when a camera is configured, not when the rig's devices are listed; an
// object that is not there at all is refused at once.
TEST(SimRig, TheWorldIsBuiltWhenTheCameraIsConfigured) {
  const std::filesystem::path bad = std::filesystem::temp_directory_path() / "sherd_sim_rig_not_a_mesh.ply";
  std::ofstream(bad) << "ply\nformat ascii 1.0\nelement vertex 3\n";
  BackendContext ctx;
  auto cam = MakeCamera("sim", {{"object", bad.string()}}, ctx);
  EXPECT_EQ(cam->Modes().size(), 1u);
  EXPECT_EQ(MakeProjector("sim", {}, ctx)->Info().width, 1280);
  try {
    cam->Configure({});
    FAIL() << "a mesh that cannot be read was configured";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad.filename().string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(bad);
  BackendContext other;
  EXPECT_THROW(MakeCamera("sim", {{"object", "/nonexistent/mesh.ply"}}, other), InputError);
  EXPECT_THROW(MakeCamera("sim", {{"object", "builtin:teapot"}}, other), InputError);
}

// The as-built rig turns by its own motor: a driver set to twice the microsteps turns the
// platter half as far, a reversed one the other way; the nominal design is unchanged.
TEST(SimRig, AsBuiltRigHidesItsTruthAndTurnsByItsOwnMotor) {
  const json p = Params({{"as_built_seed", 5}, {"as_built", {{"steps_factor", 2}, {"direction", -1}}}});
  BackendContext ctx;
  auto tt = MakeTurntable("sim", p, ctx);
  const auto world = sim::WorldOf(ctx, p);
  const auto& c = world->config();
  EXPECT_EQ(c.nominal.camera.fx, VirtualRigModel::Default().camera.fx);
  EXPECT_NE(c.rig.camera.fx, c.nominal.camera.fx);
  EXPECT_EQ(world->NominalCalibration().cameras[0].intrinsics.fx, c.nominal.camera.fx);
  EXPECT_EQ(world->TrueCalibration().cameras[0].intrinsics.fx, c.rig.camera.fx);
  EXPECT_EQ(world->TrueCalibration().steps_per_turn, 2 * c.steps_per_turn);
  EXPECT_EQ(world->TrueCalibration().direction, -1);
  tt->Home(std::chrono::seconds(1));
  tt->MoveTo(std::numbers::pi / 2);
  EXPECT_NEAR(world->angle(), 2 * std::numbers::pi - std::numbers::pi / 4, 1e-9);
  EXPECT_THROW(sim::WorldConfig::FromJson(Params({{"as_built", {{"steps_factor", 3}}}})), InputError);
}

// A board held before the as-built camera images where that camera's true model says: its
// pose from the detected corners is the pose it was held at.
TEST(SimRig, AHeldBoardImagesWhereTheTrueCameraPutsIt) {
  const json p = Params({{"as_built_seed", 11}});
  BackendContext ctx;
  auto cam = MakeCamera("sim", p, ctx);
  const auto world = sim::WorldOf(ctx, p);
  const BoardSpec board;
  Rigid3d camera_from_board = Rigid3d::Identity();
  camera_from_board.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, 1, 0).normalized()).toRotationMatrix();
  // Its centre 400 mm down the optical axis, clear of the platter.
  const Eigen::Vector3d centre(board.width_mm() / 2, board.height_mm() / 2, 0);
  camera_from_board.translation() = Eigen::Vector3d(0, 0, 400) - camera_from_board.linear() * centre;
  const Eigen::Vector3d origin = camera_from_board.translation();
  world->HoldBoard(board, camera_from_board);
  world->SetRoomLight(0.6);
  world->SetPatterns({cv::Mat(800, 1280, CV_8U, cv::Scalar(0))});
  world->ShowPattern(0);
  cam->Configure({});
  cam->Start();
  const cv::Mat img = cam->Capture(std::chrono::milliseconds(100)).image;
  const BoardDetection d = DetectBoard(board, img);
  ASSERT_TRUE(d.ok()) << d.problem;
  EXPECT_GT(int(d.ids.size()), board.CornerCount() * 3 / 4);
  std::vector<cv::Point3f> object;
  for (int id : d.ids) {
    const Eigen::Vector3d c = board.Corner(id);
    object.emplace_back(float(c.x()), float(c.y()), float(c.z()));
  }
  const PinholeCamera& k = world->rig().camera;
  cv::Mat K, rvec, tvec;
  cv::eigen2cv(k.K(), K);
  ASSERT_TRUE(cv::solvePnP(object, d.pixels, K, k.distortion, rvec, tvec));
  EXPECT_NEAR(tvec.at<double>(0), origin.x(), 0.05);  // mm
  EXPECT_NEAR(tvec.at<double>(1), origin.y(), 0.05);
  EXPECT_NEAR(tvec.at<double>(2), origin.z(), 0.3);
  EXPECT_NEAR(cv::norm(rvec), 0.5, 1e-3);
}

}  // namespace
}  // namespace sherd
