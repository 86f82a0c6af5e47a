// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/devices.h"

#include <time.h>

#include <cmath>
#include <mutex>
#include <sstream>

#include "drivers/builtin_backends.h"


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
  std::map<std::string, BackendSchema> schemas;
};

template <typename Device>
Registry<Device>& Get() {
  static Registry<Device> r;
  return r;
}

template <typename Device>
std::unique_ptr<Device> Make(const char* kind, const std::string& backend, const nlohmann::json& params,
                             BackendContext& ctx) {
  RegisterBuiltinBackends();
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
  RegisterBuiltinBackends();
  auto& r = Get<Device>();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> out;
  for (const auto& [name, unused] : r.factories) out.push_back(name);
  return out;
}

template <typename Device>
void Register(const std::string& name, BackendFactory<Device> f, BackendSchema schema) {
  auto& r = Get<Device>();
  std::lock_guard lock(r.mutex);
  r.factories[name] = std::move(f);
  r.schemas[name] = std::move(schema);
}

template <typename Device>
std::map<std::string, BackendSchema> Schemas() {
  RegisterBuiltinBackends();
  auto& r = Get<Device>();
  std::lock_guard lock(r.mutex);
  return r.schemas;
}

}  // namespace

void RegisterCameraBackend(const std::string& n, BackendFactory<Camera> f, BackendSchema s) {
  Register<Camera>(n, std::move(f), std::move(s));
}
void RegisterProjectorBackend(const std::string& n, BackendFactory<Projector> f, BackendSchema s) {
  Register<Projector>(n, std::move(f), std::move(s));
}
void RegisterTurntableBackend(const std::string& n, BackendFactory<Turntable> f, BackendSchema s) {
  Register<Turntable>(n, std::move(f), std::move(s));
}
std::map<std::string, BackendSchema> CameraSchemas() { return Schemas<Camera>(); }
std::map<std::string, BackendSchema> ProjectorSchemas() { return Schemas<Projector>(); }
std::map<std::string, BackendSchema> TurntableSchemas() { return Schemas<Turntable>(); }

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

std::vector<std::string> CameraBackends() { return Names<Camera>(); }
std::vector<std::string> ProjectorBackends() { return Names<Projector>(); }
std::vector<std::string> TurntableBackends() { return Names<Turntable>(); }

}  // namespace sherd
