// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/decode.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "common/error.h"

namespace sherd {

void DecodeOptions::Check() const {
  SHERD_CHECK_INPUT(max_sigma_px > 0, "max_sigma_px must be positive");
  SHERD_CHECK_INPUT(bit_sigmas >= 0, "bit_sigmas must be >= 0");
  SHERD_CHECK_INPUT(min_contrast >= 0 && min_modulation >= 0, "decode floors must be >= 0");
}

long DecodedView::Valid() const { return static_cast<long>(cv::countNonZero(flags == 0)); }

namespace {

constexpr int kHarmonics = 3;  // fitted per pixel; the rest of the signal is noise

// Frame indices of one axis's codes.
struct AxisFrames {
  bool present = false;
  std::vector<std::pair<int, int>> gray;  // (frame, inverse frame), index = bit
  std::vector<int> phase;                 // by step
  int harmonics = 1;                      // fitted: up to kHarmonics while N - 2h - 1 >= 2
  std::vector<float> cos_kn, sin_kn;      // [k * N + n]
};

AxisFrames Collect(const PatternSet& s, Axis axis) {
  AxisFrames a;
  const int N = s.options.phase_steps;
  a.gray.assign(s.GrayBits(axis), {-1, -1});
  a.phase.assign(N, -1);
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto& f = s.frames[i];
    if (f.axis != axis) continue;
    if (f.kind == PatternKind::kGray) (f.inverse ? a.gray[f.bit].second : a.gray[f.bit].first) = int(i);
    if (f.kind == PatternKind::kPhase) a.phase[f.step] = int(i);
    a.present = a.present || f.kind == PatternKind::kGray;
  }
  while (a.harmonics < kHarmonics && N - 2 * (a.harmonics + 1) - 1 >= 2) ++a.harmonics;
  for (int k = 1; k <= kHarmonics; ++k)
    for (int n = 0; n < N; ++n) {
      const double t = 2 * std::numbers::pi * k * n / N;
      a.cos_kn.push_back(float(std::cos(t)));
      a.sin_kn.push_back(float(std::sin(t)));
    }
  return a;
}

void LoadFrameRow(const cv::Mat& m, int y, float* out) {
  if (m.depth() == CV_8U) {
    const std::uint8_t* p = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < m.cols; ++x) out[x] = float(p[x]);
  } else {
    const std::uint16_t* p = m.ptr<std::uint16_t>(y);
    for (int x = 0; x < m.cols; ++x) out[x] = float(p[x]);
  }
}

// What pass 1 keeps per pixel of one axis.
struct AxisStats {
  cv::Mat code;      // CV_32S Gray code bits
  cv::Mat d;         // CV_32FC3 the three smallest |frame - inverse|, ascending
  cv::Mat dbits;     // CV_8UC3 their bits
  cv::Mat c, s;      // CV_32F first Fourier coefficient
  cv::Mat resvar;    // CV_32F residual variance per sample after the fitted harmonics
  cv::Mat saturated; // CV_8U a phase frame at full scale
  explicit AxisStats(cv::Size sz)
      : code(sz, CV_32S), d(sz, CV_32FC3), dbits(sz, CV_8UC3), c(sz, CV_32F), s(sz, CV_32F), resvar(sz, CV_32F),
        saturated(sz, CV_8U) {}
};

struct Scratch {
  std::vector<float> a, b, sum, sum2;
  std::vector<float> ck[kHarmonics], sk[kHarmonics];
  explicit Scratch(int w) : a(w), b(w), sum(w), sum2(w) {
    for (int k = 0; k < kHarmonics; ++k) {
      ck[k].resize(w);
      sk[k].resize(w);
    }
  }
};

// Pass 1 for one row: read each frame of the axis once.
void AccumulateRow(const AxisFrames& af, int N, const std::vector<cv::Mat>& frames, int y, float max_level, Scratch& r,
                   AxisStats& st) {
  const int W = frames[0].cols;
  std::int32_t* code = st.code.ptr<std::int32_t>(y);
  cv::Vec3f* dm = st.d.ptr<cv::Vec3f>(y);
  cv::Vec3b* db = st.dbits.ptr<cv::Vec3b>(y);
  std::uint8_t* sat = st.saturated.ptr<std::uint8_t>(y);
  const float inf = std::numeric_limits<float>::infinity();
  for (int x = 0; x < W; ++x) {
    code[x] = 0;
    dm[x] = cv::Vec3f(inf, inf, inf);
    db[x] = cv::Vec3b(0, 0, 0);
    sat[x] = 0;
  }
  for (std::size_t bit = 0; bit < af.gray.size(); ++bit) {
    LoadFrameRow(frames[af.gray[bit].first], y, r.a.data());
    LoadFrameRow(frames[af.gray[bit].second], y, r.b.data());
    for (int x = 0; x < W; ++x) {
      const float d = r.a[x] - r.b[x], ad = std::abs(d);
      code[x] |= std::int32_t(d > 0) << bit;
      if (ad < dm[x][2]) {  // insert into the three smallest
        int k = 2;
        while (k > 0 && ad < dm[x][k - 1]) {
          dm[x][k] = dm[x][k - 1];
          db[x][k] = db[x][k - 1];
          --k;
        }
        dm[x][k] = ad;
        db[x][k] = std::uint8_t(bit);
      }
    }
  }
  std::fill(r.sum.begin(), r.sum.end(), 0.f);
  std::fill(r.sum2.begin(), r.sum2.end(), 0.f);
  for (int k = 0; k < af.harmonics; ++k) {
    std::fill(r.ck[k].begin(), r.ck[k].end(), 0.f);
    std::fill(r.sk[k].begin(), r.sk[k].end(), 0.f);
  }
  for (int n = 0; n < N; ++n) {
    LoadFrameRow(frames[af.phase[n]], y, r.a.data());
    for (int x = 0; x < W; ++x) {
      r.sum[x] += r.a[x];
      r.sum2[x] += r.a[x] * r.a[x];
      sat[x] |= r.a[x] >= max_level;
    }
    for (int k = 0; k < af.harmonics; ++k) {
      const float cn = af.cos_kn[k * N + n], sn = af.sin_kn[k * N + n];
      float* ck = r.ck[k].data();
      float* sk = r.sk[k].data();
      for (int x = 0; x < W; ++x) {
        ck[x] += r.a[x] * cn;
        sk[x] += r.a[x] * sn;
      }
    }
  }
  float* c = st.c.ptr<float>(y);
  float* s = st.s.ptr<float>(y);
  float* rv = st.resvar.ptr<float>(y);
  const int dof = N - 2 * af.harmonics - 1;
  for (int x = 0; x < W; ++x) {
    c[x] = r.ck[0][x];
    s[x] = r.sk[0][x];
    // The fit is orthogonal: sum I^2 = N A^2 + (2/N) sum_k |F_k|^2 + residual.
    double fitted = double(r.sum[x]) * r.sum[x] / N;
    for (int k = 0; k < af.harmonics; ++k) fitted += 2.0 / N * (double(r.ck[k][x]) * r.ck[k][x] + double(r.sk[k][x]) * r.sk[k][x]);
    rv[x] = float(std::max(0.0, (r.sum2[x] - fitted) / dof));
  }
}

// Pooled noise of the view: the median residual variance of well-lit pixels, corrected
// for the median of a chi-square with `dof` degrees of freedom.
double EstimateNoise(const AxisStats& st, const cv::Mat& contrast, float floor, int dof) {
  std::vector<float> v;
  for (int y = 0; y < contrast.rows; y += 2)
    for (int x = 0; x < contrast.cols; x += 2)
      if (contrast.at<float>(y, x) >= floor && !st.saturated.at<std::uint8_t>(y, x)) v.push_back(st.resvar.at<float>(y, x));
  if (v.size() < 100) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double nu = dof, median_ratio = std::pow(1 - 2 / (9 * nu), 3);
  return std::sqrt(v[v.size() / 2] / median_ratio);
}

// Pass 2 for one axis: thresholds, Gray to binary, unwrapping.
void Resolve(const PatternSet& set, const AxisFrames& af, const AxisStats& st, double noise,
             double scale, const DecodeOptions& o, int extent, cv::Mat& out, cv::Mat* modulation, cv::Mat* sigma_px,
             cv::Mat& flags) {
  const int N = set.options.phase_steps;
  const double P = set.options.phase_period_px;
  const int cell = 1 << set.options.gray_cell_log2;
  const int dof = N - 2 * af.harmonics - 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  tbb::parallel_for(0, out.rows, [&](int y) {
    for (int x = 0; x < out.cols; ++x) {
      std::uint8_t& f = flags.at<std::uint8_t>(y, x);
      float& result = out.at<float>(y, x);
      result = nan;
      if (f & kDecodeShadow) continue;
      const double c = st.c.at<float>(y, x), s = st.s.at<float>(y, x);
      const double B = 2.0 / N * std::hypot(c, s);
      // This pixel's noise: its own residual, shrunk toward the view's (a few dof each).
      const double sigma = std::sqrt((dof * st.resvar.at<float>(y, x) + 2 * dof * noise * noise) / (3 * dof));
      const double sig_u = B > 0 ? P / (2 * std::numbers::pi) * std::sqrt(2.0 / N) * sigma / B : 1e9;
      if (modulation) modulation->at<float>(y, x) = float(B / scale);
      if (sigma_px) sigma_px->at<float>(y, x) = float(sig_u);
      std::uint8_t bad = 0;
      if (st.saturated.at<std::uint8_t>(y, x)) bad |= kDecodeSaturated;
      if (B < o.min_modulation * scale || sig_u > o.max_sigma_px) bad |= kDecodeLowModulation;
      const double sigma_d = std::sqrt(2.0) * sigma, certain = o.bit_sigmas * sigma_d;
      const cv::Vec3f dm = st.d.at<cv::Vec3f>(y, x);
      const cv::Vec3b db = st.dbits.at<cv::Vec3b>(y, x);
      if (dm[2] < certain) bad |= kDecodeAmbiguous;  // three or more uncertain bits
      if (bad) {
        f |= bad;
        continue;
      }
      // The Gray code read as is, or with one or both of its two least certain bits
      // flipped; the phase picks the reading it agrees with. A flip costs
      // (|d| / sigma_d)^2, the log-likelihood of the sign being wrong.
      double u_wrapped = std::atan2(s, c) / (2 * std::numbers::pi) * P;
      if (u_wrapped < 0) u_wrapped += P;
      const std::uint32_t code = std::uint32_t(st.code.at<std::int32_t>(y, x));
      double best_u = 0, best_cost = 1e300, rival_cost = 1e300;
      const int n_uncertain = (dm[0] < certain) + (dm[1] < certain);
      for (int flips = 0; flips < (1 << n_uncertain); ++flips) {
        std::uint32_t q = code;
        double cost = 0;
        for (int k = 0; k < n_uncertain; ++k)
          if (flips & (1 << k)) {
            q ^= 1u << db[k];
            cost += (dm[k] / sigma_d) * (dm[k] / sigma_d);
          }
        for (std::uint32_t shift = 1; shift < 32; shift <<= 1) q ^= q >> shift;  // Gray to binary
        const double u_gray = double(q) * cell + (cell - 1) * 0.5;
        const double u = u_wrapped + P * std::round((u_gray - u_wrapped) / P);
        // Within the cell, or one cell beyond it where a stripe edge blurred a bit.
        if (std::abs(u - u_gray) > 1.5 * cell + 0.5) continue;
        if (cost < best_cost) {
          if (std::abs(u - best_u) > 1) rival_cost = best_cost;
          best_cost = cost;
          best_u = u;
        } else if (std::abs(u - best_u) > 1) {
          rival_cost = std::min(rival_cost, cost);
        }
      }
      // No reading agrees with the phase, or two different ones nearly equally well.
      if (best_cost > 1e299 || rival_cost - best_cost < 2 * o.bit_sigmas) {
        f |= kDecodeAmbiguous;
        continue;
      }
      const double u = best_u;
      if (!(u >= -0.5 && u <= extent - 0.5)) {
        f |= kDecodeOutside;
        continue;
      }
      result = float(u);
    }
  });
}

}  // namespace

DecodedView Decode(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const DecodeOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(frames.size() == set.frames.size(), "decode: ", frames.size(), " frames for a sequence of ",
                    set.frames.size());
  SHERD_CHECK_INPUT(bits >= 8 && bits <= 16, "decode: camera depth must be 8..16 bits");
  const cv::Size size = frames[0].size();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    SHERD_CHECK_INPUT(frames[i].size() == size, "decode: frame ", i, " is ", frames[i].cols, "x", frames[i].rows,
                      ", frame 0 is ", size.width, "x", size.height);
    SHERD_CHECK_INPUT(frames[i].type() == CV_8U || frames[i].type() == CV_16U, "decode: frame ", i,
                      " must be 8- or 16-bit greyscale");
    SHERD_CHECK_INPUT(frames[i].type() == frames[0].type(), "decode: frame ", i, " has another pixel type than frame 0");
  }
  SHERD_CHECK_INPUT(frames[0].depth() == CV_16U || bits == 8, "decode: 8-bit frames from a ", bits, "-bit camera");
  int white = -1, black = -1;
  for (std::size_t i = 0; i < set.frames.size(); ++i) {
    if (set.frames[i].kind == PatternKind::kWhite) white = int(i);
    if (set.frames[i].kind == PatternKind::kBlack) black = int(i);
  }
  SHERD_CHECK_INPUT(white >= 0 && black >= 0, "decode: the sequence needs a white and a black frame");
  const AxisFrames cols = Collect(set, Axis::kColumn), rows = Collect(set, Axis::kRow);
  const double scale = double((1u << bits) - 1) / 255.0;  // floors are in 8-bit levels
  const float max_level = float((1u << bits) - 1) - 0.5f;
  const int N = set.options.phase_steps;

  // Pass 1: every frame read once, row by row.
  cv::Mat contrast(size, CV_32F);
  std::optional<AxisStats> cs, rs;
  if (cols.present) cs.emplace(size);
  if (rows.present) rs.emplace(size);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height, 8), [&](const tbb::blocked_range<int>& range) {
    Scratch r(size.width);
    std::vector<float> wv(size.width), kv(size.width);
    for (int y = range.begin(); y < range.end(); ++y) {
      LoadFrameRow(frames[white], y, wv.data());
      LoadFrameRow(frames[black], y, kv.data());
      float* c = contrast.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) c[x] = wv[x] - kv[x];
      if (cs) AccumulateRow(cols, N, frames, y, max_level, r, *cs);
      if (rs) AccumulateRow(rows, N, frames, y, max_level, r, *rs);
    }
  });

  DecodedView d;
  d.width = size.width;
  d.height = size.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  d.u = cv::Mat(size, CV_32F, cv::Scalar(nan));
  d.v = cv::Mat(size, CV_32F, cv::Scalar(nan));
  d.modulation = cv::Mat(size, CV_32F, cv::Scalar(0));
  d.sigma_px = cv::Mat(size, CV_32F, cv::Scalar(nan));
  d.flags = cv::Mat(size, CV_8U, cv::Scalar(0));
  const float min_contrast = float(o.min_contrast * scale);
  d.flags.setTo(kDecodeShadow, contrast < min_contrast);
  const AxisStats& main = cs ? *cs : *rs;
  const AxisFrames& main_frames = cs ? cols : rows;
  const double noise = std::max(EstimateNoise(main, contrast, 8 * min_contrast, N - 2 * main_frames.harmonics - 1), 0.05 * scale);
  d.noise = noise / scale;
  if (cs) Resolve(set, cols, *cs, noise, scale, o, set.options.width, d.u, &d.modulation, &d.sigma_px, d.flags);
  if (rs) {
    Resolve(set, rows, *rs, noise, scale, o, set.options.height, d.v, cs ? nullptr : &d.modulation,
            cs ? nullptr : &d.sigma_px, d.flags);
    // A pixel is decoded only if every captured axis decoded.
    d.u.setTo(nan, d.flags != 0);
    d.v.setTo(nan, d.flags != 0);
  }
  return d;
}

}  // namespace sherd
