// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Structured-light pattern sequences for any projector size: full white and black,
// complementary Gray code (each bit with its inverse) for columns and optionally rows,
// and N-step phase shifting whose period index the Gray code resolves (Gray-code
// assisted temporal unwrapping). A sequence is described by a manifest
// ("sherd-patterns/1") saved with raw captures, so it can be decoded later without guessing.

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace sherd {

enum class PatternKind { kWhite, kBlack, kGray, kPhase };
enum class Axis { kColumn, kRow };

struct PatternFrame {
  PatternKind kind = PatternKind::kWhite;
  Axis axis = Axis::kColumn;
  int bit = 0;           // Gray: bit of the Gray code of (coordinate >> cell_log2)
  bool inverse = false;  // Gray: the complementary frame
  int step = 0;          // phase: 0..steps-1
};

struct PatternOptions {
  int width = 1280, height = 800;  // projector size
  bool columns = true;
  bool rows = false;
  int phase_steps = 16;        // N >= 4; N steps reject harmonics up to N - 2 (projector gamma)
  double phase_period_px = 8;  // sinusoid period
  int gray_cell_log2 = 1;      // Gray code resolves cells of 2^k projector pixels
  void Check() const;
};

struct PatternSet {
  PatternOptions options;
  std::vector<PatternFrame> frames;
  int GrayBits(Axis axis) const;  // bits needed to cover the axis at the cell size
  nlohmann::json Manifest() const;
  static PatternSet FromManifest(const nlohmann::json& manifest, const std::string& where);
};

// The default sequence: white, black, column Gray code with inverses, column phase
// shifts (30 frames at 1280 x 800), then the same for rows if asked.
PatternSet MakePatternSet(const PatternOptions& options);
// Frame k as an 8-bit image of the projector's size.
cv::Mat RenderPattern(const PatternSet& set, std::size_t k);
std::vector<cv::Mat> RenderPatterns(const PatternSet& set);

}  // namespace sherd
