// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/v4l2/pixel_format.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/base/error.h"

namespace sherd::v4l2 {

namespace {
constexpr std::uint32_t kGrey = Fourcc('G', 'R', 'E', 'Y');
constexpr std::uint32_t kY16 = Fourcc('Y', '1', '6', ' ');
constexpr std::uint32_t kYuyv = Fourcc('Y', 'U', 'Y', 'V');
constexpr std::uint32_t kUyvy = Fourcc('U', 'Y', 'V', 'Y');
constexpr std::uint32_t kRgb24 = Fourcc('R', 'G', 'B', '3');
constexpr std::uint32_t kBgr24 = Fourcc('B', 'G', 'R', '3');
constexpr std::uint32_t kMjpeg = Fourcc('M', 'J', 'P', 'G');

int BytesPerPixel(std::uint32_t f) {
  switch (f) {
    case kGrey: return 1;
    case kY16: case kYuyv: case kUyvy: return 2;
    case kRgb24: case kBgr24: return 3;
    default: return 0;
  }
}
}  // namespace

std::string FourccName(std::uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = char((f >> (8 * i)) & 0xff);
    s[i] = (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

std::uint32_t FourccFromName(const std::string& name) {
  SHERD_CHECK_INPUT(!name.empty() && name.size() <= 4, "pixel format '", name, "' is not a fourcc (1-4 characters)");
  std::string s = name;
  s.resize(4, ' ');
  return Fourcc(s[0], s[1], s[2], s[3]);
}

int FormatPreference(std::uint32_t f) {
  switch (f) {
    case kY16: return 7;
    case kGrey: return 6;
    case kYuyv: return 5;
    case kUyvy: return 4;
    case kRgb24: case kBgr24: return 3;
    case kMjpeg: return 1;
    default: return 0;
  }
}

bool IsDeepFormat(std::uint32_t f) { return f == kY16; }

std::size_t FrameBytes(std::uint32_t f, int height, int stride) {
  if (BytesPerPixel(f) == 0) return 0;
  return std::size_t(height) * std::size_t(stride);
}

cv::Mat ToGrey(const RawFrame& r) {
  const std::string what = Cat(FourccName(r.fourcc), " frame ", r.width, "x", r.height);
  if (FormatPreference(r.fourcc) == 0) throw Error(Cat(what, ": pixel format not supported"));
  if (r.data == nullptr || r.width <= 0 || r.height <= 0) throw Error(Cat(what, ": empty"));
  if (r.fourcc == kMjpeg) {
    // imdecode takes a Mat header over the driver's buffer; nothing is copied twice.
    const cv::Mat buf(1, int(r.bytes), CV_8U, const_cast<std::uint8_t*>(r.data));
    cv::Mat grey = r.bytes > 0 ? cv::imdecode(buf, cv::IMREAD_GRAYSCALE) : cv::Mat();
    if (grey.empty()) throw Error(Cat(what, ": ", r.bytes, " bytes do not decode as JPEG"));
    if (grey.cols != r.width || grey.rows != r.height)
      throw Error(Cat(what, ": the JPEG inside is ", grey.cols, "x", grey.rows));
    return grey;
  }
  const int bpp = BytesPerPixel(r.fourcc);
  if (r.stride < r.width * bpp) throw Error(Cat(what, ": row stride ", r.stride, " is shorter than a row"));
  const std::size_t need = std::size_t(r.height - 1) * r.stride + std::size_t(r.width) * bpp;
  if (r.bytes < need) throw Error(Cat(what, ": truncated, ", r.bytes, " of ", need, " bytes"));
  auto* p = const_cast<std::uint8_t*>(r.data);
  switch (r.fourcc) {
    case kGrey: return cv::Mat(r.height, r.width, CV_8U, p, r.stride).clone();
    case kY16: return cv::Mat(r.height, r.width, CV_16U, p, r.stride).clone();  // little-endian, as V4L2 defines it
    case kYuyv: case kUyvy: {
      cv::Mat grey;
      cv::extractChannel(cv::Mat(r.height, r.width, CV_8UC2, p, r.stride), grey, r.fourcc == kYuyv ? 0 : 1);
      if (r.limited_range) grey.convertTo(grey, CV_8U, 255.0 / 219.0, -16 * 255.0 / 219.0);
      return grey;
    }
    default: {
      cv::Mat grey;
      cv::cvtColor(cv::Mat(r.height, r.width, CV_8UC3, p, r.stride), grey,
                   r.fourcc == kRgb24 ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
      return grey;
    }
  }
}

cv::Mat ToColour(const RawFrame& r) {
  auto* p = const_cast<std::uint8_t*>(r.data);
  cv::Mat bgr;
  switch (r.fourcc) {
    case kYuyv: case kUyvy:
      cv::cvtColor(cv::Mat(r.height, r.width, CV_8UC2, p, r.stride), bgr,
                   r.fourcc == kYuyv ? cv::COLOR_YUV2BGR_YUYV : cv::COLOR_YUV2BGR_UYVY);
      return bgr;
    case kRgb24: cv::cvtColor(cv::Mat(r.height, r.width, CV_8UC3, p, r.stride), bgr, cv::COLOR_RGB2BGR); return bgr;
    case kBgr24: return cv::Mat(r.height, r.width, CV_8UC3, p, r.stride).clone();
    case kMjpeg: return cv::imdecode(cv::Mat(1, int(r.bytes), CV_8U, p), cv::IMREAD_COLOR);
    default: return {};
  }
}

}  // namespace sherd::v4l2
