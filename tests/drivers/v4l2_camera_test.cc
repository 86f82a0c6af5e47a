// SPDX-License-Identifier: GPL-3.0-or-later
// The V4L2 camera against the kernel's vivid driver (a virtual capture device with real
// mmap streaming, sequence numbers and timestamps, and controls that inject faults).
// Runs inside the test kernel (tests/kernel/run.sh); skips, with the reason, elsewhere.
#include "drivers/builtin_backends.h"
#include "drivers/v4l2/v4l2_camera.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <optional>

#include <opencv2/core.hpp>

#include "tests/drivers/fault_util.h"

namespace sherd::v4l2 {
namespace {

// vivid's own controls (drivers/media/test-drivers/vivid/vivid-ctrls.c).
constexpr std::uint32_t kVividBase = 0x00f00000 | 0xf000;
constexpr std::uint32_t kPercDropped = kVividBase + 64;
constexpr std::uint32_t kDisconnect = kVividBase + 65;
constexpr std::uint32_t kDqbufError = kVividBase + 66;

std::string VividNode() {
  for (const DeviceInfo& d : ListDevices())
    if (d.driver == "vivid" && d.capture) return d.path;
  return "";
}

#define REQUIRE_VIVID(node)                                                          \
  const std::string node = VividNode();                                              \
  if (node.empty()) GTEST_SKIP() << "no vivid capture node (modprobe vivid; runs in tests/kernel/run.sh)"

void SetControl(const std::string& node, std::uint32_t id, int value) {
  const int fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(fd, 0) << node;
  v4l2_control c{id, value};
  EXPECT_EQ(ioctl(fd, VIDIOC_S_CTRL, &c), 0) << "control " << std::hex << id;
  ::close(fd);
}

CameraConfig Vga(double fps = 25) {  // vivid's webcam input runs 640x480 at 25 fps
  CameraConfig c;
  c.width = 640;
  c.height = 480;
  c.fps = fps;
  c.exposure_us = 10000;
  return c;
}

using sherd::testing::KindOf;

TEST(V4l2Camera, ListsVividWithItsFormatsAndControls) {
  REQUIRE_VIVID(node);
  const DeviceInfo d = Probe(node);
  EXPECT_EQ(d.driver, "vivid");
  bool grey = false, yuyv = false;
  for (const CameraMode& m : d.modes) {
    grey |= m.pixel_format == "GREY" && m.width >= 640;
    yuyv |= m.pixel_format == "YUYV" && m.width >= 640;
  }
  EXPECT_TRUE(grey && yuyv) << d.modes.size() << " modes";
  EXPECT_NE(std::find(d.controls.begin(), d.controls.end(), "Gain"), d.controls.end());
}

TEST(V4l2Camera, TheDeviceListNamesItsFormats) {
  REQUIRE_VIVID(node);
  const std::string text = DescribeHardware();
  EXPECT_NE(text.find(node + ": vivid"), std::string::npos) << text;
  EXPECT_NE(text.find("GREY 640x480 up to"), std::string::npos) << text;
  EXPECT_NE(text.find("[Gain]"), std::string::npos) << text;
}

TEST(V4l2Camera, StreamsNumberedTimedFramesAtTheAskedRate) {
  REQUIRE_VIVID(node);
  V4l2Params p;
  p.device = node;
  p.pixel_format = "GREY";
  auto cam = OpenCamera(p);
  cam->Configure(Vga(30));
  // vivid has a gain control but no exposure, and no 30 fps at this size: both said, not
  // silently ignored.
  std::string w;
  for (const std::string& s : cam->Warnings()) w += s + "\n";
  EXPECT_NE(w.find("no exposure control (V4L2_CID_EXPOSURE_ABSOLUTE)"), std::string::npos) << w;
  EXPECT_NE(w.find("frame rate: asked for 30 fps, got 25"), std::string::npos) << w;
  cam->Configure(Vga(25));
  cam->Start();
  std::vector<CameraFrame> frames;
  for (int i = 0; i < 12; ++i) frames.push_back(cam->Capture(std::chrono::milliseconds(2000)));
  cam->Stop();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const CameraFrame& f = frames[i];
    ASSERT_EQ(f.image.type(), CV_8U);
    ASSERT_EQ(f.image.size(), cv::Size(640, 480));
    if (i == 0) continue;
    // A slow guest may make vivid skip frames; the count must then say so, never hide it.
    EXPECT_GT(f.sequence, frames[i - 1].sequence);
    EXPECT_GT(f.timestamp_ns, frames[i - 1].timestamp_ns);
  }
  const long long skipped = (long long)(frames.back().sequence - frames[0].sequence) - (long long)(frames.size() - 1);
  std::string after;
  for (const std::string& s : cam->Warnings()) after += s + "\n";
  if (skipped > 0)
    EXPECT_NE(after.find(std::to_string(skipped) + " frames lost while streaming"), std::string::npos) << after;
  else
    EXPECT_EQ(after.find("frames lost"), std::string::npos) << after;
  // vivid stamps frame n at n frame periods: the rate per sequence step is exact whatever the
  // load, where a rate per delivered frame would not be.
  const double fps = 1e9 * double(frames.back().sequence - frames[0].sequence) /
                     double(frames.back().timestamp_ns - frames[0].timestamp_ns);
  EXPECT_NEAR(fps, 25, 2.5) << "timestamps give " << fps << " fps";
  cv::Scalar mean, sd;
  cv::meanStdDev(frames.back().image, mean, sd);
  EXPECT_GT(sd[0], 20) << "vivid's colour bars should not come out flat";
}

TEST(V4l2Camera, YuyvGivesTheSameLumaAsGrey) {
  REQUIRE_VIVID(node);
  double means[2];
  int k = 0;
  for (const char* fmt : {"GREY", "YUYV"}) {
    V4l2Params p;
    p.device = node;
    p.pixel_format = fmt;
    auto cam = OpenCamera(p);
    cam->Configure(Vga());
    cam->Start();
    const CameraFrame f = cam->Capture(std::chrono::milliseconds(2000));
    ASSERT_EQ(f.image.type(), CV_8U) << fmt;
    means[k++] = cv::mean(f.image)[0];
  }
  // YUYV's luma is limited range (16..235) and comes out stretched to the full range of GREY.
  EXPECT_NEAR(means[0], means[1], 1.5);
}

TEST(V4l2Camera, StrictControlsRefuseAMissingExposure) {
  REQUIRE_VIVID(node);
  V4l2Params p;
  p.device = node;
  p.strict_controls = true;
  auto cam = OpenCamera(p);
  try {
    cam->Configure(Vga());
    FAIL() << "configured without an exposure control";
  } catch (const DeviceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::kNotConfigured);
    EXPECT_NE(std::string(e.what()).find(node), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("V4L2_CID_EXPOSURE_ABSOLUTE"), std::string::npos) << e.what();
  }
}

// The fault of the first of up to `tries` captures that throws one; none if all return a frame.
std::optional<FaultKind> FirstFault(Camera& cam, std::chrono::milliseconds timeout, int tries) {
  for (int i = 0; i < tries; ++i) {
    try {
      cam.Capture(timeout);
    } catch (const DeviceFault& e) {
      return e.kind();
    }
  }
  return std::nullopt;
}

TEST(V4l2Camera, FaultsAreNamedAndTheStreamGoesOn) {
  REQUIRE_VIVID(node);
  V4l2Params p;
  p.device = node;
  auto cam = OpenCamera(p);
  EXPECT_EQ(KindOf([&] { cam->Start(); }), FaultKind::kNotConfigured);
  cam->Configure(Vga());
  EXPECT_EQ(KindOf([&] { cam->Capture(std::chrono::milliseconds(10)); }), FaultKind::kNotConfigured);
  cam->Start();
  cam->Capture(std::chrono::milliseconds(2000));
  // Once the frames already queued are taken, the next is a frame period away and 1 ms is too
  // short. A loaded machine may have queued a few while this test ran, so drain them first.
  EXPECT_EQ(FirstFault(*cam, std::chrono::milliseconds(1), 8), FaultKind::kTimeout)
      << "eight 1 ms captures in a row returned a frame";
  // A buffer the driver marks as failed is a corrupt frame, and the one after it is fine.
  SetControl(node, kDqbufError, 1);
  EXPECT_EQ(FirstFault(*cam, std::chrono::milliseconds(2000), 3), FaultKind::kCorruptFrame);
  EXPECT_NO_THROW(cam->Capture(std::chrono::milliseconds(2000)));
  // Dropped frames show as gaps in the sequence numbers, and are reported.
  SetControl(node, kPercDropped, 50);
  for (int i = 0; i < 4; ++i) cam->Capture(std::chrono::milliseconds(3000));  // filled before the control
  std::uint64_t first = 0, last = 0;
  for (int i = 0; i < 16; ++i) {
    const CameraFrame f = cam->Capture(std::chrono::milliseconds(3000));
    if (i == 0) first = f.sequence;
    last = f.sequence;
  }
  SetControl(node, kPercDropped, 0);
  EXPECT_GT(last - first, 15u) << "half the frames dropped, yet no gap";
  bool reported = false;
  for (const std::string& w : cam->Warnings()) reported |= w.find("frames lost while streaming") != std::string::npos;
  EXPECT_TRUE(reported);
}

// vivid's disconnect unregisters the node as an unplugged USB camera would, and brings it
// back when the last user closes it, as a camera plugged in again.
TEST(V4l2Camera, UnpluggedIsADisconnectAndReopeningRecovers) {
  REQUIRE_VIVID(node);
  V4l2Params p;
  p.device = node;
  auto cam = OpenCamera(p);
  cam->Configure(Vga());
  cam->Start();
  cam->Capture(std::chrono::milliseconds(2000));
  SetControl(node, kDisconnect, 1);
  FaultKind kind = FaultKind::kIo;
  for (int i = 0; i < 5; ++i) {
    try {
      cam->Capture(std::chrono::milliseconds(2000));
    } catch (const DeviceFault& e) {
      kind = e.kind();
      EXPECT_NE(std::string(e.what()).find(node), std::string::npos) << e.what();
      break;
    }
  }
  EXPECT_EQ(kind, FaultKind::kDisconnected);
  EXPECT_EQ(KindOf([&] { cam->Capture(std::chrono::milliseconds(10)); }), FaultKind::kDisconnected);
  EXPECT_EQ(KindOf([&] { cam->Start(); }), FaultKind::kDisconnected);
  cam->Stop();
  cam.reset();
  auto again = OpenCamera(p);
  again->Configure(Vga());
  again->Start();
  EXPECT_EQ(again->Capture(std::chrono::milliseconds(2000)).image.size(), cv::Size(640, 480));
}

}  // namespace
}  // namespace sherd::v4l2
