// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/pattern_capture.h"

#include "common/base/error.h"

namespace sherd {
namespace {

std::vector<CameraFrame> Triggered(Camera& camera, Projector& projector, int count, const PatternCaptureOptions& o) {
  projector.StartSequence(o.timing);
  std::vector<CameraFrame> frames;
  for (int k = 0; k < count; ++k) {
    CameraFrame f = camera.Capture(o.frame_timeout);
    const bool known = f.pattern_index >= 0;
    if ((known && f.pattern_index != k) || (!known && k > 0 && f.sequence != frames.back().sequence + 1))
      throw DeviceFault("camera " + camera.Id(), FaultKind::kDroppedFrame,
                        known ? Cat("frame ", f.sequence, " shows pattern ", f.pattern_index, ", expected ", k)
                              : Cat("frame ", f.sequence, " follows ", frames.back().sequence, ": pattern ", k, " lost"));
    frames.push_back(std::move(f));
    if (o.progress) o.progress(k + 1, count);
  }
  return frames;
}

std::vector<CameraFrame> Stepped(Camera& camera, Projector& projector, int count, const PatternCaptureOptions& o) {
  std::vector<CameraFrame> frames;
  for (int k = 0; k < count; ++k) {
    projector.Show(k);
    std::int64_t shown = projector.ShownAtNs();
    if (shown < 0) shown = MonotonicNs();  // no stamp: frames from now on
    for (int stale = 0;; ++stale) {
      CameraFrame f = camera.Capture(o.frame_timeout);
      if (f.timestamp_ns >= shown) {
        f.pattern_index = k;
        frames.push_back(std::move(f));
        break;
      }
      if (stale >= o.max_stale_frames)
        throw DeviceFault("camera " + camera.Id(), FaultKind::kDroppedFrame,
                          Cat("pattern ", k, ": no frame exposed after it reached the screen in ", stale + 1,
                              " frames (camera and projector clocks differ?)"));
    }
    if (o.progress) o.progress(k + 1, count);
  }
  return frames;
}

}  // namespace

std::vector<CameraFrame> CapturePatterns(Camera& camera, Projector& projector, int count, const PatternCaptureOptions& o) {
  return projector.Info().hardware_trigger ? Triggered(camera, projector, count, o) : Stepped(camera, projector, count, o);
}

}  // namespace sherd
