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

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/geometry/transform.h"
#include "host/registration/pose_graph.h"
#include "host/splicing/fragment_analysis.h"
#include "host/splicing/splice_match.h"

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

struct BoundingSphere {
  Eigen::Vector3d centre;
  double radius;
};

// The assembly in named steps, each usable on its own (tests drive them one at a time).
// Pieces start in groups of one; `pose()` holds each piece's group_from_fragment until
// Finish() puts them in the assembly frame.
class Assembler {
 public:
  Assembler(const std::vector<AnalysedFragment>& fragments, const std::vector<FragmentFeatures>& features,
            const std::vector<PairMatch>& matches, const AssemblyOptions& options, const MatchOptions& match);

  Assembly Run();  // every step below, as options say

  // 1. The spanning tree: credible matches, best score first, each joining two groups
  //    unless the join would push pieces into each other; matches within a group are loop
  //    checks.
  void GrowTree();
  // 2. Pieces still alone against the groups' open breaks, then (refining the groups first)
  //    once more; nothing moves when nothing is placed.
  void SecondChance();
  void FillGaps();
  // 3. Groups that no match joined, matched as wholes.
  void JoinGroups();
  // 4. Components labelled largest first, each refined by a pose graph over its contacts,
  //    and laid out side by side in the assembly frame.
  void Finish();

  const Assembly& result() const { return out_; }
  const std::vector<int>& group() const { return group_; }  // each piece's group
  const std::vector<Rigid3d>& pose() const { return out_.assembly_from_fragment; }
  bool Alone() const;  // some piece is in no group of two or more

 private:
  std::vector<Rigid3d>& poses() { return out_.assembly_from_fragment; }
  bool Collides(int m, const Rigid3d& world_from_m, int k) const;
  bool GroupsClash(int moved, const Rigid3d& keep_from_moved, int keep) const;
  void Merge(int moved, const Rigid3d& keep_from_moved, int keep);
  EdgeUse LoopUse(const PairMatch& m) const;
  bool Meets(int a, int b) const;
  std::optional<PoseGraphEdge> ContactEdge(int a, int b, int i, int j) const;
  std::pair<PoseGraphReport, int> Refine(const std::vector<int>& members);
  std::vector<int> GroupsBySize() const;
  bool FillGap(int group);
  void Join(int moved, const PairMatch& match, int kept);
  void LayOut(const std::vector<int>& groups);

  const std::vector<AnalysedFragment>& f_;
  const std::vector<FragmentFeatures>& feat_;
  const std::vector<PairMatch>& matches_;
  const AssemblyOptions o_;
  const MatchOptions match_;
  const int n_;
  std::vector<BoundingSphere> sphere_;
  double s_ = 0;  // the largest sample spacing: the unit of every tolerance
  std::vector<int> group_;
  std::vector<std::vector<int>> members_;
  Assembly out_;
};

// Paper 001's multi-fragment matching (§3.6) as it stands: Kruskal's minimum spanning
// tree over 1 - score of the credible matches scoring over tau, each tree's poses composed
// from its first piece, nothing checked or refined (the paper's user aligns by hand). For
// comparison with Assemble, which does all that.
Assembly TreeAssembly(int fragments, const std::vector<PairMatch>& matches, double tau);

// `matches` as MatchPair gives them (b_from_a maps a's file frame into b's), with `match`
// the options they were made with: the second chance matches with them too, and their
// contact tolerance and share decide which placed pieces meet.
Assembly Assemble(const std::vector<AnalysedFragment>& fragments, const std::vector<FragmentFeatures>& features,
                  const std::vector<PairMatch>& matches, const AssemblyOptions& options = {},
                  const MatchOptions& match = {});

}  // namespace sherd
