// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/sequence_decode.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/base/error.h"
#include "common/sl/sequence_internal.h"

namespace sherd {

void SequenceDecodeOptions::Check() const {
  decode.Check();
  SHERD_CHECK_INPUT(max_edge_span_px >= 2 && max_edge_span_px <= 4096, "max_edge_span_px must be 2..4096");
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kTwoPi = 2 * std::numbers::pi;

struct Context {
  const Sequence& s;
  const SequencePlan& plan;
  const SequenceDecodeOptions& o;
  float scale = 1;  // grey levels per 8-bit level
  float full = 255;
  float sigma = 1;  // camera noise, grey levels of the frames
};

struct PhaseFit {
  float offset = 0, amplitude = 0, x = 0;  // x in [0, period)
  float theta = 0;                          // radians, [0, 2 pi)
};

PhaseFit FitPhase(const PhaseGroup& g, const float* I) {
  float b0 = 0, b1 = 0, b2 = 0;
  for (std::size_t i = 0; i < g.frames.size(); ++i) {
    const float v = I[g.frames[i]];
    b0 += v, b1 += v * g.cos_phi[i], b2 += v * g.minus_sin_phi[i];
  }
  const cv::Vec3d acs = g.solve * cv::Vec3d(b0, b1, b2);
  double theta = std::atan2(acs[2], acs[1]);
  if (theta < 0) theta += kTwoPi;
  return {float(acs[0]), float(std::sqrt(acs[1] * acs[1] + acs[2] * acs[2])), float(theta / kTwoPi * g.period_px),
          float(theta)};
}

struct Levels {
  float threshold = kNaN, contrast = kNaN;  // NaN: nothing thresholds single-ended bits
};

struct AxisResult {
  float x = kNaN, sigma = 0, modulation = 0;
  int cell = -1;
  std::uint8_t flags = kDecodeValid;
};

// The signed evidence of one bit: against its inverse, or the mid-level.
float BitSignal(std::pair<int, int> frames, const float* I, float threshold) {
  if (frames.first >= 0 && frames.second >= 0) return I[frames.first] - I[frames.second];
  return frames.first >= 0 ? I[frames.first] - threshold : threshold - I[frames.second];
}

// The code's cell, and the count of bits too close to call (a stripe edge is one).
void ReadCode(const Context& c, const AxisPlan& a, const float* I, const Levels& lv, AxisResult* r) {
  unsigned code = 0;
  int uncertain = 0;
  float strongest = 0;
  const float tolerance = float(c.o.decode.bit_sigmas * c.sigma * std::sqrt(2.0));
  for (int b = 0; b < int(a.bits.size()); ++b) {
    const float d = BitSignal(a.bits[b], I, lv.threshold);
    code |= d > 0 ? 1u << b : 0u;
    uncertain += std::abs(d) < tolerance;
    strongest = std::max(strongest, std::abs(d));
  }
  if (!a.binary)
    for (unsigned shift = 1; shift < 32; shift <<= 1) code ^= code >> shift;  // Gray to binary
  r->cell = int(code);
  r->modulation = strongest / 2;
  if (std::isnan(lv.contrast) && strongest < c.o.decode.min_contrast * c.scale) r->flags |= kDecodeShadow;
  if (uncertain >= 2) r->flags |= kDecodeAmbiguous;
}

// The predicted error (1 sigma) of a fit's phase, radians: sqrt(2/N) sigma/B.
double ThetaSigma(const Context& c, const PhaseGroup& g, const PhaseFit& fit) {
  return std::sqrt(2.0 / double(g.frames.size())) * c.sigma / std::max(double(fit.amplitude), 1e-9);
}

// A level's position within its period and its predicted error, both in projector pixels:
// a beat's phase is the weighted sum of its periods' phases, and so is its variance.
std::pair<double, double> LevelAt(const UnwrapLevel& l, const PhaseFit* fits, const double* theta_sigma) {
  double theta = 0, var = 0;
  for (auto [g, w] : l.terms) {
    const double s = theta_sigma[std::size_t(g)];
    theta += w * double(fits[std::size_t(g)].theta), var += w * w * s * s;
  }
  theta -= kTwoPi * std::floor(theta / kTwoPi);
  return {theta / kTwoPi * l.period_px, std::sqrt(var) / kTwoPi * l.period_px};
}

// Coarse to fine: each level's phase placed nearest the estimate so far. A level may
// only unwrap the next if its own error, with an allowance for what noise does not explain
// (a projector's response, blur), stays well inside half the next period; and the two must
// then agree within that error, or the pixel is ambiguous (mixed pixels at depth edges
// disagree between periods).
void Unwrap(const Context& c, const AxisPlan& a, const float* I, AxisResult* r) {
  std::array<PhaseFit, kMaxPeriods> fits;
  std::array<double, kMaxPeriods> theta_sigma;
  for (std::size_t g = 0; g < a.phases.size(); ++g)
    fits[g] = FitPhase(a.phases[g], I), theta_sigma[g] = ThetaSigma(c, a.phases[g], fits[g]);
  double estimate = a.HasCode() ? (r->cell + 0.5) * a.cell_px - 0.5 : kNaN;
  double tolerance = 0;  // of the estimate so far, phase levels only
  double sum = 0, weights = 0;  // the periods' own unwrapped positions, by inverse variance
  for (std::size_t k = 0; k < a.levels.size(); ++k) {
    const double p = a.levels[k].period_px;
    const auto [x, sigma] = LevelAt(a.levels[k], fits.data(), theta_sigma.data());
    if (std::isnan(estimate)) {
      estimate = x > p - 0.5 ? x - p : x;  // the first level covers the axis
    } else {
      const double unwrapped = x + std::round((estimate - x) / p) * p;
      const bool unsafe = tolerance > p / 2 || std::abs(unwrapped - estimate) > tolerance;
      if (k > 0 && unsafe && c.o.check_unwrapping)  // k = 0: the code's, checked below
        r->flags |= kDecodeAmbiguous;
      estimate = unwrapped;
    }
    tolerance = 3 * sigma + 0.002 * p;
    if (a.levels[k].terms.size() == 1) sum += estimate / (sigma * sigma), weights += 1 / (sigma * sigma);
  }
  // Several periods in a narrow band measure the same position about equally well.
  if (weights > 0) estimate = sum / weights;
  if (a.HasCode() && std::abs(estimate - ((r->cell + 0.5) * a.cell_px - 0.5)) > 1.5 * a.cell_px + 0.5)
    r->flags |= kDecodeAmbiguous;
  const PhaseFit& finest = fits[a.phases.size() - 1];
  r->x = float(estimate);
  r->modulation = finest.amplitude;
  r->sigma = float(1 / std::sqrt(weights));
  if (finest.amplitude < c.o.decode.min_modulation * c.scale || r->sigma > c.o.decode.max_sigma_px)
    r->flags |= kDecodeLowModulation;
  for (const PhaseGroup& g : a.phases)
    for (int f : g.frames)
      if (I[f] >= c.full) r->flags |= kDecodeSaturated;
}

AxisResult DecodeAxis(const Context& c, const AxisPlan& a, int extent, const float* I, const Levels& lv) {
  AxisResult r;
  if (a.HasCode()) ReadCode(c, a, I, lv, &r);
  if (!a.phases.empty()) {
    Unwrap(c, a, I, &r);
  } else {
    r.x = float((r.cell + 0.5) * a.cell_px - 0.5);
    r.sigma = float(a.cell_px / std::sqrt(12.0));  // until the stripe edges refine it
  }
  if (r.x < -0.5f || r.x > extent - 0.5f) r.flags |= kDecodeOutside;
  return r;
}

Levels PixelLevels(const Context& c, const float* I) {
  Levels lv;
  if (c.plan.white >= 0 && c.plan.black >= 0) {
    lv.threshold = 0.5f * (I[c.plan.white] + I[c.plan.black]);
    lv.contrast = I[c.plan.white] - I[c.plan.black];
    return lv;
  }
  for (const AxisPlan* a : {&c.plan.column, &c.plan.row})
    if (!a->phases.empty()) {
      const PhaseFit f = FitPhase(a->phases.front(), I);
      lv.threshold = f.offset;
      lv.contrast = 2 * f.amplitude;
      return lv;
    }
  return lv;
}

// The light the projector adds, for the colours: white - black; else the code bits against
// their inverses, the mean of those at least half the largest (coarse bits' stripes are wide,
// so no blur dims them, where a fine period's sinusoid loses amplitude to the lenses and the
// pixels; the largest alone would be biased up by the noise); else the coarsest sinusoid's,
// or a single-ended code's strongest, swing.
float ColourContrast(const Context& c, const float* I, const Levels& lv, float modulation) {
  if (c.plan.white >= 0 && c.plan.black >= 0) return lv.contrast;
  float diffs[64];
  int n = 0;
  float best = 0;
  for (const AxisPlan* a : {&c.plan.column, &c.plan.row})
    for (const auto& [frame, inverse] : a->bits)
      if (frame >= 0 && inverse >= 0 && n < 64) best = std::max(best, diffs[n++] = std::abs(I[frame] - I[inverse]));
  if (best > 0) {
    float sum = 0;
    int m = 0;
    for (int k = 0; k < n; ++k)
      if (diffs[k] >= 0.5f * best) sum += diffs[k], ++m;
    return sum / float(m);
  }
  return std::isnan(lv.contrast) ? 2 * modulation : lv.contrast;
}

struct Outputs {
  DecodedView* view = nullptr;
  cv::Mat column_cells, row_cells, threshold;  // for the stripe-edge pass
};

void DecodePixel(const Context& c, const float* I, int x, int y, Outputs* out) {
  DecodedView& v = *out->view;
  const Levels lv = PixelLevels(c, I);
  std::uint8_t flags = kDecodeValid;
  if (!std::isnan(lv.contrast) && lv.contrast < c.o.decode.min_contrast * c.scale) flags |= kDecodeShadow;
  if (!out->threshold.empty()) out->threshold.at<float>(y, x) = lv.threshold;
  float modulation = 0, sigma = 0;
  int cells[2] = {-1, -1};
  for (Axis axis : {Axis::kColumn, Axis::kRow}) {
    const AxisPlan& a = c.plan.Of(axis);
    if (!a.present) continue;
    const AxisResult r = DecodeAxis(c, a, c.s.Extent(axis), I, lv);
    flags |= r.flags;
    (axis == Axis::kColumn ? v.u : v.v).at<float>(y, x) = r.x;
    cells[axis == Axis::kColumn ? 0 : 1] = r.cell;
    if (axis == Axis::kColumn || !c.plan.column.present) modulation = r.modulation, sigma = r.sigma;
  }
  if (flags) v.u.at<float>(y, x) = v.v.at<float>(y, x) = kNaN;
  if (!out->column_cells.empty()) out->column_cells.at<int>(y, x) = flags ? -1 : cells[0];
  if (!out->row_cells.empty()) out->row_cells.at<int>(y, x) = flags ? -1 : cells[1];
  v.modulation.at<float>(y, x) = modulation / c.scale;
  v.contrast.at<float>(y, x) = ColourContrast(c, I, lv, modulation) / c.scale;
  v.sigma_px.at<float>(y, x) = sigma;
  v.flags.at<std::uint8_t>(y, x) = flags;
}

template <typename T>
void DecodeRows(const Context& c, const std::vector<cv::Mat>& frames, int y0, int y1, Outputs* out) {
  const std::size_t n = frames.size();
  std::vector<const T*> rows(n);
  std::vector<float> I(n);
  for (int y = y0; y < y1; ++y) {
    for (std::size_t k = 0; k < n; ++k) rows[k] = frames[k].ptr<T>(y);
    for (int x = 0; x < frames[0].cols; ++x) {
      for (std::size_t k = 0; k < n; ++k) I[k] = float(rows[k][x]);
      DecodePixel(c, I.data(), x, y, out);
    }
  }
}

void CheckFrames(const Sequence& s, const std::vector<cv::Mat>& frames, int bits) {
  SHERD_CHECK_INPUT(frames.size() == s.frames.size(), "the sequence has ", s.frames.size(), " frames, ",
                    frames.size(), " were given");
  SHERD_CHECK_INPUT(bits >= 8 && bits <= 16, "camera depth ", bits, " bits is not 8..16");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::string name = s.frames[k].file.empty() ? Cat("frame ", k) : s.frames[k].file;
    SHERD_CHECK_INPUT(frames[k].channels() == 1 && frames[k].depth() == frames[0].depth() &&
                          (frames[0].depth() == CV_8U || frames[0].depth() == CV_16U),
                      name, ": frames must all be 8-bit or all 16-bit grey");
    SHERD_CHECK_INPUT(frames[k].size() == frames[0].size(), name, ": is ", frames[k].cols, "x", frames[k].rows,
                      ", the first frame is ", frames[0].cols, "x", frames[0].rows);
  }
}

bool NeedsThresholdMap(const SequencePlan& plan) {
  for (const AxisPlan* a : {&plan.column, &plan.row})
    for (auto p : a->bits)
      if (p.first < 0 || p.second < 0) return true;
  return false;
}

}  // namespace

DecodedView DecodeSequence(const Sequence& s, const SequencePlan& plan, const std::vector<cv::Mat>& frames, int bits,
                           const SequenceDecodeOptions& o) {
  o.Check();
  CheckFrames(s, frames, bits);
  Context c{s, plan, o};
  c.scale = float(1 << (bits - 8));
  c.full = float((1 << bits) - 1);
  c.sigma = float(EstimateSequenceNoise(plan, frames, float(o.decode.min_contrast) * c.scale, c.scale));
  const int W = frames[0].cols, H = frames[0].rows;
  DecodedView v;
  v.width = W, v.height = H, v.rows = plan.row.present, v.noise = c.sigma / c.scale;
  v.u.create(H, W, CV_32F), v.v.create(H, W, CV_32F), v.modulation.create(H, W, CV_32F);
  v.contrast.create(H, W, CV_32F);
  v.sigma_px.create(H, W, CV_32F), v.flags.create(H, W, CV_8U);
  v.v.setTo(kNaN);
  Outputs out;
  out.view = &v;
  const bool edges = o.subpixel_edges;
  if (edges && plan.column.HasCode() && plan.column.phases.empty()) out.column_cells.create(H, W, CV_32S);
  if (edges && plan.row.HasCode() && plan.row.phases.empty()) out.row_cells.create(H, W, CV_32S);
  if ((!out.column_cells.empty() || !out.row_cells.empty()) && NeedsThresholdMap(plan)) out.threshold.create(H, W, CV_32F);
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 8), [&](const tbb::blocked_range<int>& r) {
    if (frames[0].depth() == CV_8U) DecodeRows<std::uint8_t>(c, frames, r.begin(), r.end(), &out);
    else DecodeRows<std::uint16_t>(c, frames, r.begin(), r.end(), &out);
  });
  const EdgeInputs in{frames, out.threshold, c.sigma, o.max_edge_span_px};
  if (!out.column_cells.empty()) RefineByStripeEdges(plan.column, in, out.column_cells, &v.u, &v.sigma_px);
  if (!out.row_cells.empty())
    RefineByStripeEdges(plan.row, in, out.row_cells, &v.v, plan.column.present ? nullptr : &v.sigma_px);
  return v;
}

}  // namespace sherd
