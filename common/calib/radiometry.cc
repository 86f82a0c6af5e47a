// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/calib/radiometry.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"

namespace sherd {
namespace {

constexpr int kPrintPx = 64;  // print pixels per square for the paper mask
constexpr int kStepPx = 3;    // camera pixels between samples

struct Sample {
  double log_d = 0, y = 0;  // log distance to the projector; log(contrast / (albedo cos))
};

// The board's white paper, eroded by half a millimetre (a ChArUco marker's white cells and
// the margins about it are only 1.5-2 mm wide): the blur of an ink edge and a pose's error
// stay off it, and what a pixel straddling ink still gives the robust fit leaves out.
cv::Mat PaperMask(const BoardSpec& board) {
  cv::Mat print = board.Print(kPrintPx), mask;
  cv::threshold(print, mask, 127, 255, cv::THRESH_BINARY);
  const int r = std::max(1, int(std::ceil(0.5 * kPrintPx / board.square_mm)));
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
  return mask;
}

void SampleView(const BoardSpec& board, const cv::Mat& paper, const RadiometryView& v, const PinholeCamera& camera,
                const Eigen::Vector3d& projector, std::vector<Sample>* out) {
  const Eigen::Vector3d n = v.camera_from_board.linear().col(2), o = v.camera_from_board.translation();
  const Rigid3d board_from_camera = v.camera_from_board.inverse();
  const double px_per_mm = kPrintPx / board.square_mm;
  for (int y = 0; y < v.contrast.rows; y += kStepPx)
    for (int x = 0; x < v.contrast.cols; x += kStepPx) {
      const float c = v.contrast.at<float>(y, x);
      if (!(c > 1)) continue;  // unlit, or black ink
      Eigen::Vector3d ray;
      if (!camera.Unproject(Eigen::Vector2d(x, y), &ray)) continue;
      const double s = n.dot(o) / n.dot(ray);
      if (!(s > 0)) continue;
      const Eigen::Vector3d p = s * ray, q = board_from_camera * p;
      const int u = int(q.x() * px_per_mm), w = int(q.y() * px_per_mm);
      if (u < 0 || w < 0 || u >= paper.cols || w >= paper.rows || !paper.at<std::uint8_t>(w, u)) continue;
      const Eigen::Vector3d to_light = projector - p;
      const double d = to_light.norm(), cos_theta = std::abs(n.dot(to_light)) / d;
      if (cos_theta < 0.2) continue;
      out->push_back({std::log(d), std::log(c / (board.white_albedo * cos_theta))});
    }
}

// y = log W + f (log reference - log d): both by least squares, or W alone with f = 2.
struct Fit {
  double log_w = 0, f = 2, log_ref = 0, rms = 0, robust_sigma = 0;
  double Residual(const Sample& s) const { return s.y - log_w - f * (log_ref - s.log_d); }
};

Fit FitFalloff(const std::vector<Sample>& samples, double log_ref, bool fit_falloff) {
  Fit fit;
  fit.log_ref = log_ref;
  if (fit_falloff) {
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (const auto& s : samples) {
      const Eigen::Vector2d a(1, log_ref - s.log_d);
      A += a * a.transpose(), b += a * s.y;
    }
    fit.f = std::clamp(A.ldlt().solve(b)(1), 0.0, 4.0);
  }
  fit.log_w = 0;
  for (const auto& s : samples) fit.log_w += (s.y - fit.f * (log_ref - s.log_d)) / double(samples.size());
  std::vector<double> abs_res;
  double sq = 0;
  for (const auto& s : samples) {
    const double e = fit.Residual(s);
    sq += e * e;
    abs_res.push_back(std::abs(e));
  }
  fit.rms = std::sqrt(sq / double(samples.size()));
  std::nth_element(abs_res.begin(), abs_res.begin() + std::ptrdiff_t(abs_res.size() / 2), abs_res.end());
  fit.robust_sigma = 1.4826 * abs_res[abs_res.size() / 2] + 1e-9;
  return fit;
}

}  // namespace

RadiometryResult CalibrateRadiometry(const BoardSpec& board, const std::vector<RadiometryView>& views,
                                     const PinholeCamera& camera, const Rigid3d& camera_from_projector,
                                     double exposure_us, double gain) {
  SHERD_CHECK_INPUT(exposure_us > 0 && gain > 0, "radiometry: the captures' exposure and gain must be positive");
  const cv::Mat paper = PaperMask(board);
  std::vector<Sample> samples;
  RadiometryResult r;
  for (const auto& v : views) {
    SHERD_CHECK_INPUT(v.contrast.type() == CV_32F && v.contrast.cols == camera.width &&
                          v.contrast.rows == camera.height,
                      v.name, ": the contrast image must be float and the camera's size");
    const std::size_t before = samples.size();
    SampleView(board, paper, v, camera, camera_from_projector.translation(), &samples);
    r.views += samples.size() > before + 100;
  }
  SHERD_CHECK_INPUT(samples.size() >= 1000, "radiometry: only ", samples.size(),
                    " samples of the board's paper in the projector's light (at least 1000)");
  std::vector<double> log_d;
  for (const auto& s : samples) log_d.push_back(s.log_d);
  std::sort(log_d.begin(), log_d.end());
  const double reference = std::exp(log_d[log_d.size() / 2]);
  r.distance_ratio = std::exp(log_d[log_d.size() * 99 / 100] - log_d[log_d.size() / 100]);
  r.radiometry.reference_mm = reference;
  r.radiometry.exposure_us = exposure_us;
  r.radiometry.gain = gain;
  const bool fit_falloff = r.distance_ratio > 1.1;
  static const std::string kFlat =
      "radiometry: the board's distances to the projector are too alike to measure the falloff; 2 assumed (tilt the "
      "board more)";
  if (!fit_falloff) r.warnings.push_back(kFlat);
  // Twice: the second time without the samples the first fit leaves more than 3 robust
  // sigmas out (a corner of ink the pose put on paper, a speck of dust).
  Fit fit = FitFalloff(samples, std::log(reference), fit_falloff);
  std::erase_if(samples, [&](const Sample& s) { return std::abs(fit.Residual(s)) > 3 * fit.robust_sigma; });
  fit = FitFalloff(samples, std::log(reference), fit_falloff);
  const double log_w = fit.log_w, f = fit.f;
  r.rms_log = fit.rms;
  r.radiometry.white_level = std::exp(log_w);
  r.radiometry.falloff = f;
  r.samples = long(samples.size());
  r.radiometry.Check();
  return r;
}

}  // namespace sherd
