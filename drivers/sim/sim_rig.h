// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The virtual rig: camera, projector and turntable backends ("sim") that share one world
// (the scene on the platter, the platter's angle, the pattern on screen) and render with
// common/render.h. Faults can be injected to exercise the scan program's recovery.

#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/calib/board.h"
#include "common/sim/object_scene.h"
#include "common/sim/render.h"
#include "drivers/devices.h"

namespace sherd::sim {

// Injected faults; counts are 0-based indices of the camera frame or turntable move at
// which the fault fires (-1: never).
struct FaultPlan {
  long camera_timeout_at_frame = -1;
  long camera_disconnect_at_frame = -1;  // and every frame after it
  long corrupt_frame_at = -1;            // one frame arrives truncated
  long turntable_stall_at_move = -1;
  bool home_not_found = false;
  bool board_unseen = false;  // calibration: the board is never where the camera looks
};

struct WorldConfig {
  std::string object = "builtin:amphora";
  ObjectSceneOptions scene;
  RigLayout layout;
  // The rig as it is (what renders) and as it was designed (what the rig reports before it
  // is calibrated). They differ only with an as-built seed.
  VirtualRigModel rig = VirtualRigModel::Default();
  VirtualRigModel nominal = VirtualRigModel::Default();
  std::optional<std::uint64_t> as_built_seed;
  long steps_per_turn = 200 * 16 * 9;  // 1.8 degree motor, 1/16 microstepping, 9:1 belt
  // The motor as built: steps it truly takes per platter turn over the configured ones (2 or
  // 0.5 for a driver set one microstepping notch off), and the true sign of its turn.
  double steps_factor = 1;
  int direction = +1;
  bool dir_invert = false;  // as the gpio backend's key: positive steps drive DIR low
  // The motor as built: steps per platter turn, and the sign of the turn for positive steps.
  double TrueStepsPerTurn() const { return double(steps_per_turn) * steps_factor; }
  int TrueDirection() const { return direction * (dir_invert ? -1 : 1); }
  double speed_deg_s = 60;
  double accel_deg_s2 = 120;
  double settle_ms = 150;
  FaultPlan faults;

  void Check() const;
  // Keys as in the rig configuration (see docs/virtual-rig.md); unknown keys are errors.
  static WorldConfig FromJson(const nlohmann::json& j);
};

// The shared state of one virtual rig.
class World {
 public:
  explicit World(WorldConfig config);

  const WorldConfig& config() const { return config_; }
  const VirtualRigModel& rig() const { return config_.rig; }
  // What the rig's design says, for a scan without a calibration file; and the truth, for
  // scoring only (a session's ground_truth.calibration).
  Calibration NominalCalibration() const;
  Calibration TrueCalibration() const;
  // Built on first use (a camera's Configure() asks for it): listing the rig's devices
  // needs no world to look at, and building one takes a minute on an emulated CPU.
  const ObjectScene& scene() const;

  // Turntable side.
  void SetAngle(double angle_rad);
  double angle() const;
  Rigid3d CameraFromObject() const;

  // Projector side. Patterns are prepared (response, blur) once at upload.
  void SetPatterns(const std::vector<cv::Mat>& patterns);
  int PatternCount() const;
  void ShowPattern(int k);
  void StartSequence();
  void StopSequence();

  // Calibration: a board instead of the object, held still in front of the camera
  // (`camera_from_board`; it stays put while the platter turns) or laid face up on the
  // platter (`object_from_board`; it turns with it). The room light is ambient irradiance
  // as a fraction of the projector's white (negative: the rig's own).
  void HoldBoard(const BoardSpec& board, const Rigid3d& camera_from_board);
  void LayBoard(const BoardSpec& board, const Rigid3d& object_from_board);
  void RemoveBoard();
  void SetRoomLight(double ambient);

  // Camera side: renders what the camera sees now and advances the simulated clock.
  // `exposure_scale` multiplies the signal: the camera's exposure time and gain against
  // the reference (kReferenceExposureUs at gain 1) the sensor model was set up for.
  // `colour`: a colour camera's frame too (frame.colour), each channel the grey signal times
  // the surface's chroma, and frame.image its BT.601 luma, as a colour camera's driver gives.
  CameraFrame RenderNext(double fps, double exposure_us = kReferenceExposureUs, double exposure_scale = 1,
                         bool colour = false);
  static constexpr double kReferenceExposureUs = 16000;
  // The geometry of the current view (traced once per angle) with its truth.
  const ViewTrace& Trace();

  long frames_rendered() const { return frames_; }
  long moves() const { return moves_; }
  void CountMove() { ++moves_; }
  std::int64_t now_ns() const { return clock_ns_; }
  void Advance(std::int64_t ns) { clock_ns_ += ns; }

 private:
  const ViewTrace& TraceLocked();
  const ObjectScene& SceneLocked() const;
  Scene BoardSceneLocked() const;
  void SetBoardLocked(const BoardSpec& board, const Rigid3d& pose, bool held);

  struct Board {
    BoardSpec spec;
    std::shared_ptr<const PrintedImage> print;
    Rigid3d pose = Rigid3d::Identity();  // camera_from_board when held, else object_from_board
    bool held = true;
  };

  WorldConfig config_;
  mutable std::optional<ObjectScene> scene_;
  mutable std::mutex mutex_;
  double angle_ = 0;
  std::optional<ViewTrace> trace_;
  std::optional<Board> board_;
  double room_light_ = -1;
  double trace_angle_ = 0;
  std::vector<cv::Mat> emitted_;
  cv::Mat black_;
  int shown_ = -1;
  bool sequence_ = false;
  int sequence_next_ = 0;
  std::vector<int> repeats_;  // captures of each pattern at this angle, for noise keys
  long frames_ = 0;
  long moves_ = 0;
  std::int64_t clock_ns_ = 0;
};

// Registers the "sim" camera, projector and turntable backends. Their params are the
// WorldConfig JSON; the first one made in a BackendContext creates the world.
void RegisterBackends();

// The world behind a context (creating it from `params` if none exists yet).
std::shared_ptr<World> WorldOf(BackendContext& ctx, const nlohmann::json& params);

}  // namespace sherd::sim
