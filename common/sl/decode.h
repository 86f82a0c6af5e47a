// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Decoding a captured Gray-code + phase-shift sequence into sub-pixel projector
// coordinates per camera pixel. One pass over the frames, row by row (TBB across rows):
// per pixel the white/black contrast, the Gray code from each bit and its inverse (so
// albedo and ambient light cancel), and the phase from the N shifted sinusoids, whose
// period index the Gray code supplies. N steps cancel the projector response's harmonics
// up to N - 2, so a gamma-2.2 projector does not make wavy surfaces. A Gray code that is
// off by a cell at a stripe edge is corrected by the phase (the period index is the one
// nearest the Gray estimate), not merely masked.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "common/sl/patterns.h"

namespace sherd {

// Why a pixel has no coordinate (bits may combine).
enum DecodeFlag : std::uint8_t {
  kDecodeValid = 0,
  kDecodeShadow = 1,         // white - black below the contrast floor: unlit or black
  kDecodeSaturated = 2,      // a phase frame clipped at full scale
  kDecodeLowModulation = 4,  // the sinusoid's amplitude is below the floor
  kDecodeAmbiguous = 8,      // Gray code and phase disagree beyond a stripe-edge error
  kDecodeOutside = 16,       // outside the projector's image
};

// The camera's temporal noise is estimated from the data: the residual of each pixel's
// phase samples after fitting the first three harmonics (the projector's response bends
// the sinusoid) is noise, pooled over the view. Thresholds are then in units of it.
struct DecodeOptions {
  // Reject a pixel whose predicted column error (1 sigma) exceeds this, in projector
  // pixels: phase noise sigma_u = P / (2 pi) * sqrt(2 / N) * sigma / B.
  double max_sigma_px = 0.15;
  // A Gray bit is uncertain when |frame - inverse| < k sigma of the difference; one
  // uncertain bit is a stripe edge (the phase fixes it), two make the pixel ambiguous.
  double bit_sigmas = 3.0;
  // Absolute floors, in 8-bit grey levels (scaled for deeper cameras).
  double min_contrast = 4.0;
  double min_modulation = 2.0;
  void Check() const;
};

struct DecodedView {
  int width = 0, height = 0;
  double noise = 0;    // estimated camera noise sigma, 8-bit grey levels
  cv::Mat u;           // CV_32F projector column, NaN where not decoded
  cv::Mat v;           // CV_32F projector row, NaN where not decoded or not captured
  bool rows = false;   // the sequence had row codes: v holds rows (triangulation checks them)
  cv::Mat modulation;  // CV_32F amplitude of the column sinusoid, 8-bit grey levels
  // CV_32F the light the projector adds, 8-bit grey levels: white - black (with no white and
  // black frames, twice a sinusoid's amplitude or a code bit against its inverse); albedo x
  // the light's shading, ambient light cancelled.
  cv::Mat contrast;
  cv::Mat sigma_px;    // CV_32F predicted column error (1 sigma), projector pixels
  cv::Mat flags;       // CV_8U DecodeFlag bits, 0 where decoded
  long Valid() const;
};

// `frames` in the order of `set.frames`, all CV_8U or all CV_16U of one size; `bits` is
// the camera's depth (8..16). Throws InputError naming the frame at fault.
DecodedView Decode(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits,
                   const DecodeOptions& options = {});
// The same into `out`, reusing its buffers when the size matches (view after view).
void Decode(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const DecodeOptions& options,
            DecodedView* out);

}  // namespace sherd
