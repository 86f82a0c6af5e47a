// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The operator's aids on a live camera frame: exposure (histogram, clipped and too-dark
// pixels, the exposure that would fill the range) and focus (sharpness over the object).

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <vector>

namespace sherd::serve {

struct PreviewStats {
  std::vector<int> histogram;  // 64 bins over the camera's range
  double saturated = 0;        // share of pixels at the top of the range
  double dark = 0;             // share of pixels in the bottom 5 % of the range
  double lit_p98 = 0;          // 98th percentile of the lit pixels, 0..1 of the range
  double exposure_us = 0, suggested_exposure_us = 0;
  double sharpness = 0;        // variance of the Laplacian over the lit pixels, per unit of range squared x 1e4
  nlohmann::json ToJson() const;
};

// `grey`: CV_8U or CV_16U with `bits` significant bits; `exposure_us`: the frame's exposure.
PreviewStats AnalysePreview(const cv::Mat& grey, int bits, double exposure_us);

// The frame as 8-bit BGR with clipped pixels red and too-dark ones blue.
cv::Mat MarkPreview(const cv::Mat& grey, int bits);

}  // namespace sherd::serve
