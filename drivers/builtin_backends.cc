// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/builtin_backends.h"

#include <mutex>

#include "drivers/sim/sim_rig.h"
#include "drivers/v4l2/v4l2_camera.h"
#if SHERD_WITH_LIBCAMERA
#include "drivers/libcamera/libcamera_camera.h"
#endif
#if SHERD_WITH_GPIO
#include "drivers/gpio/gpio_turntable.h"
#endif
#if SHERD_WITH_KMS
#include "drivers/kms/kms_projector.h"
#endif
#if SHERD_WITH_DLPC350
#include "drivers/dlpc350/dlpc350_projector.h"
#endif

namespace sherd {

const std::vector<BuiltinBackend>& BuiltinBackends() {
  static const std::vector<BuiltinBackend> all = {
      {"sim", "", true, sim::RegisterBackends, nullptr},
      {"v4l2", "", true, v4l2::RegisterBackend, v4l2::Describe},
#if SHERD_WITH_LIBCAMERA
      {"libcamera", "SHERD_WITH_LIBCAMERA", true, libcam::RegisterBackend, libcam::Describe},
#else
      {"libcamera", "SHERD_WITH_LIBCAMERA", false, nullptr, nullptr},
#endif
#if SHERD_WITH_GPIO
      {"gpio", "SHERD_WITH_GPIO", true, gpio::RegisterBackend, gpio::Describe},
#else
      {"gpio", "SHERD_WITH_GPIO", false, nullptr, nullptr},
#endif
#if SHERD_WITH_KMS
      {"kms", "SHERD_WITH_KMS", true, kms::RegisterBackend, kms::Describe},
#else
      {"kms", "SHERD_WITH_KMS", false, nullptr, nullptr},
#endif
#if SHERD_WITH_DLPC350
      {"dlpc350", "SHERD_WITH_DLPC350", true, dlpc350::RegisterBackend, dlpc350::Describe},
#else
      {"dlpc350", "SHERD_WITH_DLPC350", false, nullptr, nullptr},
#endif
  };
  return all;
}

// Explicit, on first use: static registration objects in a static library are dropped by
// the linker when nothing refers to them.
void RegisterBuiltinBackends() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const auto& b : BuiltinBackends())
      if (b.built) b.register_backends();
  });
}

std::string DescribeHardware() {
  std::string out;
  for (const auto& b : BuiltinBackends()) {
    if (b.built && b.describe) out += b.describe();
    if (!b.built) out += std::string(b.name) + ": not in this build (" + b.option + "=OFF)\n";
  }
  return out;
}

}  // namespace sherd
