// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/assembly.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <set>

#include "common/base/error.h"
#include "host/registration/icp.h"
#include "host/splicing/contour_match.h"
#include "host/splicing/open_breaks.h"

namespace sherd {

void AssemblyOptions::Check() const {
  SHERD_CHECK_INPUT(loop_rotation_deg > 0 && loop_translation > 0, "assembly: loop tolerances must be positive");
  SHERD_CHECK_INPUT(collision_share >= 0, "assembly: collision share must be >= 0");
  SHERD_CHECK_INPUT(refine_rounds >= 0, "assembly: refine rounds must be >= 0");
}

const char* ToString(EdgeUse u) {
  switch (u) {
    case EdgeUse::kTree: return "tree";
    case EdgeUse::kLoop: return "loop";
    case EdgeUse::kInconsistent: return "inconsistent";
    case EdgeUse::kCollision: return "collision";
    case EdgeUse::kNotCredible: return "not credible";
  }
  return "?";
}

namespace {

using Sphere = BoundingSphere;

Sphere Bound(const AnalysedFragment& f) {
  const Eigen::Vector3d c = Centroid(f.sample.positions);
  double r = 0;
  for (const auto& p : f.sample.positions) r = std::max(r, (p.cast<double>() - c).norm());
  return {c, r};
}

bool Near(const Sphere& a, const Rigid3d& world_from_a, const Sphere& b, const Rigid3d& world_from_b, double margin) {
  return (world_from_a * a.centre - world_from_b * b.centre).norm() < a.radius + b.radius + margin;
}

}  // namespace

Assembler::Assembler(const std::vector<AnalysedFragment>& fragments, const std::vector<FragmentFeatures>& features,
                     const std::vector<PairMatch>& matches, const AssemblyOptions& options, const MatchOptions& match)
    : f_(fragments), feat_(features), matches_(matches), o_(options), match_(match), n_(int(fragments.size())) {
  o_.Check();
  match_.Check();
  SHERD_CHECK_INPUT(int(feat_.size()) == n_, "assembly: ", feat_.size(), " feature sets for ", n_, " fragments");
  out_.assembly_from_fragment.assign(std::size_t(n_), Rigid3d::Identity());
  out_.edge_use.assign(matches_.size(), EdgeUse::kNotCredible);
  for (const auto& x : f_) sphere_.push_back(Bound(x)), s_ = std::max(s_, x.spacing_mm);
  group_.resize(f_.size());
  std::iota(group_.begin(), group_.end(), 0);
  members_.resize(f_.size());
  for (int i = 0; i < n_; ++i) members_[std::size_t(i)] = {i};
}

Assembly Assembler::Run() {
  GrowTree();
  if (o_.fill_gaps) SecondChance();
  if (o_.join_groups) {
    JoinGroups();
    // A joined group has new open breaks where a piece still alone may fit.
    if (o_.fill_gaps && !out_.group_joins.empty() && Alone()) FillGaps();
  }
  Finish();
  return out_;
}

bool Assembler::Collides(int m, const Rigid3d& world_from_m, int k) const {
  const Rigid3d& world_from_k = pose()[std::size_t(k)];
  if (!Near(sphere_[std::size_t(m)], world_from_m, sphere_[std::size_t(k)], world_from_k, 3 * s_)) return false;
  const Contact c = MeasureContact(f_[std::size_t(m)], feat_[std::size_t(m)], f_[std::size_t(k)], feat_[std::size_t(k)],
                                   world_from_k.inverse() * world_from_m, match_.contact * s_, 4);
  const double smaller = std::min(f_[std::size_t(m)].area_mm2, f_[std::size_t(k)].area_mm2);
  return c.penetration_mm2 > o_.collision_share * smaller + 0.15 * c.contact_mm2;
}

bool Assembler::GroupsClash(int moved, const Rigid3d& keep_from_moved, int keep) const {
  for (int x : members_[std::size_t(moved)])
    for (int k : members_[std::size_t(keep)])
      if (Collides(x, keep_from_moved * pose()[std::size_t(x)], k)) return true;
  return false;
}

void Assembler::Merge(int moved, const Rigid3d& keep_from_moved, int keep) {
  for (int x : members_[std::size_t(moved)]) {
    poses()[std::size_t(x)] = keep_from_moved * pose()[std::size_t(x)];
    group_[std::size_t(x)] = keep;
    members_[std::size_t(keep)].push_back(x);
  }
  members_[std::size_t(moved)].clear();
}

// Loop: does the measured b_from_a agree with the group's poses?
EdgeUse Assembler::LoopUse(const PairMatch& m) const {
  const Rigid3d predicted = pose()[std::size_t(m.b)].inverse() * pose()[std::size_t(m.a)];
  const Rigid3d err = predicted.inverse() * m.b_from_a;
  const double moved = (err * sphere_[std::size_t(m.a)].centre - sphere_[std::size_t(m.a)].centre).norm();
  const bool agrees = RotationAngle(err) * 180 / M_PI <= o_.loop_rotation_deg && moved <= o_.loop_translation * s_;
  return agrees ? EdgeUse::kLoop : EdgeUse::kInconsistent;
}

void Assembler::GrowTree() {
  std::vector<std::size_t> order(matches_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return matches_[x].score > matches_[y].score; });
  for (std::size_t e : order) {
    const PairMatch& m = matches_[e];
    if (!m.credible) continue;
    const int ga = group_[std::size_t(m.a)], gb = group_[std::size_t(m.b)];
    if (ga == gb) {
      out_.edge_use[e] = LoopUse(m);
      continue;
    }
    // Join the smaller group to the larger, through this edge.
    const bool keep_b = members_[std::size_t(gb)].size() >= members_[std::size_t(ga)].size();
    const int keep = keep_b ? gb : ga, moved_group = keep_b ? ga : gb;
    const Rigid3d keep_from_moved =
        keep_b ? Rigid3d(pose()[std::size_t(m.b)] * m.b_from_a * pose()[std::size_t(m.a)].inverse())
               : Rigid3d(pose()[std::size_t(m.a)] * m.b_from_a.inverse() * pose()[std::size_t(m.b)].inverse());
    if (GroupsClash(moved_group, keep_from_moved, keep)) {
      out_.edge_use[e] = EdgeUse::kCollision;
      continue;
    }
    Merge(moved_group, keep_from_moved, keep);
    out_.edge_use[e] = EdgeUse::kTree;
  }
}

// Pieces that really meet (break on break, over more than a graze), at their poses now.
bool Assembler::Meets(int a, int b) const {
  const auto& p = pose();
  if (!Near(sphere_[std::size_t(a)], p[std::size_t(a)], sphere_[std::size_t(b)], p[std::size_t(b)], 3 * s_)) return false;
  const Contact c = MeasureContact(f_[std::size_t(a)], feat_[std::size_t(a)], f_[std::size_t(b)], feat_[std::size_t(b)],
                                   p[std::size_t(b)].inverse() * p[std::size_t(a)], match_.contact * s_, 4);
  return c.contact_mm2 >= std::max(50 * s_ * s_, match_.min_contact_share * std::min(f_[std::size_t(a)].fracture_area_mm2,
                                                                                      f_[std::size_t(b)].fracture_area_mm2));
}

// Only pieces that really meet, and only break against break: a neighbour's intact wall a
// few millimetres off would pull the piece sideways. Empty where ICP pairs too little.
std::optional<PoseGraphEdge> Assembler::ContactEdge(int a, int b, int i, int j) const {
  const FragmentFeatures& fa = feat_[std::size_t(a)];
  const FragmentFeatures& fb = feat_[std::size_t(b)];
  if (fa.fracture().size() < 30 || !fb.dense_index) return std::nullopt;
  if (!Meets(a, b)) return std::nullopt;
  const Rigid3d init = pose()[std::size_t(b)].inverse() * pose()[std::size_t(a)];
  IcpOptions icp;
  icp.max_correspondence_mm = s_;
  icp.kernel_scale_mm = 0.3 * s_;
  icp.max_iterations = 15;
  icp.max_normal_angle_deg = 60;
  icp.convergence_mm = 1e-4 * s_;  // in spacings: the data may be in any units
  const IcpResult r = AlignPointToPlane(fa.fracture(), fb.dense(), *fb.dense_index, init, icp);
  if (!r.ok() || r.correspondences < 50) return std::nullopt;
  PoseGraphEdge edge;
  edge.i = j, edge.j = i;
  edge.i_from_j = r.target_from_source;
  edge.information =
      IcpInformation(fa.fracture(), fb.dense(), *fb.dense_index, r.target_from_source, icp.max_correspondence_mm, icp);
  return edge;
}

namespace {

// The contacts that reach the fixed node 0: a piece whose contacts all lead elsewhere
// would float free in the pose graph (nothing fixes its frame), so those are left out and
// such pieces keep their poses.
std::vector<PoseGraphEdge> Anchored(const std::vector<PoseGraphEdge>& edges, std::size_t nodes) {
  std::vector<char> reached(nodes, 0);
  reached[0] = 1;
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& e : edges)
      if (reached[std::size_t(e.i)] != reached[std::size_t(e.j)]) reached[std::size_t(e.i)] = reached[std::size_t(e.j)] = 1, grew = true;
  }
  std::vector<PoseGraphEdge> out;
  for (const auto& e : edges)
    if (reached[std::size_t(e.i)] && reached[std::size_t(e.j)]) out.push_back(e);
  return out;
}

// Whether a refinement moved every piece's origin by no more than `bound` (and stayed finite).
bool Kept(const std::vector<Rigid3d>& before, const std::vector<Rigid3d>& after, double bound) {
  for (std::size_t i = 0; i < before.size(); ++i)
    if (!after[i].matrix().allFinite() || (after[i].translation() - before[i].translation()).norm() > bound) return false;
  return true;
}

}  // namespace

// Simultaneous refinement: every touching pair of a group (not only the tree's edges)
// gives an ICP contact; a pose graph balances them all.
std::pair<PoseGraphReport, int> Assembler::Refine(const std::vector<int>& mem) {
  PoseGraphReport report;
  int contacts = 0;
  for (int round = 0; round < o_.refine_rounds; ++round) {
    std::vector<Rigid3d> nodes;
    for (int x : mem) nodes.push_back(pose()[std::size_t(x)]);
    std::vector<PoseGraphEdge> edges;
    for (std::size_t i = 0; i < mem.size(); ++i)
      for (std::size_t j = 0; j < mem.size(); ++j)
        if (i != j)
          if (auto edge = ContactEdge(mem[i], mem[j], int(i), int(j))) edges.push_back(*edge);
    edges = Anchored(edges, mem.size());
    if (edges.empty()) break;
    PoseGraphOptions pg;
    pg.fixed_node = 0;
    const std::vector<Rigid3d> before = nodes;
    report = OptimisePoseGraph(&nodes, edges, pg);
    if (!Kept(before, nodes, 2 * s_ * double(mem.size()) + 10 * s_)) break;  // it ran away: keep the tree's poses
    for (std::size_t i = 0; i < mem.size(); ++i) poses()[std::size_t(mem[i])] = nodes[i];
    if (round + 1 == o_.refine_rounds) contacts = int(edges.size());
  }
  return {report, contacts};
}

// Groups of two or more pieces, largest first (ties in index order).
std::vector<int> Assembler::GroupsBySize() const {
  std::vector<int> gs;
  for (int g = 0; g < n_; ++g)
    if (members_[std::size_t(g)].size() >= 2) gs.push_back(g);
  std::stable_sort(gs.begin(), gs.end(),
                   [&](int x, int y) { return members_[std::size_t(x)].size() > members_[std::size_t(y)].size(); });
  return gs;
}

bool Assembler::Alone() const {
  return std::any_of(members_.begin(), members_.end(), [](const std::vector<int>& m) { return m.size() == 1; });
}

// The first piece still alone that fits group g's open breaks, placed; false if none does.
bool Assembler::FillGap(int g) {
  const AnalysedFragment open = OpenBreaks(f_, feat_, pose(), members_[std::size_t(g)], 1.5 * s_);
  const MatchOptions mo = WithPpfBudget(match_, open);
  const FragmentFeatures open_features = DescribeFragment(open, mo);
  // Every lone piece matched at once; the first in index order that fits is placed, as a
  // loop over them would place it.
  std::vector<int> alone;
  for (int x = 0; x < n_; ++x)
    if (members_[std::size_t(group_[std::size_t(x)])].size() == 1) alone.push_back(x);
  std::vector<PairMatch> matches(alone.size());
  tbb::parallel_for(std::size_t(0), alone.size(), [&](std::size_t k) {
    const std::size_t x = std::size_t(alone[k]);
    matches[k] = MatchPair(f_[x], feat_[x], open, open_features, mo);
  });
  for (std::size_t c = 0; c < alone.size(); ++c) {
    const int x = alone[c];
    const PairMatch& m = matches[c];
    if (!m.credible) continue;
    bool clash = false;
    for (int k : members_[std::size_t(g)])
      if ((clash = Collides(x, m.b_from_a, k))) break;
    if (clash) continue;
    poses()[std::size_t(x)] = m.b_from_a;
    GapFill fill{x, m.contact, {}};
    for (int k : members_[std::size_t(g)])
      if (Meets(x, k)) fill.touches.push_back(k);
    members_[std::size_t(g)].push_back(x);
    members_[std::size_t(x)].clear();
    group_[std::size_t(x)] = g;
    out_.gap_fills.push_back(fill);
    return true;
  }
  return false;
}

// Second chance for the pieces still alone, against each group's open breaks, largest
// group first; a group that gains a piece offers its open breaks anew.
void Assembler::FillGaps() {
  for (bool placed = true; placed;) {
    placed = false;
    for (int g : GroupsBySize())
      if ((placed = FillGap(g))) break;
  }
}

void Assembler::SecondChance() {
  FillGaps();
  // Matched against a group's breaks all at once, a piece's residual reads every member's
  // small error together: on the amphora scanned in ten pieces, 0.114 mm at the tree's
  // poses, over the 0.104 mm limit, and 0.089 mm once the group's poses agree. So where a
  // piece is still alone, the groups are refined and it is tried again.
  if (!o_.refine || !Alone()) return;
  const std::vector<Rigid3d> before = pose();
  const std::size_t filled = out_.gap_fills.size();
  for (int g : GroupsBySize()) Refine(members_[std::size_t(g)]);
  FillGaps();
  // Nothing placed: back to the poses the rest would have had without the lone pieces, so
  // that a piece left out (an intruder) changes nothing else.
  if (out_.gap_fills.size() == filled) poses() = before;
}

// Groups that no match joined, matched as wholes: one group's open breaks against the
// other's, so that every break between them counts together. Pairwise, each of those
// breaks may be too small, or too little seen, for its pose to be found or believed (the
// sherd scanned in ten pieces ended in four groups, each right). Largest groups first; a
// join offers the joined group's open breaks anew.
void Assembler::JoinGroups() {
  // Each group's open breaks, made again only when the group changes; on the heap, for the
  // features' indices refer to their fragment's points in place.
  std::map<int, std::pair<std::unique_ptr<AnalysedFragment>, FragmentFeatures>> open;
  std::set<std::pair<int, int>> refused;  // tried and not joined, while neither changed
  for (bool joined = true; joined;) {
    joined = false;
    const std::vector<int> gs = GroupsBySize();
    for (int g : gs) {
      if (open.count(g)) continue;
      auto a = std::make_unique<AnalysedFragment>(OpenBreaks(f_, feat_, pose(), members_[std::size_t(g)], 1.5 * s_));
      FragmentFeatures features = DescribeFragment(*a, WithPpfBudget(match_, *a));
      open.emplace(g, std::make_pair(std::move(a), std::move(features)));
    }
    for (std::size_t i = 0; i < gs.size() && !joined; ++i)
      for (std::size_t j = i + 1; j < gs.size() && !joined; ++j) {
        const int kept = gs[i], moved = gs[j];
        if (refused.count({kept, moved})) continue;
        const auto& [a, fa] = open.at(moved);
        const auto& [b, fb] = open.at(kept);
        const PairMatch m = MatchPair(*a, fa, *b, fb, match_);
        if (!m.credible || GroupsClash(moved, m.b_from_a, kept)) {
          refused.insert({kept, moved});
          continue;
        }
        Join(moved, m, kept);
        open.erase(kept), open.erase(moved);
        for (auto it = refused.begin(); it != refused.end();)
          it = it->first == kept || it->second == kept || it->first == moved || it->second == moved ? refused.erase(it)
                                                                                                      : std::next(it);
        joined = true;
      }
  }
}

void Assembler::Join(int moved, const PairMatch& m, int kept) {
  GroupJoin join{members_[std::size_t(moved)], m.contact, {}};
  const std::vector<int> kept_members = members_[std::size_t(kept)];
  Merge(moved, m.b_from_a, kept);
  for (int x : join.moved)
    for (int k : kept_members)
      if (Meets(x, k)) join.touches.emplace_back(x, k);
  out_.group_joins.push_back(std::move(join));
}

void Assembler::Finish() {
  // Components: groups of two or more, largest first; singletons are not placed.
  const std::vector<int> groups = GroupsBySize();
  out_.component.assign(std::size_t(n_), -1);
  out_.components = int(groups.size());
  for (int c = 0; c < out_.components; ++c)
    for (int x : members_[std::size_t(groups[std::size_t(c)])]) out_.component[std::size_t(x)] = c;
  if (o_.refine)
    for (int c = 0; c < out_.components; ++c) {
      const auto [report, contacts] = Refine(members_[std::size_t(groups[std::size_t(c)])]);
      out_.refinement.push_back(report);
      out_.contacts += contacts;
    }
  LayOut(groups);
}

// The assembly frame is the largest component's first piece's own frame; other components
// are set beside it so that none overlaps another in the picture.
void Assembler::LayOut(const std::vector<int>& groups) {
  double offset = 0;
  for (int c = 0; c < out_.components; ++c) {
    const std::vector<int>& mem = members_[std::size_t(groups[std::size_t(c)])];
    const Rigid3d to_anchor = pose()[std::size_t(mem[0])].inverse();
    BoundingBox box;
    for (int x : mem) {
      poses()[std::size_t(x)] = to_anchor * pose()[std::size_t(x)];
      for (const auto& p : f_[std::size_t(x)].sample.positions) box.Extend(pose()[std::size_t(x)] * p.cast<double>());
    }
    if (c > 0) {
      Rigid3d shift = Rigid3d::Identity();
      shift.translation().x() = offset - box.min.x() + 20;
      for (int x : mem) poses()[std::size_t(x)] = shift * pose()[std::size_t(x)];
      offset += box.Size().x() + 20;
    } else {
      offset = box.max.x();
    }
  }
}

Assembly Assemble(const std::vector<AnalysedFragment>& f, const std::vector<FragmentFeatures>& feat,
                  const std::vector<PairMatch>& matches, const AssemblyOptions& o, const MatchOptions& match) {
  return Assembler(f, feat, matches, o, match).Run();
}

// Paper 001's multi-fragment step as it stands (TreeAssembly, host/assembly.h).
Assembly TreeAssembly(int n, const std::vector<PairMatch>& matches, double tau) {
  Assembly out;
  out.assembly_from_fragment.assign(std::size_t(n), Rigid3d::Identity());
  out.component.assign(std::size_t(n), -1);
  out.edge_use.assign(matches.size(), EdgeUse::kNotCredible);
  std::vector<ScoredEdge> edges;
  for (const PairMatch& m : matches) edges.push_back({m.a, m.b, m.credible ? m.score : 0});
  std::vector<std::vector<std::pair<int, int>>> adjacent(static_cast<std::size_t>(n));  // (other, match)
  for (int e : MinimumSpanningTree(n, edges, tau)) {
    out.edge_use[std::size_t(e)] = EdgeUse::kTree;
    adjacent[std::size_t(matches[std::size_t(e)].a)].emplace_back(matches[std::size_t(e)].b, e);
    adjacent[std::size_t(matches[std::size_t(e)].b)].emplace_back(matches[std::size_t(e)].a, e);
  }
  for (std::size_t e = 0; e < matches.size(); ++e)
    if (out.edge_use[e] != EdgeUse::kTree && matches[e].credible && matches[e].score > tau)
      out.edge_use[e] = EdgeUse::kLoop;  // left out of the tree (a cycle), as §3.6 says
  // Each tree's poses, composed from its first piece outward; pieces alone are not placed.
  for (int root = 0; root < n; ++root) {
    if (out.component[std::size_t(root)] >= 0 || adjacent[std::size_t(root)].empty()) continue;
    const int c = out.components++;
    std::vector<int> stack{root};
    out.component[std::size_t(root)] = c;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      for (const auto& [v, e] : adjacent[std::size_t(u)]) {
        if (out.component[std::size_t(v)] >= 0) continue;
        const PairMatch& m = matches[std::size_t(e)];
        // b_from_a maps a into b: the child's pose is its parent's composed with it.
        const Rigid3d parent_from_child = m.a == v ? m.b_from_a : m.b_from_a.inverse();
        out.assembly_from_fragment[std::size_t(v)] = out.assembly_from_fragment[std::size_t(u)] * parent_from_child;
        out.component[std::size_t(v)] = c;
        stack.push_back(v);
      }
    }
  }
  return out;
}

}  // namespace sherd
