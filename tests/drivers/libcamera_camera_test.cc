// SPDX-License-Identifier: GPL-3.0-or-later
// The libcamera camera against the kernel's vimc driver (a virtual camera pipeline behind a
// media controller: sensor, debayer, scaler, capture nodes), which libcamera's own vimc
// pipeline handler drives as it drives an ISP on an ARM board. Runs inside the test kernel
// (tests/kernel/run.sh); skips, with the reason, elsewhere.
#include "drivers/builtin_backends.h"
#include "drivers/libcamera/libcamera_camera.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>

#include "tests/drivers/fault_util.h"

namespace sherd::libcam {
namespace {

std::string VimcId() {
  for (const CameraInfo& c : ListCameras())
    if (c.id.find("vimc") != std::string::npos) return c.id;
  return "";
}

#define REQUIRE_VIMC(id)           \
  const std::string id = VimcId(); \
  if (id.empty()) GTEST_SKIP() << "no vimc camera through libcamera (modprobe vimc; runs in tests/kernel/run.sh)"

CameraConfig Vga() {
  CameraConfig c;
  c.width = 640;
  c.height = 480;
  c.fps = 30;
  c.exposure_us = 10000;
  return c;
}

using sherd::testing::KindOf;

std::string Joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// The size frames come in: as asked, unless the pipeline adjusted it and said so (vimc
// rounds widths to what its scaler makes: 640 becomes 636).
cv::Size ConfiguredSize(const Camera& cam, int width, int height) {
  const std::string asked = "size: asked for " + std::to_string(width) + "x" + std::to_string(height) + ", got ";
  for (const std::string& w : cam.Warnings())
    if (w.rfind(asked, 0) == 0) {
      int got_w = 0, got_h = 0;
      if (std::sscanf(w.c_str() + asked.size(), "%dx%d", &got_w, &got_h) == 2) return {got_w, got_h};
    }
  return {width, height};
}

bool Has(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

TEST(LibcameraCamera, ListsVimcWithItsFormatsAndControls) {
  REQUIRE_VIMC(id);
  for (const CameraInfo& c : ListCameras()) {
    if (c.id != id) continue;
    std::string modes;
    for (const auto& m : c.modes)
      modes += m.pixel_format + " " + std::to_string(m.width) + "x" + std::to_string(m.height) + "\n";
    std::printf("%s (%s)\n%scontrols: %s", c.id.c_str(), c.model.c_str(), modes.c_str(), Joined(c.controls).c_str());
    ASSERT_FALSE(c.modes.empty());
    // vimc's capture node gives 24-bit RGB, which comes out as its luma.
    EXPECT_NE(modes.find("RGB3 "), std::string::npos) << modes;
  }
  const std::string text = DescribeHardware();
  EXPECT_NE(text.find("libcamera cameras:\n  " + id), std::string::npos) << text;
}

TEST(LibcameraCamera, StreamsNumberedTimedGreyFrames) {
  REQUIRE_VIMC(id);
  LibcameraParams p;
  p.id = id;
  auto cam = OpenCamera(p);
  EXPECT_NE(cam->Id().find(id), std::string::npos);
  EXPECT_EQ(KindOf([&] { cam->Capture(std::chrono::milliseconds(100)); }), FaultKind::kNotConfigured);
  cam->Configure(Vga());
  // What the pipeline cannot set is said, not silently ignored.
  const std::string w = Joined(cam->Warnings());
  std::vector<std::string> controls;
  for (const CameraInfo& c : ListCameras())
    if (c.id == id) controls = c.controls;
  EXPECT_EQ(w.find("no exposure control (ExposureTime)") == std::string::npos, Has(controls, "ExposureTime")) << w;
  EXPECT_EQ(w.find("frame rate cannot be set") == std::string::npos, Has(controls, "FrameDurationLimits")) << w;
  const cv::Size size = ConfiguredSize(*cam, 640, 480);
  EXPECT_NEAR(size.width, 640, 16);
  EXPECT_EQ(size.height, 480);
  cam->Start();
  std::vector<CameraFrame> frames;
  const std::int64_t before = MonotonicNs();
  for (int i = 0; i < 8; ++i) frames.push_back(cam->Capture(std::chrono::milliseconds(5000)));
  const std::int64_t after = MonotonicNs();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const CameraFrame& f = frames[i];
    ASSERT_EQ(f.image.type(), CV_8U);
    ASSERT_EQ(f.image.size(), size);
    // Stamped on the clock the projector's and turntable's times use.
    EXPECT_GT(f.timestamp_ns, before - 2000000000LL) << i;
    EXPECT_LT(f.timestamp_ns, after) << i;
    if (i == 0) continue;
    EXPECT_GT(f.sequence, frames[i - 1].sequence);
    EXPECT_GT(f.timestamp_ns, frames[i - 1].timestamp_ns);
  }
  const long long skipped = (long long)(frames.back().sequence - frames[0].sequence) - (long long)(frames.size() - 1);
  const std::string later = Joined(cam->Warnings());
  if (skipped > 0)
    EXPECT_NE(later.find(std::to_string(skipped) + " frames lost while streaming"), std::string::npos) << later;
  else
    EXPECT_EQ(later.find("frames lost"), std::string::npos) << later;
  cv::Scalar mean, sd;
  cv::meanStdDev(frames.back().image, mean, sd);
  std::printf("frame %llu: mean %.1f, sd %.1f; warnings:\n%s", (unsigned long long)frames.back().sequence, mean[0],
              sd[0], later.c_str());
  EXPECT_GT(sd[0], 10) << "vimc's test pattern should not come out flat";

  // Stopped, it can be configured and started again, and streams on.
  cam->Stop();
  EXPECT_EQ(KindOf([&] { cam->Capture(std::chrono::milliseconds(100)); }), FaultKind::kNotConfigured);
  CameraConfig small = Vga();
  small.width = 320, small.height = 240;
  cam->Configure(small);
  cam->Start();
  EXPECT_EQ(cam->Capture(std::chrono::milliseconds(5000)).image.size(), ConfiguredSize(*cam, 320, 240));
  cam->Stop();
}

TEST(LibcameraCamera, MissingControlsUnknownCamerasAndFormatsAreNamed) {
  REQUIRE_VIMC(id);
  std::vector<std::string> controls;
  for (const CameraInfo& c : ListCameras())
    if (c.id == id) controls = c.controls;
  LibcameraParams strict;
  strict.id = id;
  strict.strict_controls = true;
  {
    auto cam = OpenCamera(strict);
    if (Has(controls, "ExposureTime")) {
      EXPECT_NO_THROW(cam->Configure(Vga()));
    } else {
      try {
        cam->Configure(Vga());
        ADD_FAILURE() << "strict: no fault for the missing exposure control";
      } catch (const DeviceFault& e) {
        EXPECT_EQ(e.kind(), FaultKind::kNotConfigured);
        EXPECT_NE(std::string(e.what()).find("ExposureTime"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(id), std::string::npos) << e.what();
      }
    }
  }
  // One program holds a camera at a time: a second open says it is busy.
  LibcameraParams p;
  p.id = id;
  auto first = OpenCamera(p);
  std::string busy;
  EXPECT_EQ(KindOf([&] { OpenCamera(p); }, &busy), FaultKind::kIo);
  EXPECT_NE(busy.find(id), std::string::npos) << busy;
  EXPECT_NE(busy.find("busy"), std::string::npos) << busy;
  first.reset();
  p.id = "no such camera";
  try {
    OpenCamera(p);
    ADD_FAILURE() << "no fault for an unknown camera";
  } catch (const DeviceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::kDisconnected);
    EXPECT_NE(std::string(e.what()).find(id), std::string::npos) << "the message lists the cameras: " << e.what();
  }
  p.id = id;
  p.pixel_format = "YUYV";  // convertible, but not what vimc's capture node gives
  EXPECT_EQ(KindOf([&] { OpenCamera(p)->Configure(Vga()); }), FaultKind::kNotConfigured);
  p.pixel_format = "SRGGB10";  // raw Bayer: not turned into grey
  EXPECT_THROW(p.Check(), InputError);
  // Through the named factory, as a rig file selects it.
  BackendContext ctx;
  auto made = MakeCamera("libcamera", {{"camera", {{"id", id}}}}, ctx);
  made->Configure(Vga());
  made->Start();
  EXPECT_EQ(made->Capture(std::chrono::milliseconds(5000)).image.size(), ConfiguredSize(*made, 640, 480));
}

}  // namespace
}  // namespace sherd::libcam
