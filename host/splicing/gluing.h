// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A conservator's gluing order for an assembly: the two pieces that hold best first, then at
// each step the piece that holds best onto the group already glued (Prim's order over the
// contacts the assembly rests on: its spanning tree's and loops' matches, the pieces placed
// against open breaks and the groups joined as wholes, each weighed by its contact area).
// With the joint each step makes: where it lies and which side shows it.

#include <Eigen/Core>
#include <vector>

namespace sherd {

struct SpliceResult;

struct GluingStep {
  int fragment = 0;          // the piece glued at this step (the first step: the piece to start from)
  std::vector<int> onto;     // the glued pieces it meets, most contact first
  double contact_mm2 = 0;    // its contact with them
  Eigen::Vector3d joint = Eigen::Vector3d::Zero();    // the joint's centre, assembly frame
  Eigen::Vector3d outside = Eigen::Vector3d::UnitZ(); // unit: where to look at the joint from
};

struct GluingPlan {
  int component = 0;
  std::vector<GluingStep> steps;  // every piece of the component once
};

// One plan per component of the assembly (component 0 first).
std::vector<GluingPlan> PlanGluing(const SpliceResult& result);

}  // namespace sherd
