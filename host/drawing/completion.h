// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Completion from symmetry: the part of a wheel-made vessel that no piece holds, estimated
// from the assembled pieces' profile. Their profile (profile.h) is revolved about its axis
// over the whole turn, at the heights the pieces reach; where no piece lies near the
// revolved surface, it is missing, and those samples are the ghost the report shows. A
// profile is only as tall as the pieces: what is above the highest piece or below the lowest
// is not guessed (paper 000's template library would; symmetry alone cannot).

#include <filesystem>
#include <optional>
#include <string>

#include "common/geometry/geometry.h"
#include "host/drawing/profile.h"

namespace sherd {

struct CompletionOptions {
  double step_mm = 0;  // ghost samples' spacing; 0: the pieces' spacing, at least 0.5 mm
  double gap_mm = 0;   // a sample with no piece point nearer than this is missing; 0: 2 x step
  ProfileOptions profile{.bootstrap = 0};
  void Check() const;
};

struct Completion {
  bool ok = false;
  std::string why;            // when not ok: why the pieces are no body of revolution
  VesselProfile profile;
  PointCloud ghost;           // the missing walls, in the pieces' frame, with outward normals
  std::size_t outer_points = 0;  // the ghost's first points are the outer wall's
  double missing_share = 0;   // of the outer wall between the pieces' lowest and highest heights
  double height_mm = 0;       // the profile's, along the axis
  std::optional<double> capacity_ml;  // inside the inner wall, floor to lip, when both are seen
};

// `pieces` with outward unit normals (the placed pieces as one cloud), `intact` its points on
// the vessel's own surface (not breaks), `spacing_mm` the points' spacing.
Completion CompleteBySymmetry(const PointCloud& pieces, const std::vector<std::uint8_t>& intact, double spacing_mm,
                              const CompletionOptions& options = {});

struct SpliceResult;

// report.html's completion section (SpliceOptions::report_sections): per component placed,
// the pieces with their ghost from two sides, the figures, and OUT/completion_C.ply (the
// ghost's points, for MeshLab or CloudCompare). A component that is no body of revolution
// says why.
std::string CompletionReportSection(const SpliceResult& result, const std::filesystem::path& out);

}  // namespace sherd
