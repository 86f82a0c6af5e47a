// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/v4l2/pixel_format.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "common/base/error.h"

namespace sherd::v4l2 {
namespace {

TEST(PixelFormat, FourccNamesRoundTrip) {
  EXPECT_EQ(FourccName(Fourcc('Y', 'U', 'Y', 'V')), "YUYV");
  EXPECT_EQ(FourccFromName("Y16"), Fourcc('Y', '1', '6', ' '));
  EXPECT_EQ(FourccName(FourccFromName("GREY")), "GREY");
  EXPECT_THROW(FourccFromName("TOOLONG"), InputError);
  EXPECT_THROW(FourccFromName(""), InputError);
}

TEST(PixelFormat, GreyBeforeColourBeforeJpeg) {
  EXPECT_GT(FormatPreference(FourccFromName("GREY")), FormatPreference(FourccFromName("YUYV")));
  EXPECT_GT(FormatPreference(FourccFromName("YUYV")), FormatPreference(FourccFromName("RGB3")));
  EXPECT_GT(FormatPreference(FourccFromName("RGB3")), FormatPreference(FourccFromName("MJPG")));
  EXPECT_EQ(FormatPreference(FourccFromName("NV12")), 0);
}

TEST(PixelFormat, YuyvKeepsLumaAndHonoursStride) {
  // 3x2 pixels, rows padded to 8 bytes: Y U Y V Y U | pad.
  const int w = 3, h = 2, stride = 8;
  std::vector<std::uint8_t> buf(stride * h, 0xEE);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      buf[y * stride + 2 * x] = std::uint8_t(10 * (y * w + x) + 1);  // luma
      buf[y * stride + 2 * x + 1] = 128;                              // chroma
    }
  const cv::Mat g = ToGrey({buf.data(), buf.size(), FourccFromName("YUYV"), w, h, stride});
  ASSERT_EQ(g.type(), CV_8U);
  ASSERT_EQ(g.size(), cv::Size(w, h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) EXPECT_EQ(g.at<std::uint8_t>(y, x), 10 * (y * w + x) + 1);
}

TEST(PixelFormat, LimitedRangeLumaIsStretched) {
  std::vector<std::uint8_t> buf = {16, 128, 235, 128, 126, 128, 240, 128};
  const cv::Mat g = ToGrey({buf.data(), buf.size(), FourccFromName("YUYV"), 4, 1, 8, true});
  EXPECT_EQ(g.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(g.at<std::uint8_t>(0, 1), 255);
  EXPECT_EQ(g.at<std::uint8_t>(0, 2), 128);
  EXPECT_EQ(g.at<std::uint8_t>(0, 3), 255);  // above 235 saturates
}

TEST(PixelFormat, DeepGreyStaysSixteenBit) {
  std::vector<std::uint16_t> px = {0, 1000, 40000, 65535};
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(px.data());
  const cv::Mat g = ToGrey({bytes, px.size() * 2, FourccFromName("Y16"), 2, 2, 4});
  ASSERT_EQ(g.type(), CV_16U);
  EXPECT_EQ(g.at<std::uint16_t>(1, 0), 40000);
  EXPECT_EQ(g.at<std::uint16_t>(1, 1), 65535);
}

TEST(PixelFormat, RgbBecomesItsLuma) {
  std::vector<std::uint8_t> rgb = {255, 0, 0, 0, 255, 0};  // red, green
  const cv::Mat g = ToGrey({rgb.data(), rgb.size(), FourccFromName("RGB3"), 2, 1, 6});
  EXPECT_NEAR(g.at<std::uint8_t>(0, 0), 76, 1);   // 0.299 * 255
  EXPECT_NEAR(g.at<std::uint8_t>(0, 1), 150, 1);  // 0.587 * 255
}

// A colour camera's frames keep their colour for the points' hue (BGR); grey formats have none.
TEST(PixelFormat, ColourFormatsGiveTheirColour) {
  std::vector<std::uint8_t> rgb = {255, 0, 0, 0, 255, 0};  // red, green
  const cv::Mat c = ToColour({rgb.data(), rgb.size(), FourccFromName("RGB3"), 2, 1, 6});
  ASSERT_EQ(c.type(), CV_8UC3);
  EXPECT_EQ(c.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 255, 0));
  const cv::Mat b = ToColour({rgb.data(), rgb.size(), FourccFromName("BGR3"), 2, 1, 6});
  EXPECT_EQ(b.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 0, 0));
  // YUYV: a reddish pair (V high) and a bluish one (U high), by their hue alone.
  std::vector<std::uint8_t> yuyv = {120, 90, 120, 200, 120, 200, 120, 90};
  const cv::Mat y = ToColour({yuyv.data(), yuyv.size(), FourccFromName("YUYV"), 4, 1, 8});
  ASSERT_EQ(y.size(), cv::Size(4, 1));
  EXPECT_GT(y.at<cv::Vec3b>(0, 0)[2], y.at<cv::Vec3b>(0, 0)[0]);  // red over blue
  EXPECT_GT(y.at<cv::Vec3b>(0, 2)[0], y.at<cv::Vec3b>(0, 2)[2]);  // blue over red
  std::vector<std::uint8_t> grey(4, 100);
  EXPECT_TRUE(ToColour({grey.data(), grey.size(), FourccFromName("GREY"), 2, 2, 2}).empty());
}

TEST(PixelFormat, MjpegDecodesAndChecksItsSize) {
  cv::Mat img(16, 24, CV_8U);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<std::uint8_t>(y, x) = std::uint8_t(x * 10);
  std::vector<std::uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", img, jpg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  const cv::Mat g = ToGrey({jpg.data(), jpg.size(), FourccFromName("MJPG"), 24, 16, 0});
  ASSERT_EQ(g.size(), img.size());
  EXPECT_NEAR(g.at<std::uint8_t>(8, 12), 120, 6);
  try {
    ToGrey({jpg.data(), jpg.size(), FourccFromName("MJPG"), 32, 16, 0});
    FAIL() << "a JPEG of the wrong size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the JPEG inside is 24x16"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ToGrey({jpg.data(), jpg.size() / 3, FourccFromName("MJPG"), 24, 16, 0}), Error);
}

TEST(PixelFormat, ShortFramesAreNamedNotRead) {
  std::vector<std::uint8_t> buf(100);
  try {
    ToGrey({buf.data(), buf.size(), FourccFromName("GREY"), 20, 10, 20});
    FAIL() << "a truncated frame was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("GREY frame 20x10: truncated, 100 of 200 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ToGrey({buf.data(), buf.size(), FourccFromName("GREY"), 20, 2, 10}), Error);  // stride < row
  EXPECT_THROW(ToGrey({buf.data(), buf.size(), FourccFromName("NV12"), 10, 2, 10}), Error);
}

}  // namespace
}  // namespace sherd::v4l2
