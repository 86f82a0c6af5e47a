// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/decode.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/base/error.h"
#include "common/base/vector_clones.h"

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

// atan2 to ~2e-6 rad (1e-6 of a period at the default 8 px: far below the noise) at a
// fraction of libm's cost: octant reduction and an odd minimax polynomial on [0, 1]. In
// float and without branches, so a row's worth vectorises.
inline float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(std::max(ax, ay), 1e-30f), mn = std::min(ax, ay);
  const float a = mn / mx, s = a * a;
  float r =
      ((((-0.0117212f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s - 0.33262347f) * s + 0.99997726f;
  r *= a;
  // Both sides of each choice computed, then selected: a select, not a branch.
  const float r_octant = float(std::numbers::pi / 2) - r;
  r = ay > ax ? r_octant : r;
  const float r_half = float(std::numbers::pi) - r;
  r = x < 0 ? r_half : r;
  const float r_negative = -r;
  return y < 0 ? r_negative : r;
}

struct Scratch {
  std::vector<float> a, c, s, maxv, sum, sum2, d1, d2, d3, amp, wrapped, plain_u;
  std::vector<std::uint32_t> code;
  std::vector<std::uint8_t> plain_state;
  std::vector<float> ck[kHarmonics], sk[kHarmonics];
  explicit Scratch(int w)
      : a(w), c(w), s(w), maxv(w), sum(w), sum2(w), d1(w), d2(w), d3(w), amp(w), wrapped(w), plain_u(w), code(w),
        plain_state(w) {
    for (int k = 0; k < kHarmonics; ++k) {
      ck[k].resize(w);
      sk[k].resize(w);
    }
  }
};

// One Gray bit into a row: the three smallest |frame - inverse| by a min/max network
// on keys |d| * 16 + bit. Frames hold integers, so the keys are exact floats that carry
// their bit along, and the loop has no branches and vectorises. It reads the frames' own
// pixels: a converted copy of the row would cost a store and a load per pixel and frame.
template <typename T>
inline void GrayStep(int W, const T* __restrict pa, const T* __restrict pb, float* __restrict d1, float* __restrict d2,
                     float* __restrict d3, std::uint32_t* __restrict code, std::size_t bit) {
  const float fb = float(bit);
  const std::uint32_t mask = 1u << bit;
  for (int x = 0; x < W; ++x) {
    const float d = float(pa[x]) - float(pb[x]), key = std::abs(d) * 16 + fb;
    code[x] += d > 0 ? mask : 0u;
    const float v1 = d1[x], v2 = d2[x], v3 = d3[x];
    d3[x] = std::min(v3, std::max(v2, key));
    d2[x] = std::min(v2, std::max(v1, key));
    d1[x] = std::min(v1, key);
  }
}

// Gray bits of one row: the code and the keys of the three least certain bits.
template <typename T>
inline void GrayRowT(const AxisFrames& af, const std::vector<cv::Mat>& frames, int y, Scratch& r) {
  const int W = frames[0].cols;
  const float inf = std::numeric_limits<float>::infinity();
  std::fill(r.code.begin(), r.code.end(), 0u);
  std::fill(r.d1.begin(), r.d1.end(), inf);
  std::fill(r.d2.begin(), r.d2.end(), inf);
  std::fill(r.d3.begin(), r.d3.end(), inf);
  for (std::size_t bit = 0; bit < af.gray.size(); ++bit)
    GrayStep(W, frames[af.gray[bit].first].ptr<T>(y), frames[af.gray[bit].second].ptr<T>(y), r.d1.data(), r.d2.data(),
             r.d3.data(), r.code.data(), bit);
}

// The fundamental of the phase samples of one row, and the largest sample.
template <typename T>
inline void PhaseRowT(const AxisFrames& af, int N, const std::vector<cv::Mat>& frames, int y, Scratch& r) {
  const int W = frames[0].cols;
  std::fill(r.c.begin(), r.c.end(), 0.f);
  std::fill(r.s.begin(), r.s.end(), 0.f);
  std::fill(r.maxv.begin(), r.maxv.end(), 0.f);
  float* __restrict c = r.c.data();
  float* __restrict s = r.s.data();
  float* __restrict m = r.maxv.data();
  for (int n = 0; n < N; ++n) {
    const T* __restrict a = frames[af.phase[n]].ptr<T>(y);
    const float cn = af.cos_kn[n], sn = af.sin_kn[n];
    for (int x = 0; x < W; ++x) {
      const float v = float(a[x]);
      c[x] += v * cn;
      s[x] += v * sn;
      m[x] = std::max(m[x], v);
    }
  }
}

SHERD_VECTOR_CLONES void GrayRow8(const AxisFrames& af, const std::vector<cv::Mat>& frames, int y, Scratch& r) {
  GrayRowT<std::uint8_t>(af, frames, y, r);
}
SHERD_VECTOR_CLONES void GrayRow16(const AxisFrames& af, const std::vector<cv::Mat>& frames, int y, Scratch& r) {
  GrayRowT<std::uint16_t>(af, frames, y, r);
}
SHERD_VECTOR_CLONES void PhaseRow8(const AxisFrames& af, int N, const std::vector<cv::Mat>& frames, int y, Scratch& r) {
  PhaseRowT<std::uint8_t>(af, N, frames, y, r);
}
SHERD_VECTOR_CLONES void PhaseRow16(const AxisFrames& af, int N, const std::vector<cv::Mat>& frames, int y,
                                    Scratch& r) {
  PhaseRowT<std::uint16_t>(af, N, frames, y, r);
}

// One sampled row's residual variances (EstimateNoise), appended to `v`.
SHERD_VECTOR_CLONES void NoiseRow(const AxisFrames& af, int N, const std::vector<cv::Mat>& frames, const cv::Mat& white,
                                  const cv::Mat& black, float floor, float max_level, int y, Scratch& r,
                                  std::vector<float>* v) {
  const int W = frames[0].cols;
  const int dof = N - 2 * af.harmonics - 1;
  std::fill(r.sum.begin(), r.sum.end(), 0.f);
  std::fill(r.sum2.begin(), r.sum2.end(), 0.f);
  std::fill(r.maxv.begin(), r.maxv.end(), 0.f);
  for (int k = 0; k < af.harmonics; ++k) {
    std::fill(r.ck[k].begin(), r.ck[k].end(), 0.f);
    std::fill(r.sk[k].begin(), r.sk[k].end(), 0.f);
  }
  for (int n = 0; n < N; ++n) {
    LoadFrameRow(frames[af.phase[n]], y, r.a.data());
    for (int x = 0; x < W; ++x) {
      r.sum[x] += r.a[x];
      r.sum2[x] += r.a[x] * r.a[x];
      r.maxv[x] = std::max(r.maxv[x], r.a[x]);
    }
    for (int k = 0; k < af.harmonics; ++k) {
      const float cn = af.cos_kn[k * N + n], sn = af.sin_kn[k * N + n];
      for (int x = 0; x < W; ++x) {
        r.ck[k][x] += r.a[x] * cn;
        r.sk[k][x] += r.a[x] * sn;
      }
    }
  }
  LoadFrameRow(white, y, r.d1.data());
  LoadFrameRow(black, y, r.d2.data());
  for (int x = 0; x < W; ++x) {
    if (r.d1[x] - r.d2[x] < floor || r.maxv[x] >= max_level) continue;
    // The fit is orthogonal: sum I^2 = N A^2 + (2/N) sum_k |F_k|^2 + residual.
    double fitted = double(r.sum[x]) * r.sum[x] / N;
    for (int k = 0; k < af.harmonics; ++k)
      fitted += 2.0 / N * (double(r.ck[k][x]) * r.ck[k][x] + double(r.sk[k][x]) * r.sk[k][x]);
    v->push_back(float(std::max(0.0, (r.sum2[x] - fitted) / dof)));
  }
}

// The camera's noise, from a sample of rows: the residual of each pixel's phase samples
// after fitting `harmonics` harmonics (the projector's response bends the sinusoid), pooled
// as the median over well-lit pixels and corrected for the median of a chi-square. The rows
// are read in parallel: serial, this pass was a tenth of the decoder's time.
double EstimateNoise(const AxisFrames& af, int N, const std::vector<cv::Mat>& frames, const cv::Mat& white,
                     const cv::Mat& black, float floor, float max_level) {
  const int step = 8, n_rows = (frames[0].rows - step / 2 + step - 1) / step;
  std::vector<std::vector<float>> per_row(std::size_t(std::max(n_rows, 0)));
  tbb::parallel_for(tbb::blocked_range<int>(0, n_rows, 4), [&](const tbb::blocked_range<int>& range) {
    Scratch r(frames[0].cols);
    for (int i = range.begin(); i < range.end(); ++i)
      NoiseRow(af, N, frames, white, black, floor, max_level, step / 2 + i * step, r, &per_row[std::size_t(i)]);
  });
  std::vector<float> v;
  for (const auto& row : per_row) v.insert(v.end(), row.begin(), row.end());
  if (v.size() < 100) return 0;
  // The median's value does not depend on the order the rows were gathered in.
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double nu = N - 2 * af.harmonics - 1, median_ratio = std::pow(1 - 2 / (9 * nu), 3);
  return std::sqrt(v[v.size() / 2] / median_ratio);
}

// The arithmetic every pixel needs, branch-free in float so it vectorises: the
// fundamental's amplitude and the wrapped phase in projector pixels.
SHERD_VECTOR_CLONES void AmplitudeAndPhase(int W, float amp_scale, float period, Scratch& r) {
  const float to_px = period / float(2 * std::numbers::pi);
  const float* __restrict c = r.c.data();
  const float* __restrict s = r.s.data();
  float* __restrict amp = r.amp.data();
  float* __restrict wrapped = r.wrapped.data();
  for (int x = 0; x < W; ++x) {
    amp[x] = amp_scale * std::sqrt(c[x] * c[x] + s[x] * s[x]);
    const float w = FastAtan2(s[x], c[x]) * to_px, w_up = w + period;
    wrapped[x] = w < 0 ? w_up : w;
  }
}

// A Gray code (in cells) as a projector coordinate: the cell's centre, and the position
// nearest it that has the pixel's wrapped phase. Branch-free, so a row's worth vectorises.
struct Reading {
  double u_gray, u;
};
inline Reading Unwrap(std::uint32_t gray, double wrapped, int cell, double P) {
  std::uint32_t q = gray;
  q ^= q >> 1, q ^= q >> 2, q ^= q >> 4, q ^= q >> 8, q ^= q >> 16;  // Gray to binary
  const double u_gray = double(q) * cell + (cell - 1) * 0.5;
  return {u_gray, wrapped + P * std::round((u_gray - wrapped) / P)};
}
// The phase within the Gray code's cell, or one cell beyond it where a stripe edge blurred a bit.
inline bool Agrees(const Reading& r, int cell) { return std::abs(r.u - r.u_gray) <= 1.5 * cell + 0.5; }
inline bool Inside(double u, int extent) { return u >= -0.5 && u <= extent - 0.5; }

// The Gray code read as is, unwrapped by the phase, for every pixel of a row: what a pixel
// with no uncertain bit decodes to, computed without branches so it vectorises (the flips
// of uncertain bits are ResolveRow's, pixel by pixel). State 0: the reading; 1: the phase
// disagrees with it by more than a cell and a half; 2: outside the projector.
SHERD_VECTOR_CLONES void PlainReading(int W, int cell, double P, int extent, Scratch& r) {
  const std::uint32_t* __restrict code = r.code.data();
  const float* __restrict wrapped = r.wrapped.data();
  float* __restrict plain_u = r.plain_u.data();
  std::uint8_t* __restrict state = r.plain_state.data();
  for (int x = 0; x < W; ++x) {
    const Reading reading = Unwrap(code[x], wrapped[x], cell, P);
    plain_u[x] = float(reading.u);
    state[x] = Agrees(reading, cell) ? (Inside(reading.u, extent) ? 0 : 2) : 1;
  }
}

// One row of one axis: thresholds, the Gray reading the phase agrees with, unwrapping.
// (Cloned too: the AVX2 clone rounds in registers where the baseline calls libm.)
SHERD_VECTOR_CLONES void ResolveRow(const PatternSet& set, Scratch& r, const float* contrast, double noise,
                                    double scale, float max_level, const DecodeOptions& o, int extent, float* out,
                                    float* modulation, float* sigma_px, std::uint8_t* flags, int W) {
  const int N = set.options.phase_steps;
  const double P = set.options.phase_period_px;
  const int cell = 1 << set.options.gray_cell_log2;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double sigma_d = std::sqrt(2.0) * noise, certain = o.bit_sigmas * sigma_d;
  const double sig_u_scale = P / (2 * std::numbers::pi) * std::sqrt(2.0 / N) * noise;
  const double min_mod = o.min_modulation * scale, min_contrast = o.min_contrast * scale;
  AmplitudeAndPhase(W, 2.0f / float(N), float(P), r);
  PlainReading(W, cell, P, extent, r);
  for (int x = 0; x < W; ++x) {
    out[x] = nan;
    if (contrast[x] < min_contrast) {
      flags[x] |= kDecodeShadow;
      continue;
    }
    const double B = r.amp[x];
    const double sig_u = B > 0 ? sig_u_scale / B : 1e9;
    if (modulation) modulation[x] = float(B / scale);
    if (sigma_px) sigma_px[x] = float(sig_u);
    std::uint8_t bad = 0;
    if (r.maxv[x] >= max_level) bad |= kDecodeSaturated;
    if (B < min_mod || sig_u > o.max_sigma_px) bad |= kDecodeLowModulation;
    if (std::floor(r.d3[x] / 16) < certain) bad |= kDecodeAmbiguous;  // three or more uncertain bits
    if (bad) {
      flags[x] |= bad;
      continue;
    }
    // The Gray code read as is, or with one or both of its two least certain bits
    // flipped; the phase picks the reading it agrees with. A flip costs (|d| / sigma_d)^2,
    // the log-likelihood of that bit's sign being wrong.
    const double u_wrapped = r.wrapped[x];
    const float dm[2] = {std::floor(r.d1[x] / 16), std::floor(r.d2[x] / 16)};
    const int db[2] = {int(r.d1[x]) & 15, int(r.d2[x]) & 15};
    const int n_uncertain = (dm[0] < certain) + (dm[1] < certain);
    if (n_uncertain == 0) {  // one reading, and no rival: PlainReading's
      const std::uint8_t state = r.plain_state[x];
      if (state) flags[x] |= state == 1 ? kDecodeAmbiguous : kDecodeOutside;
      else out[x] = r.plain_u[x];
      continue;
    }
    double best_u = 0, best_cost = 1e300, rival_cost = 1e300;
    for (int flips = 0; flips < (1 << n_uncertain); ++flips) {
      std::uint32_t q = r.code[x];
      double cost = 0;
      for (int k = 0; k < n_uncertain; ++k)
        if (flips & (1 << k)) {
          q ^= 1u << db[k];
          cost += (dm[k] / sigma_d) * (dm[k] / sigma_d);
        }
      const Reading reading = Unwrap(q, u_wrapped, cell, P);
      if (!Agrees(reading, cell)) continue;
      const double u = reading.u;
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
      flags[x] |= kDecodeAmbiguous;
      continue;
    }
    if (!Inside(best_u, extent)) {
      flags[x] |= kDecodeOutside;
      continue;
    }
    out[x] = float(best_u);
  }
}

}  // namespace

void Decode(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const DecodeOptions& o,
            DecodedView* out) {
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
    SHERD_CHECK_INPUT(frames[i].type() == frames[0].type(), "decode: frame ", i,
                      " has another pixel type than frame 0");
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
  const AxisFrames& main_axis = cols.present ? cols : rows;
  // The noise first, from a sample of rows; then one fused pass over every frame.
  const double noise = std::max(
      EstimateNoise(main_axis, N, frames, frames[white], frames[black], float(8 * o.min_contrast * scale), max_level),
      0.05 * scale);

  DecodedView& d = *out;
  d.width = size.width;
  d.height = size.height;
  d.noise = noise / scale;
  d.rows = rows.present;
  // create() keeps the buffers of a previous view of the same size: no page faults per view.
  d.u.create(size, CV_32F);
  d.v.create(size, CV_32F);
  d.modulation.create(size, CV_32F);
  d.contrast.create(size, CV_32F);
  d.sigma_px.create(size, CV_32F);
  d.flags.create(size, CV_8U);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const bool eight_bit = frames[0].depth() == CV_8U;
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height, 4), [&](const tbb::blocked_range<int>& range) {
    Scratch r(size.width);
    std::vector<float> wv(size.width), kv(size.width), contrast(size.width);
    for (int y = range.begin(); y < range.end(); ++y) {
      LoadFrameRow(frames[white], y, wv.data());
      LoadFrameRow(frames[black], y, kv.data());
      float* con = d.contrast.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) contrast[x] = wv[x] - kv[x], con[x] = float(contrast[x] / scale);
      std::uint8_t* flags = d.flags.ptr<std::uint8_t>(y);
      float* u = d.u.ptr<float>(y);
      float* v = d.v.ptr<float>(y);
      float* mod = d.modulation.ptr<float>(y);
      float* sig = d.sigma_px.ptr<float>(y);
      std::fill(flags, flags + size.width, 0);
      std::fill(mod, mod + size.width, 0.f);
      std::fill(sig, sig + size.width, nan);
      std::fill(u, u + size.width, nan);
      std::fill(v, v + size.width, nan);
      if (cols.present) {
        eight_bit ? GrayRow8(cols, frames, y, r) : GrayRow16(cols, frames, y, r);
        eight_bit ? PhaseRow8(cols, N, frames, y, r) : PhaseRow16(cols, N, frames, y, r);
        ResolveRow(set, r, contrast.data(), noise, scale, max_level, o, set.options.width, u, mod, sig, flags,
                   size.width);
      }
      if (rows.present) {
        eight_bit ? GrayRow8(rows, frames, y, r) : GrayRow16(rows, frames, y, r);
        eight_bit ? PhaseRow8(rows, N, frames, y, r) : PhaseRow16(rows, N, frames, y, r);
        ResolveRow(set, r, contrast.data(), noise, scale, max_level, o, set.options.height, v,
                   cols.present ? nullptr : mod, cols.present ? nullptr : sig, flags, size.width);
        for (int x = 0; x < size.width; ++x)  // decoded only if every captured axis decoded
          if (flags[x]) u[x] = v[x] = nan;
      }
    }
  });
}

DecodedView Decode(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const DecodeOptions& o) {
  DecodedView d;
  Decode(set, frames, bits, o, &d);
  return d;
}

}  // namespace sherd
