// SPDX-License-Identifier: GPL-3.0-or-later
// Decoding speed and accuracy, side by side on the same rendered scene: Sherd's Gray code
// + phase sequence against OpenCV contrib's GrayCodePattern, whose own patterns are
// projected through the virtual rig's PNG-sequence input and whose per-pixel projector
// coordinates are triangulated with the same calibration. Also the floor: reading every
// frame of the sequence once.
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/structured_light.hpp>

#include "common/base/memory.h"
#include "bench/bench_util.h"
#include "common/base/error.h"
#include "common/io/image_io.h"
#include "common/sl/calibration.h"
#include "common/sl/view_pipeline.h"
#include "device/capture.h"

namespace fs = std::filesystem;
using namespace sherd;

struct Accuracy {
  double rms = 0;
  double coverage = 0;
  long points = 0;
};

// Object pixels only, against the true point of the same pixel.
Accuracy Measure(const PointMap& pm, const cv::Mat& truth, const cv::Mat& labels, const cv::Mat& lit) {
  Accuracy a;
  double s2 = 0;
  long n_lit = 0;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      if (labels.at<std::uint8_t>(y, x) != 1 || !lit.at<std::uint8_t>(y, x)) continue;
      ++n_lit;
      const int i = pm.index.at<int>(y, x);
      if (i < 0) continue;
      const Eigen::Vector3f pe = pm.cloud.positions[std::size_t(i)];
      const cv::Vec3f p(pe.x(), pe.y(), pe.z()), t = truth.at<cv::Vec3f>(y, x);
      s2 += cv::norm(p - t) * cv::norm(p - t);
      ++a.points;
    }
  a.rms = std::sqrt(s2 / std::max(1L, a.points));
  a.coverage = double(a.points) / std::max(1L, n_lit);
  return a;
}

std::vector<cv::Mat> ReadFrames(const fs::path& raw, std::size_t n) {
  std::vector<cv::Mat> v;
  for (std::size_t k = 0; k < n; ++k) v.push_back(ReadImage(raw / Cat(k < 10 ? "0" : "", k, ".png")));
  return v;
}

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const fs::path dir = fs::temp_directory_path() / "sherd_decode_bench";
  fs::remove_all(dir);
  fs::create_directories(dir / "cv_patterns");

  // OpenCV's sequence, then its black and white frames, as a PNG folder.
  cv::structured_light::GrayCodePattern::Params params;
  params.width = 1280;
  params.height = 800;
  auto gray = cv::structured_light::GrayCodePattern::create(params);
  std::vector<cv::Mat> cv_patterns;
  gray->generate(cv_patterns);
  cv::Mat black, white;
  gray->getImagesForShadowMasks(black, white);
  std::vector<cv::Mat> all = cv_patterns;
  all.push_back(black);
  all.push_back(white);
  for (std::size_t k = 0; k < all.size(); ++k) WriteImage(dir / "cv_patterns" / Cat("p", k < 10 ? "0" : "", k, ".png"), all[k]);

  CaptureOptions o;
  o.object = "builtin:amphora";
  o.out = dir / "cv";
  o.patterns_dir = dir / "cv_patterns";
  CaptureView(o);
  o.out = dir / "sherd";
  o.patterns_dir.clear();
  o.save_raw = true;
  const auto session = CaptureView(o);
  const Calibration cal = ReadCalibration(dir / "sherd" / "calibration.json");
  const cv::Mat truth = ReadImage(dir / "sherd/truth/000_pointmap.tiff");
  const cv::Mat labels = ReadImage(dir / "sherd/truth/000_labels.png");
  const cv::Mat lit = ReadImage(dir / "sherd/truth/000_lit.png");
  const Triangulator tri(cal);

  // Sherd.
  const RawView raw = ReadRawView(dir / "sherd/raw/000");
  // Steady state, as on the device: view after view into the same buffers.
  ViewResult ours;
  const double t_ours = bench::BestSeconds(7, [&] { ProcessView(*raw.sequence.own, raw.frames, raw.bits, tri, {}, &ours); });
  const double t_cold = bench::BestSeconds(3, [&] { ProcessView(*raw.sequence.own, raw.frames, raw.bits, tri); });
  DecodedView dec_only;
  PointMap map_only;
  const double t_dec = bench::BestSeconds(7, [&] { Decode(*raw.sequence.own, raw.frames, raw.bits, {}, &dec_only); });
  const double t_tri = bench::BestSeconds(7, [&] { tri.Triangulate(dec_only, {}, &map_only); });
  double t_ours_1 = 0;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    t_ours_1 = bench::BestSeconds(5, [&] { ProcessView(*raw.sequence.own, raw.frames, raw.bits, tri, {}, &ours); });
  }
  volatile std::uint64_t sink = 0;
  const double t_read = bench::BestSeconds(5, [&] {
    std::uint64_t s = 0;
    for (const auto& f : raw.frames)
      for (int y = 0; y < f.rows; ++y) {
        const std::uint8_t* p = f.ptr<std::uint8_t>(y);
        for (int x = 0; x < f.cols; ++x) s += p[x];
      }
    sink = s;
  });
  (void)sink;

  // OpenCV: per-pixel projector coordinates, the shadow mask from its black and white.
  const std::vector<cv::Mat> cv_frames = ReadFrames(dir / "cv/raw/000", all.size());
  const std::vector<cv::Mat> cv_seq(cv_frames.begin(), cv_frames.end() - 2);
  const cv::Mat& cv_black = cv_frames[cv_frames.size() - 2];
  const cv::Mat& cv_white = cv_frames.back();
  DecodedView cv_dec;
  const double t_cv_decode = bench::BestSeconds(2, [&] {
    cv_dec.width = cv_white.cols;
    cv_dec.height = cv_white.rows;
    cv_dec.u = cv::Mat(cv_white.size(), CV_32F, cv::Scalar(NAN));
    cv_dec.v = cv::Mat(cv_white.size(), CV_32F, cv::Scalar(NAN));
    cv_dec.modulation = cv::Mat(cv_white.size(), CV_32F, cv::Scalar(0));
    cv_dec.flags = cv::Mat(cv_white.size(), CV_8U, cv::Scalar(1));
    for (int y = 0; y < cv_white.rows; ++y)
      for (int x = 0; x < cv_white.cols; ++x) {
        if (int(cv_white.at<std::uint8_t>(y, x)) - int(cv_black.at<std::uint8_t>(y, x)) <= 5) continue;  // OpenCV's default black threshold
        cv::Point p;
        if (gray->getProjPixel(cv_seq, x, y, p)) continue;  // true means an error
        cv_dec.u.at<float>(y, x) = float(p.x);
        cv_dec.flags.at<std::uint8_t>(y, x) = 0;
      }
  });
  PointMap cv_map;
  const double t_cv_tri = bench::BestSeconds(5, [&] { tri.Triangulate(cv_dec, {}, &cv_map); });

  const Accuracy a_ours = Measure(ours.map, truth, labels, lit), a_cv = Measure(cv_map, truth, labels, lit);
  std::printf("scene: builtin:amphora, 1280x1024 camera, 1280x800 projector, 400 mm, noise 2 grey levels\n");
  std::printf("%-34s %6s %10s %10s %9s %9s\n", "", "frames", "ms/view", "1 thread", "RMS mm", "coverage");
  std::printf("%-34s %6zu %10.1f %10.1f %9.4f %8.1f%%\n", "sherd gray+phase decode+triangulate", raw.frames.size(),
              1000 * t_ours, 1000 * t_ours_1, a_ours.rms, 100 * a_ours.coverage);
  std::printf("%-34s %6zu %10.1f %10s %9.4f %8.1f%%\n", "opencv GrayCodePattern + same tri.", cv_frames.size(),
              1000 * (t_cv_decode + t_cv_tri), "(1)", a_cv.rms, 100 * a_cv.coverage);
  std::printf("speed: sherd is %.1fx faster (%.1fx on one thread); accuracy: %.1fx lower RMS\n",
              (t_cv_decode + t_cv_tri) / t_ours, (t_cv_decode + t_cv_tri) / t_ours_1, a_cv.rms / a_ours.rms);
  std::printf("sherd with fresh buffers every view: %.1f ms\n", 1000 * t_cold);
  std::printf("parts: sherd decode %.1f ms + triangulate %.1f ms; opencv decode %.1f ms + triangulate %.1f ms\n",
              1000 * t_dec, 1000 * t_tri, 1000 * t_cv_decode, 1000 * t_cv_tri);
  std::printf("floor: reading the %zu frames once takes %.1f ms; sherd's decode+triangulate is %.1fx that\n",
              raw.frames.size(), 1000 * t_read, t_ours / t_read);
  fs::remove_all(dir);
  return 0;
}
