// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/fusion.h"

#include <tbb/parallel_for.h>

#include <array>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"

namespace sherd {

void FusionOptions::Check() const { SHERD_CHECK_INPUT(cell_mm > 0, "fusion: cell size must be positive"); }

namespace {

struct Accumulator {
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero(), color = Eigen::Vector3d::Zero();
  double weight = 0;
  void Add(const PointCloud& c, std::size_t i, double w) {
    position += w * c.positions[i].cast<double>();
    normal += w * c.normals[i].cast<double>();
    if (c.HasColors()) color += w * Eigen::Vector3d(c.colors[i][0], c.colors[i][1], c.colors[i][2]);
    weight += w;
  }
};

}  // namespace

PointCloud FuseViews(const std::vector<PointCloud>& views, const FusionOptions& o, FusionReport* report) {
  o.Check();
  PointCloud all;
  bool colors = !views.empty();
  for (const auto& v : views) colors = colors && v.HasColors();
  for (std::size_t k = 0; k < views.size(); ++k) {
    const PointCloud& v = views[k];
    SHERD_CHECK_INPUT(v.HasNormals(), "fusion: view ", k, " has no normals");
    all.positions.insert(all.positions.end(), v.positions.begin(), v.positions.end());
    all.normals.insert(all.normals.end(), v.normals.begin(), v.normals.end());
    if (colors) all.colors.insert(all.colors.end(), v.colors.begin(), v.colors.end());
    if (v.HasQuality())
      all.quality.insert(all.quality.end(), v.quality.begin(), v.quality.end());
    else
      all.quality.insert(all.quality.end(), v.size(), 1.0f);
  }
  PointCloud out;
  if (all.empty()) return out;
  const CellGrid grid(all.positions, o.cell_mm);
  // Up to two points per cell: those facing like the cell's first point, and the rest.
  std::vector<std::array<Accumulator, 2>> cells(grid.cells());
  tbb::parallel_for(std::size_t(0), grid.cells(), [&](std::size_t c) {
    const Eigen::Vector3f reference = all.normals[grid.order()[grid.begin(c)]];
    for (std::uint32_t k = grid.begin(c); k < grid.end(c); ++k) {
      const std::uint32_t p = grid.order()[k];
      const double w = std::max(all.quality[p], 1e-6f);
      cells[c][all.normals[p].dot(reference) >= 0 ? 0 : 1].Add(all, p, w);
    }
  });
  for (const auto& cell : cells)
    for (const auto& a : cell) {
      if (a.weight <= 0) continue;
      out.positions.push_back((a.position / a.weight).cast<float>());
      const double len = a.normal.norm();
      out.normals.push_back(len > 0 ? Eigen::Vector3f((a.normal / len).cast<float>()) : Eigen::Vector3f::UnitZ());
      if (colors) {
        const Eigen::Vector3d c = a.color / a.weight;
        out.colors.push_back(Rgb{std::uint8_t(std::lround(c.x())), std::uint8_t(std::lround(c.y())), std::uint8_t(std::lround(c.z()))});
      }
      out.quality.push_back(float(a.weight));
    }
  if (report) report->input_points = long(all.size()), report->output_points = long(out.size());
  return out;
}

}  // namespace sherd
