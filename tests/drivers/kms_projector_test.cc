// SPDX-License-Identifier: GPL-3.0-or-later
// The KMS projector against a real DRM driver: qemu's standard VGA through the kernel's
// bochs driver. Each pattern is page-flipped onto the output and read back from the buffer
// the CRTC scans out. Runs inside the test kernel (tests/kernel/run.sh); skips elsewhere.
#include "drivers/builtin_backends.h"
#include "drivers/kms/kms_projector.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace sherd::kms {
namespace {

bool HaveCard() { return std::filesystem::exists("/dev/dri/card0"); }

#define REQUIRE_KMS() \
  if (!HaveCard()) GTEST_SKIP() << "no /dev/dri/card0 (modprobe bochs; runs in tests/kernel/run.sh)"

std::vector<cv::Mat> Stripes(const ProjectorInfo& info, int n) {
  std::vector<cv::Mat> out;
  for (int k = 0; k < n; ++k) {
    cv::Mat p(info.height, info.width, CV_8U);
    for (int x = 0; x < info.width; ++x) p.col(x).setTo(((x >> (k + 3)) & 1) ? 255 : 0);
    p.row(0).setTo(10 * k + 1);  // a row that names the pattern
    out.push_back(p);
  }
  return out;
}

TEST(KmsProjector, ShowsEachPatternOnTheOutput) {
  REQUIRE_KMS();
  auto proj = OpenProjector({});
  const ProjectorInfo info = proj->Info();
  EXPECT_GT(info.width, 0);
  EXPECT_GT(info.max_rate_hz, 0);
  EXPECT_FALSE(info.hardware_trigger);
  const auto patterns = Stripes(info, 4);
  proj->Upload(patterns);
  EXPECT_EQ(proj->PatternCount(), 4);
  std::int64_t last = -1;
  for (int k : {0, 2, 1, 3}) {
    proj->Show(k);
    const cv::Mat shown = proj->Scanout();
    ASSERT_EQ(shown.size(), patterns[k].size());
    EXPECT_EQ(cv::norm(shown, patterns[k], cv::NORM_INF), 0) << "pattern " << k << " is not what the CRTC scans out";
    EXPECT_GT(proj->ShownAtNs(), last) << "flip timestamps go forward";
    last = proj->ShownAtNs();
  }
  proj->Stop();
  EXPECT_EQ(cv::countNonZero(proj->Scanout()), 0) << "Stop leaves the output black";
}

TEST(KmsProjector, RefusesWhatItCannotShow) {
  REQUIRE_KMS();
  auto proj = OpenProjector({});
  try {
    proj->Upload({cv::Mat(10, 10, CV_8U, cv::Scalar(0))});
    FAIL() << "a pattern of the wrong size was uploaded";
  } catch (const DeviceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::kNotConfigured);
    EXPECT_NE(std::string(e.what()).find("pattern 0 is 10x10"), std::string::npos) << e.what();
  }
  EXPECT_THROW(proj->Show(5), DeviceFault);
  EXPECT_THROW(proj->StartSequence({}), DeviceFault);
  KmsParams p;
  p.connector = "HDMI-A-9";
  try {
    OpenProjector(p);
    FAIL() << "opened a connector that does not exist";
  } catch (const DeviceFault& e) {
    EXPECT_NE(std::string(e.what()).find("output 'HDMI-A-9' is not connected"), std::string::npos) << e.what();
  }
}

TEST(KmsProjector, TheDeviceListNamesTheOutput) {
  REQUIRE_KMS();
  const std::string text = DescribeHardware();
  EXPECT_NE(text.find("/dev/dri/card0 "), std::string::npos) << text;
  EXPECT_NE(text.find("preferred"), std::string::npos) << text;
}

}  // namespace
}  // namespace sherd::kms
