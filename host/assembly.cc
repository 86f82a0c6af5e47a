// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/assembly.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <set>

#include "common/error.h"
#include "common/icp.h"
#include "host/open_breaks.h"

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

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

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

Assembly Assemble(const std::vector<AnalysedFragment>& f, const std::vector<FragmentFeatures>& feat,
                  const std::vector<PairMatch>& matches, const AssemblyOptions& o, const MatchOptions& match) {
  o.Check();
  match.Check();
  const int n = int(f.size());
  SHERD_CHECK_INPUT(int(feat.size()) == n, "assembly: ", feat.size(), " feature sets for ", n, " fragments");
  Assembly out;
  out.assembly_from_fragment.assign(std::size_t(n), Rigid3d::Identity());
  out.edge_use.assign(matches.size(), EdgeUse::kNotCredible);
  std::vector<Sphere> sphere;
  for (const auto& x : f) sphere.push_back(Bound(x));
  double s = 0;
  for (const auto& x : f) s = std::max(s, x.spacing_mm);

  // Groups: members and group_from_fragment (kept in assembly_from_fragment).
  std::vector<int> group(f.size());
  std::iota(group.begin(), group.end(), 0);
  std::vector<std::vector<int>> members(f.size());
  for (int i = 0; i < n; ++i) members[std::size_t(i)] = {i};
  auto& pose = out.assembly_from_fragment;

  auto collides = [&](int m, const Rigid3d& world_from_m, int k) {
    const Rigid3d& world_from_k = pose[std::size_t(k)];
    if (!Near(sphere[std::size_t(m)], world_from_m, sphere[std::size_t(k)], world_from_k, 3 * s)) return false;
    const Contact c = MeasureContact(f[std::size_t(m)], feat[std::size_t(m)], f[std::size_t(k)], feat[std::size_t(k)],
                                     world_from_k.inverse() * world_from_m, match.contact * s, 4);
    const double smaller = std::min(f[std::size_t(m)].area_mm2, f[std::size_t(k)].area_mm2);
    return c.penetration_mm2 > o.collision_share * smaller + 0.15 * c.contact_mm2;
  };

  // Whether group `moved`, moved by keep_from_moved, pushes a piece into a piece of `keep`.
  auto groups_clash = [&](int moved, const Rigid3d& keep_from_moved, int keep) {
    for (int x : members[std::size_t(moved)])
      for (int k : members[std::size_t(keep)])
        if (collides(x, keep_from_moved * pose[std::size_t(x)], k)) return true;
    return false;
  };
  // Group `moved` into `keep`, moved by keep_from_moved.
  auto merge = [&](int moved, const Rigid3d& keep_from_moved, int keep) {
    for (int x : members[std::size_t(moved)]) {
      pose[std::size_t(x)] = keep_from_moved * pose[std::size_t(x)];
      group[std::size_t(x)] = keep;
      members[std::size_t(keep)].push_back(x);
    }
    members[std::size_t(moved)].clear();
  };

  std::vector<std::size_t> order(matches.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return matches[x].score > matches[y].score; });
  for (std::size_t e : order) {
    const PairMatch& m = matches[e];
    if (!m.credible) continue;
    const int ga = group[std::size_t(m.a)], gb = group[std::size_t(m.b)];
    if (ga == gb) {
      // Loop: does the measured b_from_a agree with the group's poses?
      const Rigid3d predicted = pose[std::size_t(m.b)].inverse() * pose[std::size_t(m.a)];
      const Rigid3d err = predicted.inverse() * m.b_from_a;
      const double moved = (err * sphere[std::size_t(m.a)].centre - sphere[std::size_t(m.a)].centre).norm();
      const bool agrees = RotationAngle(err) * 180 / M_PI <= o.loop_rotation_deg && moved <= o.loop_translation * s;
      out.edge_use[e] = agrees ? EdgeUse::kLoop : EdgeUse::kInconsistent;
      continue;
    }
    // Join the smaller group to the larger, through this edge.
    const bool keep_b = members[std::size_t(gb)].size() >= members[std::size_t(ga)].size();
    const int keep = keep_b ? gb : ga, moved_group = keep_b ? ga : gb;
    const Rigid3d keep_from_moved =
        keep_b ? Rigid3d(pose[std::size_t(m.b)] * m.b_from_a * pose[std::size_t(m.a)].inverse())
               : Rigid3d(pose[std::size_t(m.a)] * m.b_from_a.inverse() * pose[std::size_t(m.b)].inverse());
    if (groups_clash(moved_group, keep_from_moved, keep)) {
      out.edge_use[e] = EdgeUse::kCollision;
      continue;
    }
    merge(moved_group, keep_from_moved, keep);
    out.edge_use[e] = EdgeUse::kTree;
  }

  // Pieces that really meet (break on break, over more than a graze), at their poses now.
  auto meets = [&](int a, int b) {
    if (!Near(sphere[std::size_t(a)], pose[std::size_t(a)], sphere[std::size_t(b)], pose[std::size_t(b)], 3 * s))
      return false;
    const Contact c = MeasureContact(f[std::size_t(a)], feat[std::size_t(a)], f[std::size_t(b)], feat[std::size_t(b)],
                                     pose[std::size_t(b)].inverse() * pose[std::size_t(a)], match.contact * s, 4);
    return c.contact_mm2 >=
           std::max(50 * s * s, match.min_contact_share *
                                    std::min(f[std::size_t(a)].fracture_area_mm2, f[std::size_t(b)].fracture_area_mm2));
  };

  // Simultaneous refinement: every touching pair of a group (not only the tree's edges)
  // gives an ICP contact; a pose graph balances them all.
  auto refine = [&](const std::vector<int>& mem) {
    PoseGraphReport report;
    int contacts = 0;
    for (int round = 0; round < o.refine_rounds; ++round) {
      std::vector<Rigid3d> nodes;
      for (int x : mem) nodes.push_back(pose[std::size_t(x)]);
      std::vector<PoseGraphEdge> edges;
      for (std::size_t i = 0; i < mem.size(); ++i)
        for (std::size_t j = 0; j < mem.size(); ++j) {
          if (i == j) continue;
          const int a = mem[i], b = mem[j];
          const FragmentFeatures& fa = feat[std::size_t(a)];
          const FragmentFeatures& fb = feat[std::size_t(b)];
          if (fa.fracture().size() < 30 || !fb.dense_index) continue;
          // Only pieces that really meet, and only break against break: a neighbour's
          // intact wall a few millimetres off would pull the piece sideways.
          if (!meets(a, b)) continue;
          const Rigid3d init = pose[std::size_t(b)].inverse() * pose[std::size_t(a)];
          IcpOptions icp;
          icp.max_correspondence_mm = s;
          icp.kernel_scale_mm = 0.3 * s;
          icp.max_iterations = 15;
          icp.max_normal_angle_deg = 60;
          IcpResult r;
          try {
            r = AlignPointToPlane(fa.fracture(), fb.dense(), *fb.dense_index, init, icp);
          } catch (const Error&) {
            continue;
          }
          if (r.correspondences < 50) continue;
          PoseGraphEdge edge;
          edge.i = int(j), edge.j = int(i);
          edge.i_from_j = r.target_from_source;
          edge.information = IcpInformation(fa.fracture(), fb.dense(), *fb.dense_index, r.target_from_source,
                                            icp.max_correspondence_mm, icp);
          edges.push_back(edge);
        }
      if (edges.empty()) break;
      PoseGraphOptions pg;
      pg.fixed_node = 0;
      report = OptimisePoseGraph(&nodes, edges, pg);
      for (std::size_t i = 0; i < mem.size(); ++i) pose[std::size_t(mem[i])] = nodes[i];
      if (round + 1 == o.refine_rounds) contacts = int(edges.size());
    }
    return std::make_pair(report, contacts);
  };

  // Groups of two or more pieces, largest first (ties in index order).
  auto groups_by_size = [&] {
    std::vector<int> gs;
    for (int g = 0; g < n; ++g)
      if (members[std::size_t(g)].size() >= 2) gs.push_back(g);
    std::stable_sort(gs.begin(), gs.end(),
                     [&](int x, int y) { return members[std::size_t(x)].size() > members[std::size_t(y)].size(); });
    return gs;
  };

  // Second chance for the pieces still alone, against each group's open breaks, largest
  // group first; a group that gains a piece offers its open breaks anew.
  auto fill_gaps = [&] {
    for (bool placed = true; placed;) {
      placed = false;
      for (int g : groups_by_size()) {
        const AnalysedFragment open = OpenBreaks(f, feat, pose, members[std::size_t(g)], 1.5 * s);
        const FragmentFeatures open_features = DescribeFragment(open, match);
        for (int x = 0; x < n && !placed; ++x) {
          if (members[std::size_t(group[std::size_t(x)])].size() != 1) continue;
          const PairMatch m = MatchPair(f[std::size_t(x)], feat[std::size_t(x)], open, open_features, match);
          if (!m.credible) continue;
          bool clash = false;
          for (int k : members[std::size_t(g)])
            if ((clash = collides(x, m.b_from_a, k))) break;
          if (clash) continue;
          pose[std::size_t(x)] = m.b_from_a;
          GapFill fill{x, m.contact, {}};
          for (int k : members[std::size_t(g)])
            if (meets(x, k)) fill.touches.push_back(k);
          members[std::size_t(g)].push_back(x);
          members[std::size_t(x)].clear();
          group[std::size_t(x)] = g;
          out.gap_fills.push_back(fill);
          placed = true;
        }
        if (placed) break;
      }
    }
  };
  auto alone = [&] {
    return std::any_of(members.begin(), members.end(), [](const std::vector<int>& m) { return m.size() == 1; });
  };
  if (o.fill_gaps) {
    fill_gaps();
    // Matched against a group's breaks all at once, a piece's residual reads every
    // member's small error together: on the amphora scanned in ten pieces, 0.114 mm at the
    // tree's poses, over the 0.104 mm limit, and 0.089 mm once the group's poses agree. So
    // where a piece is still alone, the groups are refined and it is tried again.
    if (o.refine && alone()) {
      const std::vector<Rigid3d> before = pose;
      const std::size_t filled = out.gap_fills.size();
      for (int g : groups_by_size()) refine(members[std::size_t(g)]);
      fill_gaps();
      // Nothing placed: back to the poses the rest would have had without the lone pieces,
      // so that a piece left out (an intruder) changes nothing else.
      if (out.gap_fills.size() == filled) pose = before;
    }
  }

  // Groups that no match joined, matched as wholes: one group's open breaks against the
  // other's, so that every break between them counts together. Pairwise, each of those
  // breaks may be too small, or too little seen, for its pose to be found or believed (the
  // sherd scanned in ten pieces ended in four groups, each right). Largest groups first; a
  // join offers the joined group's open breaks anew.
  auto join_groups = [&] {
    // Each group's open breaks, made again only when the group changes; on the heap, for
    // the features' indices refer to their fragment's points in place.
    std::map<int, std::pair<std::unique_ptr<AnalysedFragment>, FragmentFeatures>> open;
    std::set<std::pair<int, int>> refused;  // tried and not joined, while neither changed
    for (bool joined = true; joined;) {
      joined = false;
      const std::vector<int> gs = groups_by_size();
      for (int g : gs) {
        if (open.count(g)) continue;
        auto a = std::make_unique<AnalysedFragment>(OpenBreaks(f, feat, pose, members[std::size_t(g)], 1.5 * s));
        FragmentFeatures features = DescribeFragment(*a, match);
        open.emplace(g, std::make_pair(std::move(a), std::move(features)));
      }
      for (std::size_t i = 0; i < gs.size() && !joined; ++i)
        for (std::size_t j = i + 1; j < gs.size() && !joined; ++j) {
          const int kept = gs[i], moved = gs[j];
          if (refused.count({kept, moved})) continue;
          const auto& [a, fa] = open.at(moved);
          const auto& [b, fb] = open.at(kept);
          const PairMatch m = MatchPair(*a, fa, *b, fb, match);
          if (!m.credible || groups_clash(moved, m.b_from_a, kept)) {
            refused.insert({kept, moved});
            continue;
          }
          GroupJoin join{members[std::size_t(moved)], m.contact, {}};
          const std::vector<int> kept_members = members[std::size_t(kept)];
          merge(moved, m.b_from_a, kept);
          for (int x : join.moved)
            for (int k : kept_members)
              if (meets(x, k)) join.touches.emplace_back(x, k);
          out.group_joins.push_back(std::move(join));
          open.erase(kept), open.erase(moved);
          for (auto it = refused.begin(); it != refused.end();)
            it = it->first == kept || it->second == kept || it->first == moved || it->second == moved
                     ? refused.erase(it)
                     : std::next(it);
          joined = true;
        }
    }
  };
  if (o.join_groups) {
    join_groups();
    // A joined group has new open breaks where a piece still alone may fit.
    if (o.fill_gaps && !out.group_joins.empty() && alone()) fill_gaps();
  }

  // Components: groups of two or more, largest first; singletons are not placed.
  const std::vector<int> groups = groups_by_size();
  out.component.assign(std::size_t(n), -1);
  out.components = int(groups.size());
  for (int c = 0; c < out.components; ++c)
    for (int x : members[std::size_t(groups[std::size_t(c)])]) out.component[std::size_t(x)] = c;

  if (o.refine)
    for (int c = 0; c < out.components; ++c) {
      const auto [report, contacts] = refine(members[std::size_t(groups[std::size_t(c)])]);
      out.refinement.push_back(report);
      out.contacts += contacts;
    }

  // The assembly frame is the largest component's first piece's own frame; other
  // components are set beside it so that none overlaps another in the picture.
  double offset = 0;
  for (int c = 0; c < out.components; ++c) {
    const std::vector<int>& mem = members[std::size_t(groups[std::size_t(c)])];
    const Rigid3d to_anchor = pose[std::size_t(mem[0])].inverse();
    BoundingBox box;
    for (int x : mem) {
      pose[std::size_t(x)] = to_anchor * pose[std::size_t(x)];
      for (const auto& p : f[std::size_t(x)].sample.positions) box.Extend(pose[std::size_t(x)] * p.cast<double>());
    }
    if (c > 0) {
      Rigid3d shift = Rigid3d::Identity();
      shift.translation().x() = offset - box.min.x() + 20;
      for (int x : mem) pose[std::size_t(x)] = shift * pose[std::size_t(x)];
      offset += box.Size().x() + 20;
    } else {
      offset = box.max.x();
    }
  }
  return out;
}

}  // namespace sherd
