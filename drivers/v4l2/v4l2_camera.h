// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Cameras through Video4Linux2 ("v4l2" backend): USB (UVC) and CSI cameras whose driver
// exposes a capture node. Memory-mapped streaming with a ring of buffers; frames come out
// grey (pixel_format.h). Faults say which device: a frame that did not come in time
// (kTimeout), a buffer the driver flagged or filled short (kCorruptFrame), the device gone
// (kDisconnected, ENODEV: an unplugged USB camera).

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/devices.h"

namespace sherd::v4l2 {

struct V4l2Params {
  std::string device = "/dev/video0";
  std::string pixel_format;  // empty: the best the camera offers (FormatPreference)
  int buffers = 4;           // the ring; more rides out longer hiccups of the reader
  // A control the configuration sets (exposure, gain) that the camera lacks is reported
  // in Warnings(); strict makes it a kNotConfigured fault instead.
  bool strict_controls = false;
  static V4l2Params FromJson(const nlohmann::json& j);
  void Check() const;
};

struct DeviceInfo {
  std::string path, driver, card, bus;
  bool capture = false;  // a video capture node that streams (not metadata or output)
  std::vector<CameraMode> modes;
  std::vector<std::string> controls;  // names of the controls it offers
};

// The capture nodes under `dir` (/dev/video*); nodes that fail to open are listed with
// the reason as their card.
std::vector<DeviceInfo> ListDevices(const std::string& dir = "/dev");
// Throws DeviceFault naming `path` if it cannot be opened or queried.
DeviceInfo Probe(const std::string& path);

std::unique_ptr<Camera> OpenCamera(const V4l2Params& params);
void RegisterBackend();
// What `sherd-scan devices` prints of this backend: the hardware it finds here.
std::string Describe();

}  // namespace sherd::v4l2
