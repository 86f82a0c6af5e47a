// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/open_breaks.h"

#include <algorithm>

#include "common/base/error.h"

namespace sherd {

namespace {

// Whether `p` (in the group's frame) lies on the fracture of a member other than `self`.
// `from_group[k]` is member k's fragment_from_group.
bool OnOtherBreak(const Eigen::Vector3d& p, int self, const std::vector<AnalysedFragment>& f,
                  const std::vector<FragmentFeatures>& feat, const std::vector<Rigid3d>& from_group,
                  const std::vector<int>& members, float touch2) {
  for (int k : members) {
    if (k == self || !feat[std::size_t(k)].sample_index) continue;
    const Eigen::Vector3f q = (from_group[std::size_t(k)] * p).cast<float>();
    std::uint32_t j = 0;
    float d2 = 0;
    if (feat[std::size_t(k)].sample_index->NearestWithin(q, touch2, &j, &d2) && f[std::size_t(k)].fracture[j])
      return true;
  }
  return false;
}

}  // namespace

AnalysedFragment OpenBreaks(const std::vector<AnalysedFragment>& f, const std::vector<FragmentFeatures>& feat,
                            const std::vector<Rigid3d>& pose, const std::vector<int>& members, double touch_mm) {
  SHERD_CHECK_INPUT(f.size() == feat.size() && f.size() == pose.size(), "open breaks: ", f.size(), " fragments, ",
                    feat.size(), " feature sets, ", pose.size(), " poses");
  SHERD_CHECK_INPUT(!members.empty(), "open breaks: a group without members");
  for (int x : members)
    SHERD_CHECK_INPUT(x >= 0 && std::size_t(x) < f.size(), "open breaks: member ", x, " of ", f.size(), " fragments");
  AnalysedFragment g;
  g.name = "group of " + f[std::size_t(members.front())].name;
  const float touch2 = float(touch_mm * touch_mm);
  std::vector<Rigid3d> from_group(pose.size(), Rigid3d::Identity());
  for (int x : members) from_group[std::size_t(x)] = pose[std::size_t(x)].inverse();
  for (int x : members) {
    const AnalysedFragment& a = f[std::size_t(x)];
    const Rigid3d& t = pose[std::size_t(x)];
    const Eigen::Matrix3f r = t.linear().cast<float>();
    g.spacing_mm = std::max(g.spacing_mm, a.spacing_mm);
    for (std::size_t i = 0; i < a.sample.size(); ++i) {
      const Eigen::Vector3d p = t * a.sample.positions[i].cast<double>();
      if (a.fracture[i] && OnOtherBreak(p, x, f, feat, from_group, members, touch2)) continue;
      g.sample.positions.push_back(p.cast<float>());
      g.sample.normals.push_back(r * a.sample.normals[i]);
      g.k1.push_back(a.k1[i]), g.k2.push_back(a.k2[i]), g.roughness.push_back(a.roughness[i]);
      g.fracture.push_back(a.fracture[i]), g.feature_line.push_back(a.feature_line[i]);
      g.rim.push_back(a.rim.empty() ? 0 : a.rim[i]);
    }
    // Dense points where the sample's are kept: on the member's open breaks.
    const FragmentFeatures& fx = feat[std::size_t(x)];
    for (std::size_t i = 0; i < fx.dense().size(); ++i) {
      const Eigen::Vector3d p = t * fx.dense().positions[i].cast<double>();
      if (OnOtherBreak(p, x, f, feat, from_group, members, touch2)) continue;
      g.input.positions.push_back(p.cast<float>());
      g.input.normals.push_back(r * fx.dense().normals[i]);
    }
    g.segmented = g.segmented && a.segmented;
  }
  const double cell = g.spacing_mm * g.spacing_mm;
  g.area_mm2 = double(g.sample.size()) * cell;
  g.fracture_area_mm2 = double(std::count(g.fracture.begin(), g.fracture.end(), 1)) * cell;
  return g;
}

}  // namespace sherd
