// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/devices.h"

#include <time.h>

#include <cmath>
#include <mutex>
#include <sstream>

#include "drivers/dlpc350/dlpc350_projector.h"
#include "drivers/gpio/gpio_turntable.h"
#include "drivers/kms/kms_projector.h"
#include "drivers/libcamera/libcamera_camera.h"
#include "drivers/sim/sim_rig.h"
#include "drivers/v4l2/v4l2_camera.h"

namespace sherd {

const char* ToString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kTimeout: return "timeout";
    case FaultKind::kDisconnected: return "disconnected";
    case FaultKind::kCorruptFrame: return "corrupt frame";
    case FaultKind::kDroppedFrame: return "dropped frame";
    case FaultKind::kStall: return "stall";
    case FaultKind::kHomeNotFound: return "home not found";
    case FaultKind::kNotConfigured: return "not configured";
    case FaultKind::kIo: return "I/O error";
  }
  return "fault";
}

void CameraConfig::Check() const {
  SHERD_CHECK_INPUT(width >= 0 && height >= 0, "camera size must not be negative");
  SHERD_CHECK_INPUT(exposure_us > 0 && std::isfinite(exposure_us), "camera exposure must be positive");
  SHERD_CHECK_INPUT(gain > 0 && std::isfinite(gain), "camera gain must be positive");
  SHERD_CHECK_INPUT(fps > 0 && fps <= 1000, "camera frame rate must be in (0, 1000]");
}

namespace {

template <typename Device>
struct Registry {
  std::mutex mutex;
  std::map<std::string, BackendFactory<Device>> factories;
};

template <typename Device>
Registry<Device>& Get() {
  static Registry<Device> r;
  return r;
}

// Built-in backends are registered explicitly, on first use: static registration
// objects in a static library are dropped by the linker when nothing refers to them.
void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    sim::RegisterBackends();
    v4l2::RegisterBackend();
    libcam::RegisterBackend();
    gpio::RegisterBackend();
    kms::RegisterBackend();
    dlpc350::RegisterBackend();
  });
}

template <typename Device>
std::unique_ptr<Device> Make(const char* kind, const std::string& backend, const nlohmann::json& params,
                             BackendContext& ctx) {
  RegisterBuiltins();
  BackendFactory<Device> f;
  std::string known;
  {
    auto& r = Get<Device>();
    std::lock_guard lock(r.mutex);
    auto it = r.factories.find(backend);
    if (it != r.factories.end()) f = it->second;
    for (const auto& [name, unused] : r.factories) known += " " + name;
  }
  if (!f) throw InputError(Cat("unknown ", kind, " backend '", backend, "'; known:", known));
  return f(params, ctx);
}

template <typename Device>
std::vector<std::string> Names() {
  RegisterBuiltins();
  auto& r = Get<Device>();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> out;
  for (const auto& [name, unused] : r.factories) out.push_back(name);
  return out;
}

template <typename Device>
void Register(const std::string& name, BackendFactory<Device> f) {
  auto& r = Get<Device>();
  std::lock_guard lock(r.mutex);
  r.factories[name] = std::move(f);
}

}  // namespace

void RegisterCameraBackend(const std::string& n, BackendFactory<Camera> f) { Register<Camera>(n, std::move(f)); }
void RegisterProjectorBackend(const std::string& n, BackendFactory<Projector> f) { Register<Projector>(n, std::move(f)); }
void RegisterTurntableBackend(const std::string& n, BackendFactory<Turntable> f) { Register<Turntable>(n, std::move(f)); }

std::unique_ptr<Camera> MakeCamera(const std::string& b, const nlohmann::json& p, BackendContext& c) {
  return Make<Camera>("camera", b, p, c);
}
std::unique_ptr<Projector> MakeProjector(const std::string& b, const nlohmann::json& p, BackendContext& c) {
  return Make<Projector>("projector", b, p, c);
}
std::unique_ptr<Turntable> MakeTurntable(const std::string& b, const nlohmann::json& p, BackendContext& c) {
  return Make<Turntable>("turntable", b, p, c);
}
std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::string DescribeHardware() {
  std::ostringstream out;
  const auto cams = v4l2::ListDevices();
  out << "V4L2 cameras:" << (cams.empty() ? " none under /dev" : "") << '\n';
  for (const auto& d : cams) {
    out << "  " << d.path << ": " << d.card;
    if (!d.driver.empty()) out << " (" << d.driver << ", " << d.bus << ")";
    if (!d.capture) {
      out << ", not a streaming capture node\n";
      continue;
    }
    out << '\n';
    for (const auto& m : d.modes)
      out << "    " << m.pixel_format << ' ' << m.width << 'x' << m.height << " up to " << m.max_fps << " fps\n";
    out << "    controls:";
    for (const auto& c : d.controls) out << " [" << c << ']';
    out << '\n';
  }
  try {
    const auto lcams = libcam::ListCameras();
    out << "libcamera cameras:" << (lcams.empty() ? " none" : "") << '\n';
    for (const auto& c : lcams) {
      out << "  " << c.id << (c.model.empty() ? "" : ": " + c.model) << '\n';
      for (const auto& m : c.modes)
        out << "    " << m.pixel_format << ' ' << m.width << 'x' << m.height << " up to " << m.max_fps << " fps\n";
      out << "    controls:";
      for (const auto& n : c.controls) out << " [" << n << ']';
      out << '\n';
    }
  } catch (const DeviceFault& e) {
    out << "libcamera cameras: " << e.what() << '\n';
  }
  const auto outputs = kms::ListOutputs();
  out << "DRM outputs (kms projector):" << (outputs.empty() ? " none" : "") << '\n';
  for (const auto& o : outputs) out << "  " << o << '\n';
  const auto units = dlpc350::ListUnits();
  out << "DLPC350 units (USB 0451:6401):" << (units.empty() ? " none" : "") << '\n';
  for (const auto& u : units) out << "  " << u << '\n';
  const auto chips = gpio::ListChips();
  out << "GPIO chips:" << (chips.empty() ? " none" : "") << '\n';
  for (const auto& c : chips) {
    out << "  " << c.name << " (" << c.label << "), " << c.line_names.size() << " lines:";
    for (std::size_t i = 0; i < c.line_names.size(); ++i)
      if (!c.line_names[i].empty()) out << ' ' << i << '=' << c.line_names[i];
    out << '\n';
  }
  return out.str();
}

std::vector<std::string> CameraBackends() { return Names<Camera>(); }
std::vector<std::string> ProjectorBackends() { return Names<Projector>(); }
std::vector<std::string> TurntableBackends() { return Names<Turntable>(); }

}  // namespace sherd
