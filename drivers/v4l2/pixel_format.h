// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Camera pixel formats, by their V4L2 fourcc, turned into the grey images the decoder
// reads. Structured light needs brightness only, so colour formats keep their luma.

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace sherd::v4l2 {

constexpr std::uint32_t Fourcc(char a, char b, char c, char d) {
  return std::uint32_t(std::uint8_t(a)) | std::uint32_t(std::uint8_t(b)) << 8 | std::uint32_t(std::uint8_t(c)) << 16 |
         std::uint32_t(std::uint8_t(d)) << 24;
}
std::string FourccName(std::uint32_t fourcc);
// "GREY", "YUYV", "Y16" (padded with spaces to four). Throws InputError on other lengths.
std::uint32_t FourccFromName(const std::string& name);

// Formats we convert, best first for scanning: native grey before luma taken out of colour,
// uncompressed before MJPEG (whose blocks blur the stripes' edges). Larger = better; 0 = not supported.
int FormatPreference(std::uint32_t fourcc);
bool IsDeepFormat(std::uint32_t fourcc);  // gives CV_16U

// One frame as the driver filled it: `bytes` used of the buffer, rows `stride` bytes apart.
struct RawFrame {
  const std::uint8_t* data = nullptr;
  std::size_t bytes = 0;
  std::uint32_t fourcc = 0;
  int width = 0, height = 0, stride = 0;
  bool limited_range = false;  // Y'CbCr luma in 16..235 (V4L2's default for YUV), stretched to 0..255
};
// Bytes a whole uncompressed frame takes (0 for compressed formats).
std::size_t FrameBytes(std::uint32_t fourcc, int height, int stride);
// The frame's brightness as CV_8U (CV_16U for deep formats), a copy owning its pixels.
// Throws Error naming what is wrong with a short or undecodable frame.
cv::Mat ToGrey(const RawFrame& frame);
// The frame's colour as CV_8UC3 (BGR) for the formats that carry it (YUYV, UYVY, RGB3, BGR3,
// MJPG), empty for grey ones. Call after ToGrey, which checks the frame.
cv::Mat ToColour(const RawFrame& frame);

}  // namespace sherd::v4l2
