// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/drawing/draw.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/base/error.h"
#include "host/splicing/splice.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The median distance to the nearest neighbour over up to 2000 points.
double OwnSpacing(const std::vector<Eigen::Vector3f>& pts) {
  const KnnIndex index(pts);
  std::vector<float> d;
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 2000);
  for (std::size_t i = 0; i < pts.size(); i += stride) {
    index.Knn(pts[i], 2, &nb, &d2);
    if (d2.size() == 2 && d2[1] > 0) d.push_back(std::sqrt(d2[1]));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
  return d[d.size() / 2];
}

// Feature lines leave the breaks alone (they are stippled): each line is cut where it
// crosses a fracture face.
std::vector<FeatureLine> OffTheBreaks(const std::vector<FeatureLine>& lines, const AnalysedFragment& m) {
  if (std::none_of(m.fracture.begin(), m.fracture.end(), [](std::uint8_t f) { return f != 0; })) return lines;
  const KnnIndex index(m.sample.positions);
  std::vector<FeatureLine> out;
  for (const auto& line : lines) {
    FeatureLine run = line;
    run.points.clear();
    for (const auto& p : line.points) {
      if (!m.fracture[index.Nearest(p)]) {
        run.points.push_back(p);
        continue;
      }
      if (run.points.size() >= 3) out.push_back(run);
      run.points.clear();
    }
    if (run.points.size() >= 3) out.push_back(run);
  }
  return out;
}

std::vector<FeatureLine> BreakLines(const AnalysedFragment& m) {
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < m.sample.size(); ++i)
    if (!m.feature_line.empty() && m.feature_line[i]) pts.push_back(m.sample.positions[i]);
  std::vector<FeatureLine> out;
  for (auto& path : LinkPoints(pts, 2.5 * m.spacing_mm, 8 * m.spacing_mm))
    out.push_back({LineKind::kBreak, std::move(path), 0});
  return out;
}

std::vector<std::uint8_t> Intact(const AnalysedFragment& m) {
  std::vector<std::uint8_t> intact(m.sample.size(), 1);
  for (std::size_t i = 0; i < intact.size() && i < m.fracture.size(); ++i) intact[i] = !m.fracture[i];
  return intact;
}

// The mean outward normal of the intact surface: near zero for a closed object, the outer
// face's for an open fragment.
Eigen::Vector3d Outward(const AnalysedFragment& m) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < m.sample.size(); ++i)
    if (m.fracture.empty() || !m.fracture[i]) sum += m.sample.normals[i].cast<double>(), ++n;
  sum /= double(std::max<std::size_t>(1, n));
  return sum.norm() > 0.3 ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d::Zero();
}

// A body of revolution: most normals meet one axis, closely for the object's size.
bool OfRevolution(const AxisFit& fit, const PointCloud& s) {
  return fit.ok && fit.inlier_share > 0.7 && fit.rms_mm < 0.01 * s.Bounds().Size().norm();
}

// Breaks are told from intact surface at splicing's own scale (a millimetre, or 12 000
// points over the model), where a break's roughness shows; finer, a break looks smooth.
double SegmentationSpacing(const AnalysedFragment& m, double spacing) {
  const double area = m.mesh.empty() ? double(m.input.size()) * std::pow(OwnSpacing(m.input.positions), 2)
                                     : m.mesh.SurfaceArea();
  return std::max(spacing, std::min(1.0, std::sqrt(area / 12000)));
}

// The labels of a coarser analysis carried to each point of the finer sample (its nearest).
std::vector<std::uint8_t> Transfer(const AnalysedFragment& coarse, const PointCloud& fine) {
  const KnnIndex index(coarse.sample.positions);
  std::vector<std::uint8_t> label(fine.size(), 0);
  for (std::size_t i = 0; i < fine.size(); ++i) label[i] = coarse.fracture[index.Nearest(fine.positions[i])];
  return label;
}

// "mm", or "units" for data not taken for millimetres (splice's rule: unit-normalised data).
std::string Units(const AnalysedFragment& m) {
  return DecideUnits({m}, "auto") == "mm" ? "mm" : "units";
}

}  // namespace

void ModelOptions::Check() const {
  SHERD_CHECK_INPUT(spacing_mm >= 0, "the spacing must be >= 0 (0: automatic)");
  SHERD_CHECK_INPUT(max_points >= 1000, "max_points must be at least 1000");
}

void DrawOptions::Check() const {
  model.Check();
  lines.Check();
  SHERD_CHECK_INPUT(scale >= 0, "the scale must be >= 0 (0: automatic)");
  for (const auto& v : views)
    SHERD_CHECK_INPUT(v == "front" || v == "side" || v == "top", "unknown view '", v, "' (front, side, top)");
  SHERD_CHECK_INPUT(!views.empty(), "no view to draw");
}

double ModelSpacing(const AnalysedFragment& m, const ModelOptions& o) {
  if (o.spacing_mm > 0) return o.spacing_mm;
  const double n = double(o.max_points);
  if (!m.mesh.empty()) {
    const double area = m.mesh.SurfaceArea();
    return std::max(std::sqrt(area / double(std::max<std::size_t>(1, m.mesh.vertices.size()))), std::sqrt(area / n));
  }
  const double own = OwnSpacing(m.input.positions);
  SHERD_CHECK_INPUT(own > 0, m.file.string(), ": the points have no spacing (all at one place?)");
  return own * std::max(1.0, std::sqrt(double(m.input.size()) / n));
}

AnalysedFragment LoadModel(const fs::path& file, const ModelOptions& o) {
  o.Check();
  AnalysedFragment m = ReadFragment(file);
  AnalysisOptions a;
  a.spacing_mm = ModelSpacing(m, o);
  a.shape = false;
  AnalysedFragment coarse = m;
  AnalyseFragment(&m, a);
  if (o.breaks) {
    a.spacing_mm = SegmentationSpacing(m, a.spacing_mm);
    a.shape = true;
    AnalyseFragment(&coarse, a);
    Relabel(&m, coarse.segmented ? Transfer(coarse, m.sample) : std::vector<std::uint8_t>(m.sample.size(), 0));
  }
  return m;
}

DrawnModel DrawModel(const fs::path& file, const DrawOptions& o) {
  o.Check();
  DrawnModel d;
  auto t = Clock::now();
  d.model = LoadModel(file, o.model);
  d.seconds_load = Since(t);
  t = Clock::now();
  d.features = FindFeatureLines(d.model.sample, d.model.spacing_mm, o.lines);
  d.features.lines = OffTheBreaks(d.features.lines, d.model);
  d.breaks = BreakLines(d.model);
  d.seconds_lines = Since(t);
  t = Clock::now();
  ProfileOptions po;
  po.iterations = 15;
  d.axis = FitAxis(d.model.sample, Intact(d.model), po);
  // Up: the rotation axis of a body of revolution, else (zero) the views' own choice.
  const Eigen::Vector3d up = OfRevolution(d.axis, d.model.sample) ? d.axis.axis.direction : Eigen::Vector3d::Zero();
  std::vector<FeatureLine> all = d.features.lines;
  all.insert(all.end(), d.breaks.begin(), d.breaks.end());
  d.drawing.title = Cat(file.stem().string(), ": feature lines");
  d.drawing.scale = o.scale;
  d.drawing.units = Units(d.model);
  for (const ViewFrame& v : ChooseViews(d.model.sample, up, Outward(d.model)))
    if (std::find(o.views.begin(), o.views.end(), v.name) != o.views.end())
      d.drawing.panels.push_back(DrawView(d.model.sample, d.model.spacing_mm, all, d.model.fracture, v, o.view));
  d.seconds_views = Since(t);
  return d;
}

nlohmann::json DrawnModel::ToJson() const {
  nlohmann::json kinds = nlohmann::json::object();
  for (const auto* set : {&features.lines, &breaks})
    for (const auto& l : *set) {
      auto& k = kinds[ToString(l.kind)];
      if (k.is_null()) k = {{"lines", 0}, {"length_mm", 0.0}};
      k["lines"] = k.value("lines", 0) + 1;
      k["length_mm"] = k.value("length_mm", 0.0) + l.Length();
    }
  return {{"file", model.file.string()},
          {"points", model.sample.size()},
          {"spacing_mm", model.spacing_mm},
          {"threshold_per_mm", features.threshold},
          {"lines", kinds},
          {"of_revolution", OfRevolution(axis, model.sample)},
          {"seconds", {{"load", seconds_load}, {"lines", seconds_lines}, {"views", seconds_views}}}};
}

ProfiledModel ProfileModel(const fs::path& file, const ModelOptions& mo, const ProfileOptions& po) {
  ProfiledModel p;
  p.model = LoadModel(file, mo);
  p.profile = MeasureProfile(p.model.sample, Intact(p.model), p.model.spacing_mm, Eigen::Vector3d::UnitZ(), po);
  if (p.profile.fit.ok) {
    p.drawing.title = Cat(file.stem().string(), ": profile");
    p.drawing.units = Units(p.model);
    p.drawing.panels.push_back(ProfilePanel(p.profile, p.drawing.units));
  }
  return p;
}

}  // namespace sherd
