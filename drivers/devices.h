// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The rig's hardware behind three small interfaces, each made by a named factory
// ("sim", and later "v4l2", "libcamera", "kms", "dlpc350", "gpio"). Blocking calls take
// a timeout; failures throw DeviceFault, which names the device and the kind of fault so
// the scan program can decide to retry, stop cleanly, or resume later.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/base/error.h"

namespace sherd {

enum class FaultKind {
  kTimeout,       // no frame / no motion completion in time
  kDisconnected,  // the device went away (ENODEV, unplugged)
  kCorruptFrame,  // a frame arrived damaged or incomplete
  kDroppedFrame,  // a gap in the frame sequence numbers
  kStall,         // the turntable did not reach its target
  kHomeNotFound,  // homing ended without seeing the home switch
  kNotConfigured, // called out of order (e.g. Capture before Start)
  kIo,            // any other I/O error
};
const char* ToString(FaultKind kind);

class DeviceFault : public DeviceError {
 public:
  DeviceFault(std::string device, FaultKind kind, const std::string& what)
      : DeviceError(std::move(device), Cat(ToString(kind), ": ", what)), kind_(kind) {}
  FaultKind kind() const { return kind_; }

 private:
  FaultKind kind_;
};

// ---- cameras --------------------------------------------------------------------------

struct CameraMode {
  int width = 0, height = 0;
  std::string pixel_format;  // V4L2 fourcc spelling: "GREY", "Y16 ", "YUYV", "MJPG"
  double max_fps = 0;
};

struct CameraConfig {
  int width = 0, height = 0;  // 0: the sensor's native size
  double exposure_us = 16000;
  double gain = 1.0;
  double fps = 60;
  // Keep each frame's colour too, where the camera's format carries it (YUYV, UYVY, RGB3,
  // BGR3, MJPG): the points' hue. Costs a conversion per frame.
  bool colour = false;
  void Check() const;
};

struct CameraFrame {
  cv::Mat image;                 // CV_8U, or CV_16U for deeper sensors
  cv::Mat colour;                // BGR, when CameraConfig::colour asked and the format has it; else empty
  std::int64_t timestamp_ns = 0; // start of exposure, on the device's clock
  double exposure_us = 0;
  std::uint64_t sequence = 0;    // the driver's frame counter: gaps are dropped frames
  int pattern_index = -1;        // the pattern on screen during exposure, when known
};

class Camera {
 public:
  virtual ~Camera() = default;
  virtual std::string Id() const = 0;
  virtual std::vector<CameraMode> Modes() const = 0;
  virtual void Configure(const CameraConfig& config) = 0;
  virtual void Start() = 0;
  virtual void Stop() = 0;
  // The next frame. Throws DeviceFault (kTimeout, kDisconnected, kCorruptFrame, ...).
  virtual CameraFrame Capture(std::chrono::milliseconds timeout) = 0;
  // What Configure could not do as asked (a control the camera lacks, a rate it rounded),
  // and frames lost while streaming, for the session record; empty when all went as asked.
  virtual std::vector<std::string> Warnings() const { return {}; }
};

// ---- projectors -----------------------------------------------------------------------

struct ProjectorInfo {
  int width = 0, height = 0;
  double max_rate_hz = 0;        // fastest pattern rate
  bool hardware_trigger = false; // can trigger the camera per pattern
};

struct SequenceTiming {
  double exposure_us = 16000;  // how long each pattern is shown
  double period_us = 16667;    // pattern to pattern
  bool trigger_camera = true;
};

class Projector {
 public:
  virtual ~Projector() = default;
  virtual std::string Id() const = 0;
  virtual ProjectorInfo Info() const = 0;
  // Stores the pattern sequence on the device (one upload per scan, not per view).
  virtual void Upload(const std::vector<cv::Mat>& patterns) = 0;
  virtual int PatternCount() const = 0;
  // Shows pattern k until told otherwise; returns once it is on screen. -1 shows black.
  virtual void Show(int k) = 0;
  // When the last Show reached the screen (CLOCK_MONOTONIC ns, as camera timestamps), or
  // -1 when the device cannot say: a frame exposed after it sees that pattern.
  virtual std::int64_t ShownAtNs() const { return -1; }
  // Runs the uploaded sequence once, pattern k during camera frame k when triggering.
  virtual void StartSequence(const SequenceTiming& timing) = 0;
  virtual void Stop() = 0;
};

// ---- turntables -----------------------------------------------------------------------

struct TurntableStatus {
  double angle_rad = 0;  // platter angle, [0, 2 pi)
  bool homed = false;
  bool moving = false;
  std::int64_t steps = 0;  // motor position since homing
};

class Turntable {
 public:
  virtual ~Turntable() = default;
  virtual std::string Id() const = 0;
  // Finds the home switch; throws DeviceFault(kHomeNotFound) after `timeout`.
  virtual void Home(std::chrono::milliseconds timeout) = 0;
  // Moves to the absolute platter angle by the shorter way, waits until settled.
  // Throws DeviceFault(kStall) if the platter did not get there.
  virtual void MoveTo(double angle_rad) = 0;
  virtual TurntableStatus Status() const = 0;
  virtual void Release() = 0;  // motor off (platter free to turn by hand)
};

// ---- the named factory ----------------------------------------------------------------

// State shared by the backends of one rig (the virtual rig's single world; a USB context).
class BackendContext {
 public:
  template <typename T>
  std::shared_ptr<T> Shared(const std::string& key, const std::function<std::shared_ptr<T>()>& make) {
    auto& slot = shared_[key];
    if (!slot) slot = make();
    return std::static_pointer_cast<T>(slot);
  }

 private:
  std::map<std::string, std::shared_ptr<void>> shared_;
};

// A real backend's own block of the parameters ("camera", "projector", "turntable"), or
// the whole of them when they are that block already.
inline const nlohmann::json& BackendSection(const nlohmann::json& params, const char* device) {
  return params.contains(device) ? params[device] : params;
}

template <typename Device>
using BackendFactory = std::function<std::unique_ptr<Device>(const nlohmann::json& params, BackendContext& ctx)>;

// The keys a backend reads from its own rig-file section ([camera], [projector],
// [turntable]) beyond those every backend of its kind shares (the camera's rate, exposure
// and size; the turntable's gearing, speeds and timeouts). The rig file checks each key's
// type, naming its line, and `check` (when set) the whole section as the backend will get
// it, so a mistake is found when the file is read, not when the scan opens the device.
struct BackendKey {
  enum class Type { kInteger, kNumber, kBool, kString, kIntegerList };
  std::string name;
  Type type;
};
struct BackendSchema {
  std::vector<BackendKey> keys;
  std::function<void(const nlohmann::json& section)> check;  // throws InputError
};

void RegisterCameraBackend(const std::string& name, BackendFactory<Camera> factory, BackendSchema schema = {});
void RegisterProjectorBackend(const std::string& name, BackendFactory<Projector> factory, BackendSchema schema = {});
void RegisterTurntableBackend(const std::string& name, BackendFactory<Turntable> factory, BackendSchema schema = {});
// Each built backend's schema, by name.
std::map<std::string, BackendSchema> CameraSchemas();
std::map<std::string, BackendSchema> ProjectorSchemas();
std::map<std::string, BackendSchema> TurntableSchemas();

// Throws InputError naming the known backends if `backend` is unknown.
std::unique_ptr<Camera> MakeCamera(const std::string& backend, const nlohmann::json& params, BackendContext& ctx);
std::unique_ptr<Projector> MakeProjector(const std::string& backend, const nlohmann::json& params, BackendContext& ctx);
std::unique_ptr<Turntable> MakeTurntable(const std::string& backend, const nlohmann::json& params, BackendContext& ctx);
// CLOCK_MONOTONIC in ns: the clock camera timestamps, vblank stamps and step times share.
std::int64_t MonotonicNs();

std::vector<std::string> CameraBackends();
std::vector<std::string> ProjectorBackends();
std::vector<std::string> TurntableBackends();

}  // namespace sherd
