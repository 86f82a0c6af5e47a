// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/serve/preview.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace sherd::serve {
namespace {

constexpr double kDark = 0.05;    // of the range: too dark to decode a fringe in
constexpr double kTarget = 0.85;  // where the brightest lit pixels should sit

// The frame in 0..1 of the camera's range.
cv::Mat Unit(const cv::Mat& grey, int bits) {
  cv::Mat f;
  grey.convertTo(f, CV_32F, 1.0 / double((1 << bits) - 1));
  return f;
}

}  // namespace

nlohmann::json PreviewStats::ToJson() const {
  return {{"histogram", histogram},       {"saturated", saturated},
          {"dark", dark},                 {"lit_p98", lit_p98},
          {"exposure_us", exposure_us},   {"suggested_exposure_us", suggested_exposure_us},
          {"sharpness", sharpness}};
}

PreviewStats AnalysePreview(const cv::Mat& grey, int bits, double exposure_us) {
  const cv::Mat f = Unit(grey, bits);
  PreviewStats s;
  s.exposure_us = exposure_us;
  s.histogram.assign(64, 0);
  std::vector<float> lit;
  const double top = 1.0 - 0.5 / double((1 << bits) - 1);
  long saturated = 0, dark = 0;
  for (int y = 0; y < f.rows; ++y)
    for (const float* p = f.ptr<float>(y); p != f.ptr<float>(y) + f.cols; ++p) {
      ++s.histogram[std::min(63, int(*p * 64))];
      saturated += *p >= top;
      dark += *p < kDark;
      if (*p >= kDark) lit.push_back(*p);
    }
  const double n = double(std::max<long>(1, long(f.total())));
  s.saturated = double(saturated) / n;
  s.dark = double(dark) / n;
  if (!lit.empty()) {
    auto at = lit.begin() + std::ptrdiff_t(0.98 * double(lit.size() - 1));
    std::nth_element(lit.begin(), at, lit.end());
    s.lit_p98 = *at;
  }
  // Linear sensor: the exposure that puts the brightest lit pixels at kTarget, within a
  // factor of 10 a step (a clipped frame says only "less", so it halves at least).
  double factor = s.lit_p98 > 0 ? kTarget / s.lit_p98 : 10.0;
  if (s.saturated > 0.001) factor = std::min(factor, 0.5);
  s.suggested_exposure_us = exposure_us * std::clamp(factor, 0.1, 10.0);
  // Focus: the Laplacian's variance over the lit pixels (OpenCV's Laplacian), the usual
  // measure; it rises to a peak at best focus for a given scene and light.
  cv::Mat lap;
  cv::Laplacian(f, lap, CV_32F);
  cv::Mat mask = f >= kDark;
  cv::Scalar mean, dev;
  if (cv::countNonZero(mask) > 16) cv::meanStdDev(lap, mean, dev, mask);
  s.sharpness = 1e4 * dev[0] * dev[0];
  return s;
}

cv::Mat MarkPreview(const cv::Mat& grey, int bits) {
  const cv::Mat f = Unit(grey, bits);
  cv::Mat g8, bgr;
  f.convertTo(g8, CV_8U, 255.0);
  cv::cvtColor(g8, bgr, cv::COLOR_GRAY2BGR);
  const double top = 1.0 - 0.5 / double((1 << bits) - 1);
  bgr.setTo(cv::Scalar(0, 0, 255), f >= top);
  bgr.setTo(cv::Scalar(255, 96, 0), f < kDark);
  return bgr;
}

}  // namespace sherd::serve
