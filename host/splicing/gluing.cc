// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/gluing.h"

#include <algorithm>
#include <map>

#include "common/geometry/knn.h"
#include "host/splicing/splice.h"

namespace sherd {
namespace {

using Weights = std::map<std::pair<int, int>, double>;  // (smaller, larger) -> contact, mm^2

void Add(Weights* w, int a, int b, double contact) {
  if (a == b) return;
  (*w)[{std::min(a, b), std::max(a, b)}] += std::max(0.0, contact);
}

// The contacts the assembly rests on.
Weights Held(const SpliceResult& r) {
  const Assembly& as = r.assembly;
  Weights w;
  for (std::size_t k = 0; k < r.matches.size() && k < as.edge_use.size(); ++k)
    if (as.edge_use[k] == EdgeUse::kTree || as.edge_use[k] == EdgeUse::kLoop)
      Add(&w, r.matches[k].a, r.matches[k].b, r.matches[k].contact.contact_mm2);
  for (const GapFill& g : as.gap_fills)
    for (const int t : g.touches) Add(&w, g.fragment, t, g.contact.contact_mm2 / double(g.touches.size()));
  for (const GroupJoin& g : as.group_joins)
    for (const auto& [x, k] : g.touches) Add(&w, x, k, g.contact.contact_mm2 / double(g.touches.size()));
  return w;
}

double Between(const Weights& w, int a, int b) {
  const auto it = w.find({std::min(a, b), std::max(a, b)});
  return it == w.end() ? 0 : it->second;
}

std::vector<Eigen::Vector3f> Placed(const SpliceResult& r, int i) {
  std::vector<Eigen::Vector3f> out;
  const Rigid3d& t = r.assembly.assembly_from_fragment[std::size_t(i)];
  for (const auto& p : r.fragments[std::size_t(i)].sample.positions) out.push_back((t * p.cast<double>()).cast<float>());
  return out;
}

// Where the step's piece meets the glued ones (its points within two spacings of theirs),
// and the side it shows from: away from the component's centre.
void Joint(const SpliceResult& r, const std::vector<int>& glued, const Eigen::Vector3d& centre, GluingStep* step) {
  std::vector<Eigen::Vector3f> group;
  for (const int g : glued)
    for (const auto& p : Placed(r, g)) group.push_back(p);
  const std::vector<Eigen::Vector3f> piece = Placed(r, step->fragment);
  const double near = 2 * r.fragments[std::size_t(step->fragment)].spacing_mm;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), all = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  const KnnIndex index(group);
  for (const auto& p : piece) {
    all += p.cast<double>();
    std::uint32_t j;
    float d2;
    if (index.NearestWithin(p, float(near * near), &j, &d2)) sum += p.cast<double>(), ++n;
  }
  step->joint = n > 0 ? Eigen::Vector3d(sum / double(n)) : Eigen::Vector3d(all / double(std::max<std::size_t>(1, piece.size())));
  const Eigen::Vector3d away = step->joint - centre;
  step->outside = away.norm() > 1e-9 ? Eigen::Vector3d(away.normalized()) : Eigen::Vector3d::UnitZ();
}

// Prim's order over one component: the strongest contact's two pieces (the larger first),
// then the piece holding most onto the glued ones.
GluingPlan Plan(const SpliceResult& r, const Weights& w, int component) {
  GluingPlan plan;
  plan.component = component;
  std::vector<int> left;
  for (std::size_t i = 0; i < r.fragments.size(); ++i)
    if (r.assembly.component[i] == component) left.push_back(int(i));
  if (left.empty()) return plan;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  for (const int i : left)
    for (const auto& p : Placed(r, i)) centre += p.cast<double>(), ++count;
  centre /= double(std::max<std::size_t>(1, count));
  auto size = [&](int i) { return r.fragments[std::size_t(i)].sample.size(); };
  int first = left.front();
  double best = 0;
  for (const int a : left)
    for (const int b : left)
      if (a < b && Between(w, a, b) > best) best = Between(w, a, b), first = size(a) >= size(b) ? a : b;
  std::vector<int> glued = {first};
  left.erase(std::find(left.begin(), left.end(), first));
  plan.steps.push_back({first, {}, 0, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()});
  while (!left.empty()) {
    auto hold = [&](int i) {
      double h = 0;
      for (const int g : glued) h += Between(w, i, g);
      return h;
    };
    const auto next = std::max_element(left.begin(), left.end(), [&](int a, int b) {
      return hold(a) < hold(b) || (hold(a) == hold(b) && size(a) < size(b));
    });
    GluingStep step;
    step.fragment = *next;
    step.contact_mm2 = hold(*next);
    for (const int g : glued)
      if (Between(w, *next, g) > 0) step.onto.push_back(g);
    std::sort(step.onto.begin(), step.onto.end(), [&](int a, int b) { return Between(w, *next, a) > Between(w, *next, b); });
    Joint(r, glued, centre, &step);
    plan.steps.push_back(step);
    glued.push_back(*next);
    left.erase(next);
  }
  return plan;
}

}  // namespace

std::vector<GluingPlan> PlanGluing(const SpliceResult& r) {
  const Weights w = Held(r);
  std::vector<GluingPlan> plans;
  for (int c = 0; c < r.assembly.components; ++c) plans.push_back(Plan(r, w, c));
  return plans;
}

}  // namespace sherd
