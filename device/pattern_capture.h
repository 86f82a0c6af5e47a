// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One camera frame per pattern of the projector's uploaded sequence: the step every capture
// and scan goes through, whatever the hardware.
//
// A projector with a camera trigger (the virtual rig, a DLPC350) runs the sequence by itself,
// pattern k during frame k; frames that name their pattern are checked against it, and a gap
// in the camera's sequence numbers is a dropped frame. A display without a trigger (KMS) is
// stepped: Show(k) returns once pattern k is on screen, stamped by the kernel's vblank, and
// the first frame whose exposure started after that stamp is pattern k's.

#include <chrono>
#include <functional>
#include <vector>

#include "drivers/devices.h"

namespace sherd {

struct PatternCaptureOptions {
  SequenceTiming timing;
  std::chrono::milliseconds frame_timeout{1000};
  int max_stale_frames = 8;  // frames exposed before the pattern was up, skipped before giving up
  std::function<void(int done, int total)> progress;
};

// Throws DeviceFault (kDroppedFrame, kTimeout, ...) naming the pattern.
std::vector<CameraFrame> CapturePatterns(Camera& camera, Projector& projector, int count, const PatternCaptureOptions& o);

}  // namespace sherd
