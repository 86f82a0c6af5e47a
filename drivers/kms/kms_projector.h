// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A projector that is a display ("kms" backend): an HDMI projector on the board's DRM/KMS
// output, driven without a display server. The pattern sequence is uploaded once as dumb
// buffers (one framebuffer per pattern); Show(k) page-flips to pattern k and returns once
// the flip completed at a vblank, with the kernel's timestamp of that vblank in ShownAtNs():
// a camera frame that started exposing after it sees pattern k. There is no trigger line,
// so the capture steps pattern by pattern (device/pattern_capture.h).

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "drivers/devices.h"

namespace sherd::kms {

struct KmsParams {
  std::string card;       // "/dev/dri/card0"; empty: the first card with a connected output
  std::string connector;  // "HDMI-A-1", "Virtual-1"; empty: the first connected
  int width = 0, height = 0;  // the mode; 0: the output's preferred one
  static KmsParams FromJson(const nlohmann::json& j);
};

class KmsProjector : public Projector {
 public:
  // What the CRTC scans out now, read back through the kernel (its red channel, CV_8U):
  // the check that a pattern really is on the output.
  virtual cv::Mat Scanout() const = 0;
  virtual std::string Connector() const = 0;
};

std::unique_ptr<KmsProjector> OpenProjector(const KmsParams& params);
void RegisterBackend();
// What `sherd-scan devices` prints of this backend: the hardware it finds here.
std::string Describe();

// Connected outputs of every card, for `sherd-scan devices`: "card0 Virtual-1 1024x768@75".
std::vector<std::string> ListOutputs();

}  // namespace sherd::kms
