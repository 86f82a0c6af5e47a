// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Thin shells: glass and thin-walled ceramic shards. Their break is a strip across the wall
// a few samples wide, which the multi-scale segmentation (its neighbourhoods span both
// skins) mostly misses. A shell is told by its skins: behind most points, facing the other
// way, lies the other skin, a wall's thickness away. On a shell the break is where the
// surface turns across the wall: a point whose normal lies across the skins' common axis
// (the wall's normal there): the shell's edge, seen along that axis. A rim is an edge too:
// its lip is labelled with the breaks, and the contours' matching sorts it out.

#include "common/geometry/knn.h"
#include "common/geometry/transform.h"
#include "host/splicing/fragment_analysis.h"

namespace sherd {

struct ShellEstimate {
  double thickness = 0;  // the median distance to the other skin, in the data's units
  double share = 0;      // the share of the points that found one within reach
};

// Looks behind points of the sample for the other skin, up to `reach` spacings away: a
// wall thin next to the sampling, whose break strip is too narrow for the surface
// segmentation's scales (3 and 6 spacings). At the 1 mm spacing of millimetre data that
// is glass and thin-walled ware (walls under 4.5 mm), not the built-in amphora's 5 mm.
ShellEstimate EstimateShell(const AnalysedFragment& fragment, double reach = 4.5);

// The wall's thickness behind each sample point (0 where no other skin is within reach).
std::vector<float> WallThickness(const AnalysedFragment& fragment, double reach = 4.5);

// The walls where two thin shells meet at a pose (b_from_a): the median thickness of each
// one's points near the other's break (`break_a`, `break_b`: indices over each one's break
// points, FragmentFeatures::fracture_index), the smaller over the larger (0 when either has
// none). A wall carries on across its break, so a true pair's are alike.
double WallRatio(const AnalysedFragment& a, const std::vector<float>& wall_a, const KnnIndex& break_a,
                 const AnalysedFragment& b, const std::vector<float>& wall_b, const KnnIndex& break_b,
                 const Rigid3d& b_from_a);

// A fragment is a thin shell when most of its points see the other skin.
bool IsThinShell(const ShellEstimate& e, double min_share = 0.6);

struct ShellSegmentOptions {
  // A point is on the break when, seen along the skins' axis, its neighbours within
  // edge_radius thicknesses leave a gap wider than edge_gap_deg round it: the strip and
  // the band of either skin within about a thickness of it.
  double edge_radius = 2;
  double edge_gap_deg = 120;
  void Check() const;
};

// Labels the break strips of a thin shell of the given thickness (Relabel).
void SegmentThinShell(AnalysedFragment* fragment, double thickness, const ShellSegmentOptions& options = {});

}  // namespace sherd
