// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/splice.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/ply.h"
#include "common/sl/calibration.h"
#include "host/splicing/splice_report.h"

namespace sherd {

namespace fs = std::filesystem;
using json = nlohmann::json;

void SpliceOptions::Check() const {
  SHERD_CHECK_INPUT(spacing_mm >= 0, "splice: spacing must be >= 0 (0 = automatic)");
  SHERD_CHECK_INPUT(points_per_fragment >= 500, "splice: at least 500 points per fragment");
  SHERD_CHECK_INPUT(small_points >= 0, "splice: small_points must be >= 0 (0: never sample finer)");
  SHERD_CHECK_INPUT(small_spacing > 0 && small_spacing <= 1, "splice: small_spacing must be in (0, 1]");
  match.Check();
  assembly.Check();
}

std::vector<fs::path> ExpandFragmentPaths(const std::vector<std::string>& args) {
  std::vector<fs::path> out;
  for (const auto& a : args) {
    const fs::path p(a);
    if (fs::is_directory(p)) {
      std::vector<fs::path> in;
      for (const auto& e : fs::directory_iterator(p)) {
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        if (e.is_regular_file() && (ext == ".ply" || ext == ".obj")) in.push_back(e.path());
      }
      std::sort(in.begin(), in.end());
      SHERD_CHECK_INPUT(!in.empty(), a, ": no PLY or OBJ files in this directory");
      out.insert(out.end(), in.begin(), in.end());
    } else {
      SHERD_CHECK_INPUT(fs::is_regular_file(p), a, ": no such file or directory");
      out.push_back(p);
    }
  }
  SHERD_CHECK_INPUT(out.size() >= 2, "splice needs two or more fragments, got ", out.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t j = i + 1; j < out.size(); ++j)
      SHERD_CHECK_INPUT(out[i].stem() != out[j].stem(), out[i].string(), " and ", out[j].string(),
                        ": two fragments with one name");
  return out;
}

SpliceResult Splice(const std::vector<fs::path>& files, const SpliceOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(files.size() >= 2, "splice needs two or more fragments, got ", files.size());
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  SpliceResult r;
  auto t0 = Clock::now();
  // Fragments are independent until matching: read and analyse them side by side (much
  // of each one's work is serial).
  r.fragments.resize(files.size());
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) { r.fragments[k] = ReadFragment(files[k]); });
  AnalysisOptions ao = o.analysis;
  ao.spacing_mm = o.spacing_mm > 0 ? o.spacing_mm : AutoSpacing(r.fragments, o.points_per_fragment);
  // Small fragments are sampled finer (SpliceOptions): counted on the sample alone, so
  // that they are analysed once.
  if (o.spacing_mm > 0 && o.small_points > 0) {
    std::vector<std::size_t> points(files.size());
    tbb::parallel_for(std::size_t(0), files.size(),
                      [&](std::size_t k) { points[k] = SampleSize(r.fragments[k], ao.spacing_mm); });
    if (std::accumulate(points.begin(), points.end(), std::size_t(0)) < std::size_t(o.small_points) * files.size())
      ao.spacing_mm *= o.small_spacing;
  }
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) { AnalyseFragment(&r.fragments[k], ao); });
  r.features.resize(files.size());
  tbb::parallel_for(std::size_t(0), files.size(),
                    [&](std::size_t k) { r.features[k] = DescribeFragment(r.fragments[k], o.match); });
  r.seconds_analysis = seconds(t0);

  t0 = Clock::now();
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < int(files.size()); ++a)
    for (int b = a + 1; b < int(files.size()); ++b) pairs.emplace_back(a, b);
  r.matches.resize(pairs.size());
  tbb::parallel_for(std::size_t(0), pairs.size(), [&](std::size_t k) {
    const auto [a, b] = pairs[k];
    PairMatch m = MatchPair(r.fragments[std::size_t(a)], r.features[std::size_t(a)], r.fragments[std::size_t(b)],
                            r.features[std::size_t(b)], o.match);
    m.a = a, m.b = b;
    r.matches[k] = m;
  });
  r.baseline = KMeansRetrievalScores(r.fragments);
  r.seconds_matching = seconds(t0);

  t0 = Clock::now();
  r.assembly = Assemble(r.fragments, r.features, r.matches, o.assembly, o.match);
  r.seconds_assembly = seconds(t0);
  return r;
}

namespace {

// How a match's two sides meet, as assembly.json gives it.
json ContactJson(const Contact& c, json j) {
  j["contact_mm2"] = c.contact_mm2, j["penetration_mm2"] = c.penetration_mm2, j["rms_mm"] = c.rms_mm;
  j["continuous_mm2"] = c.continuous_mm2, j["reversed_mm2"] = c.reversed_mm2, j["unseen_mm2"] = c.unseen_mm2;
  return j;
}

}  // namespace

json WriteSplice(const SpliceResult& r, const fs::path& out, const SpliceOptions& o) {
  fs::create_directories(out);
  const Assembly& as = r.assembly;
  json fragments = json::array(), matches = json::array(), excluded = json::array();
  for (std::size_t i = 0; i < r.fragments.size(); ++i) {
    const auto& f = r.fragments[i];
    const bool placed = as.component[i] >= 0;
    fragments.push_back({{"file", f.file.string()},
                         {"name", f.name},
                         {"placed", placed},
                         {"component", as.component[i]},
                         {"assembly_from_fragment", TransformToJson(as.assembly_from_fragment[i])},
                         {"sample_points", f.sample.size()},
                         {"fracture_share", double(std::count(f.fracture.begin(), f.fracture.end(), 1)) / double(f.sample.size())},
                         {"fracture_faces", f.fracture_faces},
                         {"segmented", f.segmented}});
    if (!placed) excluded.push_back(f.name);
  }
  json baseline = json::array();
  const std::size_t n = r.fragments.size();
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n && r.baseline.size() == n * n; ++b)
      baseline.push_back({{"a", r.fragments[a].name}, {"b", r.fragments[b].name}, {"score", r.baseline[a * n + b]}});
  for (std::size_t e = 0; e < r.matches.size(); ++e) {
    const PairMatch& m = r.matches[e];
    matches.push_back(ContactJson(m.contact, {{"a", r.fragments[std::size_t(m.a)].name},
                                              {"b", r.fragments[std::size_t(m.b)].name},
                                              {"score", m.score},
                                              {"kind", ToString(m.kind)},
                                              {"credible", m.credible},
                                              {"use", ToString(as.edge_use[e])},
                                              {"b_from_a", TransformToJson(m.b_from_a)}}));
  }
  // Pieces placed against a group's open breaks: no pairwise match placed them.
  json gap_fills = json::array();
  for (const GapFill& g : as.gap_fills) {
    json touches = json::array();
    for (int k : g.touches) touches.push_back(r.fragments[std::size_t(k)].name);
    gap_fills.push_back(
        ContactJson(g.contact, {{"fragment", r.fragments[std::size_t(g.fragment)].name}, {"touches", touches}}));
  }
  // Groups joined as wholes: no pairwise match joined them.
  json group_joins = json::array();
  for (const GroupJoin& g : as.group_joins) {
    json moved = json::array(), touches = json::array();
    for (int k : g.moved) moved.push_back(r.fragments[std::size_t(k)].name);
    for (const auto& [x, k] : g.touches)
      touches.push_back(json::array({r.fragments[std::size_t(x)].name, r.fragments[std::size_t(k)].name}));
    group_joins.push_back(ContactJson(g.contact, {{"moved", moved}, {"touches", touches}}));
  }
  const json doc = {
      {"format", "sherd-assembly/1"},
      {"units", "mm"},
      {"spacing_mm", r.fragments.front().spacing_mm},
      {"components", as.components},
      {"contacts_refined", as.contacts},
      {"seconds",
       {{"analysis", r.seconds_analysis}, {"matching", r.seconds_matching}, {"assembly", r.seconds_assembly}}},
      {"fragments", fragments},
      {"matches", matches},
      {"excluded", excluded},
      {"gap_fills", gap_fills},
      {"group_joins", group_joins},
      {"retrieval_baseline", baseline}};
  WriteFileAtomically(out / "assembly.json", doc.dump(2) + "\n");

  // assembled.ply: a mesh when every placed fragment is one, points otherwise.
  bool all_meshes = true;
  for (std::size_t i = 0; i < r.fragments.size(); ++i)
    if (as.component[i] >= 0 && r.fragments[i].mesh.empty()) all_meshes = false;
  TriangleMesh mesh;
  PointCloud cloud;
  for (std::size_t i = 0; i < r.fragments.size(); ++i) {
    if (as.component[i] < 0) continue;
    const Rigid3d& t = as.assembly_from_fragment[i];
    const Rgb c = FragmentColour(int(i));
    const auto& f = r.fragments[i];
    if (all_meshes) {
      TriangleMesh m = f.mesh;
      for (auto& v : m.vertices) v = (t * v.cast<double>()).cast<float>();
      m.normals.clear();  // viewers compute their own; the files may or may not have them
      m.colors.assign(m.vertices.size(), c);
      mesh.Append(m);
    } else {
      PointCloud p;
      p.positions = f.input.positions;
      for (auto& v : p.positions) v = (t * v.cast<double>()).cast<float>();
      p.colors.assign(p.positions.size(), c);
      cloud.Append(p);
    }
  }
  if (all_meshes && !mesh.empty())
    WritePly(out / "assembled.ply", mesh);
  else
    WritePly(out / "assembled.ply", cloud);
  if (o.report) WriteSpliceReport(r, out);
  return doc;
}

}  // namespace sherd
