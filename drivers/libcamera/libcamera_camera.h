// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Cameras through libcamera ("libcamera" backend; Debian 12's 0.0.3): CSI sensors on ARM
// boards behind an ISP pipeline (Raspberry Pi, Rockchip ISP1, i.MX), which have no plain
// V4L2 capture node to stream from. One stream, a ring of requests that are queued again
// as soon as their frame is copied out; frames come out grey (v4l2/pixel_format.h). Faults
// say which camera: no frame in time (kTimeout), a buffer the pipeline flagged or filled
// short (kCorruptFrame), a gap in sequence numbers (kDroppedFrame, counted in Warnings),
// the camera gone (kDisconnected).

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/devices.h"

namespace sherd::libcam {

struct LibcameraParams {
  std::string id;            // libcamera's camera id; empty: the first camera found
  std::string pixel_format;  // libcamera's spelling ("R8", "YUYV", "BGR888"); empty: the best offered
  int buffers = 4;           // requests in flight
  // A control the configuration sets (exposure, gain, frame rate) that the camera lacks is
  // reported in Warnings(); strict makes it a kNotConfigured fault instead.
  bool strict_controls = false;
  static LibcameraParams FromJson(const nlohmann::json& j);
  void Check() const;
};

struct CameraInfo {
  std::string id, model;
  std::vector<CameraMode> modes;      // pixel_format in V4L2 fourcc spelling, as CameraMode says
  std::vector<std::string> controls;  // names of the controls it offers
};

// The cameras libcamera finds on this machine (empty when there are none).
std::vector<CameraInfo> ListCameras();

std::unique_ptr<Camera> OpenCamera(const LibcameraParams& params);
void RegisterBackend();
// What `sherd-scan devices` prints of this backend: the hardware it finds here.
std::string Describe();

}  // namespace sherd::libcam
