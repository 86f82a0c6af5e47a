// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The open breaks of an assembled group: its pieces, in the group's frame, as one fragment
// whose fracture faces are only those no other placed piece touches. A piece left out
// pairwise -- each of its breaks with a placed neighbour too small, alone, for the pair's
// poses to be found or believed -- can still fit the gap it leaves: matched against the
// group's open breaks, its contacts with all its neighbours there count together, and the
// breaks the group has already closed no longer offer false fits.

#include <vector>

#include "common/geometry/transform.h"
#include "host/splicing/fragment_analysis.h"
#include "host/splicing/splice_match.h"

namespace sherd {

// `members`' sample points under `group_from_fragment` (one pose per fragment), without
// the fracture points that lie within `touch_mm` of another member's fracture (the group's
// closed, inner breaks). Its `input` holds the members' dense fracture points on open
// breaks, so that DescribeFragment gives it dense points as it does a real fragment.
AnalysedFragment OpenBreaks(const std::vector<AnalysedFragment>& fragments,
                            const std::vector<FragmentFeatures>& features,
                            const std::vector<Rigid3d>& group_from_fragment, const std::vector<int>& members,
                            double touch_mm);

}  // namespace sherd
