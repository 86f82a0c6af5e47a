// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd splice FRAGMENT... --out DIR`: analyse every fragment (host/fragment_analysis),
// match every pair (host/splice_match), assemble (host/assembly) and write DIR/assembly.json,
// DIR/assembled.ply and DIR/report.html (docs/formats.md).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/splicing/assembly.h"
#include "host/splicing/fragment_analysis.h"
#include "host/splicing/splice_match.h"

namespace sherd {

struct SpliceOptions {
  // The sample's spacing. 1 mm resolves the breaks of pottery and terracotta (walls of
  // 3 mm and more); 0: chosen for about points_per_fragment sample points instead.
  double spacing_mm = 1.0;
  int points_per_fragment = 12000;
  // Small fragments are sampled finer: when the sample at spacing_mm gives the fragments
  // fewer than small_points points on average, they are sampled again at small_spacing
  // times it (not when the spacing is chosen from points_per_fragment). The built-in
  // sherd's pieces (8 mm wall; 1 000 - 3 000 points at 1 mm) in 4, 7 and 10 pieces, meshes
  // and clouds: at 1 mm three of nine sets failed (8 of 10 placed, or one wrong), at 0.8 mm
  // all are solved. Finer did not do better: at 0.7 mm one of seed 3's ten was left out,
  // at 0.6 mm seed 1 placed 6 (the segmentation's scales are in spacings, and likely span
  // too little of a break's roughness there). 0: never.
  int small_points = 4000;
  double small_spacing = 0.8;
  AnalysisOptions analysis;      // its spacing is set from the above
  MatchOptions match;
  AssemblyOptions assembly;
  bool report = true;            // write report.html (with its pictures)
  void Check() const;
};

struct SpliceResult {
  std::vector<AnalysedFragment> fragments;
  std::vector<FragmentFeatures> features;
  std::vector<PairMatch> matches;  // every pair, a < b
  std::vector<double> baseline;    // KMeansRetrievalScores, n x n
  Assembly assembly;
  double seconds_analysis = 0, seconds_matching = 0, seconds_assembly = 0;
};

// Files, or directories whose PLY and OBJ files (not recursive) are taken in name order.
std::vector<std::filesystem::path> ExpandFragmentPaths(const std::vector<std::string>& args);

SpliceResult Splice(const std::vector<std::filesystem::path>& files, const SpliceOptions& options = {});

// Writes assembly.json, assembled.ply (and report.html) into `out`; returns assembly.json.
nlohmann::json WriteSplice(const SpliceResult& result, const std::filesystem::path& out, const SpliceOptions& options = {});

}  // namespace sherd
