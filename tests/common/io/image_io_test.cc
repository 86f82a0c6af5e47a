// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/image_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;

class ImageIo : public ::testing::Test {
 protected:
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_ = sherd::testing::ScratchDir("sherd_image_io_test");
};

TEST_F(ImageIo, FloatPointMapsAreLossless) {
  cv::Mat m(64, 80, CV_32FC3);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<cv::Vec3f>(y, x) = cv::Vec3f(x * 0.123f - 4, y * 1e-3f, 400.0f + x * y * 1e-5f);
  m.at<cv::Vec3f>(3, 4) = cv::Vec3f(NAN, NAN, NAN);
  WriteImage(dir_ / "map.tiff", m);
  cv::Mat r = ReadImage(dir_ / "map.tiff");
  ASSERT_EQ(r.type(), CV_32FC3);
  EXPECT_TRUE(std::isnan(r.at<cv::Vec3f>(3, 4)[0]));
  m.at<cv::Vec3f>(3, 4) = r.at<cv::Vec3f>(3, 4) = cv::Vec3f(0, 0, 0);
  EXPECT_EQ(cv::norm(m, r, cv::NORM_INF), 0);  // bit for bit, in channel order
}

TEST_F(ImageIo, SixteenBitPngAndErrors) {
  cv::Mat m(10, 10, CV_16U);
  cv::randu(m, 0, 65535);
  WriteImage(dir_ / "a.png", m);
  EXPECT_EQ(cv::norm(m, ReadImage(dir_ / "a.png"), cv::NORM_INF), 0);
  const auto bytes = ReadFileBytes(dir_ / "a.png");
  std::ofstream(dir_ / "cut.png", std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() / 2));
  EXPECT_THROW(ReadImage(dir_ / "cut.png"), InputError);
  std::ofstream(dir_ / "text.png") << "not an image";
  EXPECT_THROW(ReadImage(dir_ / "text.png"), InputError);
  EXPECT_THROW(ReadImage(dir_ / "missing.png"), InputError);
}

}  // namespace
}  // namespace sherd
