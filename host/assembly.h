// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Global assembly from pairwise matches. The papers take a maximum spanning tree over the
// match scores; here the tree is grown the same way (Kruskal, best score first) but every
// edge is checked before it joins two groups: the pieces it would bring together must not
// collide (a wrong match that scores well locally usually pushes a third piece into a
// second). Edges between pieces already in one group must agree with the poses the group
// has (loop consistency); those that do are kept as extra constraints. Pieces with no
// credible match stay out (intruders, or pieces whose neighbours are missing), and groups
// that a missing piece keeps apart are reported as separate components. Finally every
// placed piece is refined against all the pieces it touches at once: ICP on each contact,
// then a pose graph over all of them (host/pose_graph).
//
// Before that, a piece still alone gets a second chance: it is matched against each group's
// open breaks (host/open_breaks.h), where its contacts with all its placed neighbours count
// together, and placed where that match is credible and collides with nothing.

#include <string>
#include <vector>

#include "common/transform.h"
#include "host/fragment_analysis.h"
#include "host/pose_graph.h"
#include "host/splice_match.h"

namespace sherd {

struct AssemblyOptions {
  double loop_rotation_deg = 3;     // a loop edge agrees with the group within this
  double loop_translation = 4;      // ... and this, in spacings
  // Two pieces collide when one pokes into the other over more than this share of the
  // smaller one's area (and more than the contact they legitimately share allows).
  double collision_share = 0.03;
  bool refine = true;
  int refine_rounds = 2;
  bool fill_gaps = true;            // the second chance above
  bool join_groups = true;          // groups left apart matched as wholes (below)
  void Check() const;
};

enum class EdgeUse { kTree, kLoop, kInconsistent, kCollision, kNotCredible };
const char* ToString(EdgeUse u);

// A piece placed against a group's open breaks, and the placed pieces it meets there.
struct GapFill {
  int fragment = 0;
  Contact contact;           // against the open breaks
  std::vector<int> touches;  // pieces it meets over a contact the refinement would use
};

// Two groups joined as wholes, the smaller one's open breaks against the larger one's: the
// pieces moved, and the pairs (moved piece, kept piece) that meet there.
struct GroupJoin {
  std::vector<int> moved;
  Contact contact;
  std::vector<std::pair<int, int>> touches;
};

struct Assembly {
  std::vector<Rigid3d> assembly_from_fragment;
  std::vector<int> component;       // -1: not placed
  int components = 0;               // component 0 is the largest
  std::vector<EdgeUse> edge_use;    // per match, in the order given
  std::vector<GapFill> gap_fills;   // in the order placed
  std::vector<GroupJoin> group_joins;       // in the order joined
  std::vector<PoseGraphReport> refinement;  // per component
  int contacts = 0;                 // contacts used by the refinement
};

// `matches` as MatchPair gives them (b_from_a maps a's file frame into b's), with `match`
// the options they were made with: the second chance matches with them too, and their
// contact tolerance and share decide which placed pieces meet.
Assembly Assemble(const std::vector<AnalysedFragment>& fragments, const std::vector<FragmentFeatures>& features,
                  const std::vector<PairMatch>& matches, const AssemblyOptions& options = {},
                  const MatchOptions& match = {});

}  // namespace sherd
