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
#include "host/splicing/contour.h"
#include "host/splicing/contour_match.h"
#include "host/splicing/fragment_analysis.h"
#include "host/splicing/splice_match.h"
#include "host/splicing/splice_report.h"
#include "host/splicing/thin_shell.h"

namespace sherd {

// How pairs are matched: by their break surfaces' descriptors; by the break contours of
// thin shards (paper 001: glass, thin-walled ceramics), whose poses are judged by how the
// surfaces then meet as any pose is; or auto: the contours' poses first when most pieces
// are thin shells (host/thin_shell.h), the descriptors' too where those find nothing.
enum class SpliceKind { kAuto, kSurface, kContour };
const char* ToString(SpliceKind k);
SpliceKind ParseSpliceKind(const std::string& s);

struct SpliceOptions {
  SpliceKind kind = SpliceKind::kAuto;
  // What the coordinates are: "mm"; "input" -- any other units, or none (unit-normalised
  // datasets, metres) -- where the spacing follows the data's size, about
  // points_per_fragment sample points per fragment, and every tolerance the spacing; or
  // "auto": millimetres when the fragments' median bounding-box diagonal is 10 or more (no
  // one splices crumbs under a centimetre), the data's own units otherwise.
  std::string units = "auto";
  // The sample's spacing, in the data's units; 0: automatic -- 1 mm for millimetres, which
  // resolves the breaks of pottery and terracotta (walls of 3 mm and more), else by
  // points_per_fragment.
  double spacing_mm = 0;
  int points_per_fragment = 12000;
  // Small fragments in millimetres are sampled finer: when the sample at spacing_mm gives the fragments
  // fewer than small_points points on average, they are sampled again at small_spacing
  // times it (not when the spacing is chosen from points_per_fragment). The built-in
  // sherd's pieces (8 mm wall; 1 000 - 3 000 points at 1 mm) in 4, 7 and 10 pieces, meshes
  // and clouds: at 1 mm three of nine sets failed (8 of 10 placed, or one wrong), at 0.8 mm
  // all are solved. Finer did not do better: at 0.7 mm one of seed 3's ten was left out,
  // at 0.6 mm seed 1 placed 6 (the segmentation's scales are in spacings, and likely span
  // too little of a break's roughness there). 0: never.
  int small_points = 4000;
  double small_spacing = 0.8;
  // A smooth break (glass, plaster; the strip across a thin wall) can pass for intact
  // surface, and a fragment whose break was missed matches nothing. A pair left without a
  // credible match is tried again with the whole of each fragment whose fracture share is
  // under this taken for break. 0: never.
  double whole_retry_share = 0.05;
  // Thin shells are sampled at least this many points across the wall (when the spacing is
  // automatic): the break strip must be some samples wide for its mid-line to be found.
  double shell_samples = 3;
  double shell_share = 0.6;      // IsThinShell's share
  // Two thin shells meet credibly only where their walls are alike (WallRatio): a wall
  // carries on across its break. A shard of another glass is thinner or thicker.
  double min_wall_ratio = 0.7;
  AnalysisOptions analysis;      // its spacing is set from the above
  ShellSegmentOptions shell;
  ContourOptions contour;
  ContourMatchOptions contour_match;
  int contour_poses = 4;         // contour poses proposed per pair
  // SpliceKind::kContour as paper 001 has it, to compare against: segments retrieved and
  // scored by the IoU of their LTSA embeddings, lengthened by the length search, and the
  // minimum spanning tree over 1 - IoU as the assembly (TreeAssembly).
  bool paper_contours = false;
  // Pairs a person has rejected (names, either order): matched, but never used.
  std::vector<std::pair<std::string, std::string>> reject;
  MatchOptions match;
  AssemblyOptions assembly;
  bool report = true;            // write report.html (with its pictures)
  std::vector<ReportSection> report_sections;  // added by the layers above (splice_report.h)
  void Check() const;
};

struct SpliceResult {
  std::string units;               // "mm" or "input": what the options' "auto" was taken for
  std::vector<AnalysedFragment> fragments;
  std::vector<FragmentFeatures> features;
  SpliceKind kind = SpliceKind::kAuto;             // as asked
  bool contours_used = false;                      // the break contours took part
  std::vector<char> thin;                          // per fragment: a thin shell, segmented as one
  std::vector<double> shell_thickness;             // per fragment (0: no other skin found)
  std::vector<std::vector<float>> wall;            // per thin fragment, per sample point (WallThickness)
  std::vector<std::vector<BreakContour>> contours;  // per fragment (empty unless used)
  std::vector<PairMatch> matches;  // every pair, a < b
  double ppf_coarsening = 1;       // MatchOptions::ppf_coarsening, as set for the set
  int whole_retries = 0;           // pairs tried again with a whole fragment as break (SpliceOptions)
  std::vector<double> baseline;    // KMeansRetrievalScores, n x n
  Assembly assembly;
  double seconds_analysis = 0, seconds_matching = 0, seconds_assembly = 0;
};

// "mm" or "input" for the fragments as read (SpliceOptions::units).
std::string DecideUnits(const std::vector<AnalysedFragment>& fragments, const std::string& units);

// Files, or directories whose PLY and OBJ files (not recursive) are taken in name order.
std::vector<std::filesystem::path> ExpandFragmentPaths(const std::vector<std::string>& args);

SpliceResult Splice(const std::vector<std::filesystem::path>& files, const SpliceOptions& options = {});

// Writes assembly.json, assembled.ply (and report.html) into `out`; returns assembly.json.
nlohmann::json WriteSplice(const SpliceResult& result, const std::filesystem::path& out, const SpliceOptions& options = {});

}  // namespace sherd
