// SPDX-License-Identifier: GPL-3.0-or-later
// The completion's section of report.html: the ghost beside the pieces, and its figures.
#include <cmath>
#include <sstream>

#include "common/io/image_io.h"
#include "common/io/ply.h"
#include "host/drawing/completion.h"
#include "host/splicing/splice.h"
#include "host/splicing/splice_report.h"

namespace sherd {
namespace fs = std::filesystem;

namespace {

struct Pieces {
  PointCloud cloud;  // in the assembly frame
  std::vector<std::uint8_t> intact;
  std::vector<const PointCloud*> samples;
  std::vector<Rigid3d> poses;
  std::vector<Rgb> colours;
  double spacing_mm = 0;
};

Pieces Gather(const SpliceResult& r, int component) {
  Pieces p;
  for (std::size_t i = 0; i < r.fragments.size(); ++i) {
    if (r.assembly.component[i] != component) continue;
    const AnalysedFragment& f = r.fragments[i];
    PointCloud s = f.sample;
    TransformCloud(&s, r.assembly.assembly_from_fragment[i]);
    p.cloud.Append(s);
    for (std::size_t k = 0; k < f.sample.size(); ++k) p.intact.push_back(k < f.fracture.size() ? !f.fracture[k] : 1);
    p.samples.push_back(&f.sample), p.poses.push_back(r.assembly.assembly_from_fragment[i]);
    p.colours.push_back(FragmentColour(int(i)));
    p.spacing_mm = std::max(p.spacing_mm, f.spacing_mm);
  }
  return p;
}

// Two pictures looking across the axis, axis up: at the missing part, then a quarter turn on.
void Pictures(const Pieces& p, const Completion& c, const fs::path& pictures, int component, std::ostringstream& h) {
  const Axis& a = c.profile.fit.axis;
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  for (const auto& x : c.ghost.positions) mid += x.cast<double>() / double(c.ghost.size());
  Eigen::Vector3d towards = mid - a.point - (mid - a.point).dot(a.direction) * a.direction;
  if (towards.norm() < 1e-9) towards = a.direction.unitOrthogonal();
  towards.normalize();
  const Eigen::Vector3d centre = a.point + (mid - a.point).dot(a.direction) * a.direction;
  // The outer wall's ghost only: the pictures look from outside.
  PointCloud outside;
  outside.positions.assign(c.ghost.positions.begin(), c.ghost.positions.begin() + std::ptrdiff_t(c.outer_points));
  outside.normals.assign(c.ghost.normals.begin(), c.ghost.normals.begin() + std::ptrdiff_t(c.outer_points));
  std::vector<const PointCloud*> clouds = p.samples;
  std::vector<Rgb> colours = p.colours;
  std::vector<Rigid3d> poses = p.poses;
  clouds.push_back(&outside), poses.push_back(Rigid3d::Identity()), colours.push_back(Rgb{222, 222, 230});
  const Eigen::Vector3d eyes[2] = {towards, a.direction.cross(towards)};
  for (int v = 0; v < 2; ++v) {
    const std::string file = "completion" + std::to_string(component) + "_view" + std::to_string(v) + ".png";
    const Rigid3d view_from_world = LookAt(centre + 1000 * eyes[v], centre, a.direction).inverse();
    WriteImage(pictures / file, RenderSplats(clouds, poses, colours, view_from_world, 360, 300));
    h << "<img src='report/" << file << "' width='360' height='300'>";
  }
}

void Figures(const Completion& c, const std::string& unit, std::ostringstream& h) {
  h << "<p>Missing: " << std::lround(100 * c.missing_share) << " % of the outer wall between the pieces' lowest and "
       "highest points (pale grey). Height " << std::round(10 * c.height_mm) / 10 << unit << ", largest diameter "
    << std::round(10 * c.profile.max_diameter_mm) / 10 << unit;
  if (c.profile.rim)
    h << ", rim diameter " << std::round(10 * c.profile.rim->diameter_mm) / 10 << unit;
  if (c.profile.bottom.intact)
    h << ", base diameter " << std::round(10 * c.profile.bottom.diameter_mm) / 10 << unit;
  if (c.capacity_ml && unit == " mm") h << ", capacity " << std::lround(*c.capacity_ml) << " ml (to the lip)";
  h << ". Axis fitted to " << std::lround(100 * c.profile.fit.inlier_share) << " % of the intact surface, "
    << std::round(100 * c.profile.fit.rms_mm) / 100 << unit << " RMS.</p>\n";
}

}  // namespace

std::string CompletionReportSection(const SpliceResult& r, const fs::path& out) {
  std::ostringstream h;
  h << "<h2>Completion from symmetry</h2>\n<p>Where the assembled pieces are a body of revolution, their profile "
       "turned about its axis shows the vessel they come from, at the heights the pieces reach; its part that no "
       "piece holds is drawn pale grey (the ghost, also in completion_<i>C</i>.ply).</p>\n";
  const std::string unit = r.units == "mm" ? " mm" : " units";
  for (int comp = 0; comp < r.assembly.components; ++comp) {
    const Pieces p = Gather(r, comp);
    if (p.cloud.empty()) continue;
    h << "<h3>Component " << comp << "</h3>\n";
    const Completion c = CompleteBySymmetry(p.cloud, p.intact, p.spacing_mm);
    if (!c.ok) {
      h << "<p>Not completed: " << Escape(c.why) << ".</p>\n";
      continue;
    }
    Figures(c, unit, h);
    if (!c.ghost.empty()) {
      WritePly(out / ("completion_" + std::to_string(comp) + ".ply"), c.ghost);
      Pictures(p, c, out / "report", comp, h);
    }
    h << "\n";
  }
  return h.str();
}

}  // namespace sherd
