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
#include "host/registration/icp.h"
#include "host/splicing/gluing.h"
#include "host/splicing/splice_report.h"

namespace sherd {

namespace fs = std::filesystem;
using json = nlohmann::json;

const char* ToString(SpliceKind k) {
  return k == SpliceKind::kAuto ? "auto" : k == SpliceKind::kSurface ? "surface" : "contour";
}

SpliceKind ParseSpliceKind(const std::string& s) {
  if (s == "auto") return SpliceKind::kAuto;
  if (s == "surface") return SpliceKind::kSurface;
  if (s == "contour") return SpliceKind::kContour;
  throw InputError("splice kind must be auto, surface or contour, not '" + s + "'");
}

void SpliceOptions::Check() const {
  SHERD_CHECK_INPUT(units == "auto" || units == "mm" || units == "input", "splice: units must be auto, mm or input, not ",
                    units);
  SHERD_CHECK_INPUT(spacing_mm >= 0, "splice: spacing must be >= 0 (0 = automatic)");
  SHERD_CHECK_INPUT(points_per_fragment >= 500, "splice: at least 500 points per fragment");
  SHERD_CHECK_INPUT(small_points >= 0, "splice: small_points must be >= 0 (0: never sample finer)");
  SHERD_CHECK_INPUT(small_spacing > 0 && small_spacing <= 1, "splice: small_spacing must be in (0, 1]");
  SHERD_CHECK_INPUT(whole_retry_share >= 0 && whole_retry_share <= 1, "splice: whole_retry_share must be in [0, 1]");
  SHERD_CHECK_INPUT(shell_samples >= 1 && shell_samples <= 10, "splice: shell_samples must be in [1, 10]");
  SHERD_CHECK_INPUT(shell_share > 0 && shell_share <= 1, "splice: shell_share must be in (0, 1]");
  SHERD_CHECK_INPUT(min_wall_ratio >= 0 && min_wall_ratio <= 1, "splice: min_wall_ratio must be in [0, 1]");
  SHERD_CHECK_INPUT(contour_poses >= 1, "splice: contour_poses must be >= 1");
  SHERD_CHECK_INPUT(!paper_contours || kind == SpliceKind::kContour, "splice: the paper's contour path is --kind contour's");
  match.Check();
  assembly.Check();
  shell.Check();
  contour.Check();
  contour_match.Check();
}

std::string DecideUnits(const std::vector<AnalysedFragment>& fragments, const std::string& units) {
  if (units != "auto") return units;
  std::vector<double> diagonal;
  for (const auto& f : fragments) diagonal.push_back(f.input.Bounds().Size().norm());
  std::nth_element(diagonal.begin(), diagonal.begin() + long(diagonal.size() / 2), diagonal.end());
  return diagonal[diagonal.size() / 2] >= 10 ? "mm" : "input";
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

namespace {

double FractureShare(const AnalysedFragment& f) {
  return double(std::count(f.fracture.begin(), f.fracture.end(), 1)) / double(std::max<std::size_t>(1, f.sample.size()));
}

// The fragment with all of it taken for break, as if it had not been segmented.
AnalysedFragment Whole(const AnalysedFragment& f) {
  AnalysedFragment w = f;
  w.fracture.assign(f.sample.size(), 1);
  w.segmented = false;
  w.fracture_area_mm2 = f.area_mm2;
  return w;
}

// SpliceOptions::whole_retry_share: pairs without a credible match, matched again.
void RetryWhole(SpliceResult* r, const SpliceOptions& o, const MatchOptions& mo) {
  if (o.whole_retry_share <= 0) return;
  const std::size_t n = r->fragments.size();
  std::vector<char> low(n);
  for (std::size_t i = 0; i < n; ++i)
    low[i] = r->fragments[i].segmented && FractureShare(r->fragments[i]) < o.whole_retry_share;
  std::vector<std::size_t> retry;
  std::vector<char> needed(n, 0);
  for (std::size_t k = 0; k < r->matches.size(); ++k) {
    const auto& m = r->matches[k];
    if (m.credible || !(low[std::size_t(m.a)] || low[std::size_t(m.b)])) continue;
    retry.push_back(k);
    needed[std::size_t(m.a)] |= low[std::size_t(m.a)], needed[std::size_t(m.b)] |= low[std::size_t(m.b)];
  }
  if (retry.empty()) return;
  std::vector<AnalysedFragment> whole(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    if (needed[i]) whole[i] = Whole(r->fragments[i]);
  });
  // A whole fragment has more keys than its break had: PPF's budget again (each side's
  // model quantises both sides' pairs, so the two coarsenings may differ).
  MatchOptions wo = mo;
  wo.ppf_coarsening = std::max(mo.ppf_coarsening, PpfCoarsening(whole, mo));
  std::vector<FragmentFeatures> features(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    if (needed[i]) features[i] = DescribeFragment(whole[i], wo);
  });
  tbb::parallel_for(std::size_t(0), retry.size(), [&](std::size_t k) {
    PairMatch& m = r->matches[retry[k]];
    const std::size_t a = std::size_t(m.a), b = std::size_t(m.b);
    PairMatch again = MatchPair(needed[a] ? whole[a] : r->fragments[a], needed[a] ? features[a] : r->features[a],
                                needed[b] ? whole[b] : r->fragments[b], needed[b] ? features[b] : r->features[b], mo);
    again.a = m.a, again.b = m.b;
    if (again.credible) m = again;
  });
  r->whole_retries = int(retry.size());
}

// Thin shells (SpliceKind): found, sampled finer where their walls need it, segmented as
// shells, and their contours drawn. Returns whether the contours take part.
bool PrepareShells(SpliceResult* r, const SpliceOptions& o, AnalysisOptions ao) {
  if (o.kind == SpliceKind::kSurface) return false;
  const std::size_t n = r->fragments.size();
  // Auto takes a set for thin shells when most pieces have walls under 4.5 spacings (glass
  // at 1 mm, not the built-in amphora's 5 mm); then, as when contours are asked for, each
  // piece whose wall is under 16 spacings is one (a shard near a thicker rim or foot too).
  std::vector<ShellEstimate> shell(n);
  if (o.kind == SpliceKind::kAuto) {
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) { shell[k] = EstimateShell(r->fragments[k]); });
    const auto thin = std::count_if(shell.begin(), shell.end(), [&](const ShellEstimate& e) { return IsThinShell(e, o.shell_share); });
    if (2 * std::size_t(thin) <= n) return false;
  }
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) { shell[k] = EstimateShell(r->fragments[k], 16); });
  r->shell_thickness.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) r->shell_thickness[k] = IsThinShell(shell[k], o.shell_share) ? shell[k].thickness : 0;
  std::vector<double> walls;
  for (const auto& e : shell)
    if (IsThinShell(e, o.shell_share)) walls.push_back(e.thickness);
  if (walls.empty()) return false;
  std::nth_element(walls.begin(), walls.begin() + long(walls.size() / 2), walls.end());
  const double wall = walls[walls.size() / 2];
  if (o.spacing_mm == 0 && (ao.spacing_mm > wall / o.shell_samples || o.kind == SpliceKind::kContour)) {
    ao.spacing_mm = wall / o.shell_samples;
    // Thin shells are segmented as shells (below): their sample needs no shape analysis.
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
      AnalysisOptions fine = ao;
      fine.shape = !IsThinShell(shell[k], o.shell_share);
      AnalyseFragment(&r->fragments[k], fine);
    });
  }
  r->thin.assign(n, 0);
  r->contours.assign(n, {});
  r->wall.assign(n, {});
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
    if (!IsThinShell(shell[k], o.shell_share)) return;
    r->thin[k] = 1;
    r->wall[k] = WallThickness(r->fragments[k], 16);
    SegmentThinShell(&r->fragments[k], shell[k].thickness, o.shell);
    r->contours[k] = ExtractContours(r->fragments[k], o.contour);
  });
  return true;
}

// SpliceOptions::paper_contours: the best contour pose by the paper's score, credible
// over tau.
PairMatch PaperContourMatch(const SpliceResult& r, int a, int b, const SpliceOptions& o) {
  PairMatch m;
  m.a = a, m.b = b;
  ContourMatchOptions co = o.contour_match;
  co.retrieval = ContourRetrieval::kIoU, co.score = ContourScore::kIoU, co.length_search = true;
  const auto found = MatchContours(r.contours[std::size_t(a)], r.contours[std::size_t(b)], co, 1);
  if (found.empty()) return m;
  m.b_from_a = found.front().b_from_a;
  m.score = found.front().iou;
  m.credible = m.score > co.tau;
  const auto& fa = r.fragments[std::size_t(a)];
  const auto& fb = r.fragments[std::size_t(b)];
  m.contact = MeasureContact(fa, r.features[std::size_t(a)], fb, r.features[std::size_t(b)], m.b_from_a,
                             o.match.contact * std::max(fa.spacing_mm, fb.spacing_mm));
  return m;
}

// SpliceOptions::reject: the pairs a person turned down are never used (Splice has
// checked their names against the files').
void Reject(SpliceResult* r, const SpliceOptions& o) {
  auto index = [&](const std::string& name) {
    int k = 0;
    while (r->fragments[std::size_t(k)].name != name) ++k;
    return k;
  };
  for (const auto& [x, y] : o.reject) {
    const int a = index(x), b = index(y);
    for (PairMatch& m : r->matches)
      if ((m.a == a && m.b == b) || (m.a == b && m.b == a)) m.credible = false, m.rejected = true;
  }
}

// With contours, their poses (and the break edges') are judged first, as any pose is (by
// how the surfaces then meet); auto tries the descriptors' too where a piece is no thin
// shell or has no contour (a shard's solid stem, say) and nothing credible was found,
// contour does not.
PairMatch MatchOne(const SpliceResult& r, int a, int b, const SpliceOptions& o, const MatchOptions& mo) {
  if (o.paper_contours && r.contours_used) return PaperContourMatch(r, a, b, o);
  const auto& fa = r.fragments[std::size_t(a)];
  const auto& fb = r.fragments[std::size_t(b)];
  std::vector<Rigid3d> proposals;
  if (r.contours_used)
    for (const auto& c : MatchContours(r.contours[std::size_t(a)], r.contours[std::size_t(b)], o.contour_match,
                                       o.contour_poses))
      proposals.push_back(c.b_from_a);
  PairMatch m;
  if (!proposals.empty()) {
    MatchOptions first = mo;
    first.descriptors = false;
    m = MatchPair(fa, r.features[std::size_t(a)], fb, r.features[std::size_t(b)], first, proposals);
  }
  // Two thin shards with contours are judged on the contours' poses alone: the
  // descriptors on a strip a few samples wide add false fits more than true ones.
  const bool contours_only =
      r.contours_used && (o.kind == SpliceKind::kContour ||
                          (r.thin[std::size_t(a)] && r.thin[std::size_t(b)] && !r.contours[std::size_t(a)].empty() &&
                           !r.contours[std::size_t(b)].empty()));
  if (!m.credible && !contours_only)
    m = MatchPair(fa, r.features[std::size_t(a)], fb, r.features[std::size_t(b)], mo, proposals);
  m.a = a, m.b = b;
  const auto& ia = r.features[std::size_t(a)].fracture_index;
  const auto& ib = r.features[std::size_t(b)].fracture_index;
  if (m.credible && r.contours_used && r.thin[std::size_t(a)] && r.thin[std::size_t(b)] &&
      (!ia || !ib ||
       WallRatio(fa, r.wall[std::size_t(a)], *ia, fb, r.wall[std::size_t(b)], *ib, m.b_from_a) < o.min_wall_ratio))
    m.credible = false;
  return m;
}

}  // namespace

SpliceResult Splice(const std::vector<fs::path>& files, const SpliceOptions& o) {
  o.Check();
  for (const auto& pair : o.reject)  // before any work: a misspelt name is bad input
    for (const std::string& name : {pair.first, pair.second})
      SHERD_CHECK_INPUT(std::any_of(files.begin(), files.end(), [&](const fs::path& f) { return f.stem() == name; }),
                        "splice --reject: no fragment named '", name, "'");
  SHERD_CHECK_INPUT(files.size() >= 2, "splice needs two or more fragments, got ", files.size());
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  SpliceResult r;
  auto t0 = Clock::now();
  // Fragments are independent until matching: read and analyse them side by side (much
  // of each one's work is serial).
  r.fragments.resize(files.size());
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) { r.fragments[k] = ReadFragment(files[k]); });
  r.units = DecideUnits(r.fragments, o.units);
  const bool mm = r.units == "mm";
  AnalysisOptions ao = o.analysis;
  ao.spacing_mm = o.spacing_mm > 0 ? o.spacing_mm : mm ? 1.0 : AutoSpacing(r.fragments, o.points_per_fragment);
  // Small fragments are sampled finer (SpliceOptions): counted on the sample alone, so
  // that they are analysed once.
  if (mm && o.small_points > 0) {
    std::vector<std::size_t> points(files.size());
    tbb::parallel_for(std::size_t(0), files.size(),
                      [&](std::size_t k) { points[k] = SampleSize(r.fragments[k], ao.spacing_mm); });
    if (std::accumulate(points.begin(), points.end(), std::size_t(0)) < std::size_t(o.small_points) * files.size())
      ao.spacing_mm *= o.small_spacing;
  }
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) { AnalyseFragment(&r.fragments[k], ao); });
  r.kind = o.kind;
  r.contours_used = PrepareShells(&r, o, ao);
  MatchOptions mo = o.match;
  mo.ppf_coarsening = r.ppf_coarsening = PpfCoarsening(r.fragments, mo);
  r.features.resize(files.size());
  tbb::parallel_for(std::size_t(0), files.size(),
                    [&](std::size_t k) { r.features[k] = DescribeFragment(r.fragments[k], mo); });
  r.seconds_analysis = seconds(t0);

  t0 = Clock::now();
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < int(files.size()); ++a)
    for (int b = a + 1; b < int(files.size()); ++b) pairs.emplace_back(a, b);
  r.matches.resize(pairs.size());
  tbb::parallel_for(std::size_t(0), pairs.size(),
                    [&](std::size_t k) { r.matches[k] = MatchOne(r, pairs[k].first, pairs[k].second, o, mo); });
  // A thin shell's break is a small share of it by nature, not a break the segmentation missed.
  if (!r.contours_used) RetryWhole(&r, o, mo);
  Reject(&r, o);
  r.baseline = KMeansRetrievalScores(r.fragments);
  r.seconds_matching = seconds(t0);

  t0 = Clock::now();
  r.assembly = o.paper_contours && r.contours_used
                   ? TreeAssembly(int(r.fragments.size()), r.matches, o.contour_match.tau)
                   : Assemble(r.fragments, r.features, r.matches, o.assembly, mo);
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

// The reassembly guide's gluing order (host/splicing/gluing.h), by name.
json GluingJson(const SpliceResult& r, const std::vector<GluingPlan>& gluing) {
  json plans = json::array();
  for (const GluingPlan& p : gluing) {
    json steps = json::array();
    for (const GluingStep& s : p.steps) {
      json onto = json::array();
      for (const int g : s.onto) onto.push_back(r.fragments[std::size_t(g)].name);
      steps.push_back({{"fragment", r.fragments[std::size_t(s.fragment)].name}, {"onto", onto}, {"contact_mm2", s.contact_mm2}});
    }
    plans.push_back({{"component", p.component}, {"steps", steps}});
  }
  return plans;
}

}  // namespace

json WriteSplice(const SpliceResult& r, const fs::path& out, const SpliceOptions& o) {
  fs::create_directories(out);
  const std::vector<GluingPlan> gluing = PlanGluing(r);  // for assembly.json and the report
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
                         {"noise_mm", f.noise_mm},
                         {"fracture_share", FractureShare(f)},
                         {"fracture_faces", f.fracture_faces},
                         {"segmented", f.segmented},
                         {"thin_shell", !r.thin.empty() && r.thin[i]},
                         {"shell_thickness", r.shell_thickness.empty() ? 0.0 : r.shell_thickness[i]},
                         {"contours", r.contours.empty() ? 0 : r.contours[i].size()}});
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
                                              {"rejected", m.rejected},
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
      {"units", r.units},
      {"spacing_mm", r.fragments.front().spacing_mm},
      {"components", as.components},
      {"kind", ToString(r.kind)},
      {"contours_used", r.contours_used},
      {"ppf_coarsening", r.ppf_coarsening},
      {"whole_retries", r.whole_retries},
      {"contacts_refined", as.contacts},
      {"seconds",
       {{"analysis", r.seconds_analysis}, {"matching", r.seconds_matching}, {"assembly", r.seconds_assembly}}},
      {"fragments", fragments},
      {"matches", matches},
      {"excluded", excluded},
      {"gap_fills", gap_fills},
      {"group_joins", group_joins},
      {"gluing", GluingJson(r, gluing)},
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
  if (o.report) WriteSpliceReport(r, gluing, out, o.report_sections);
  return doc;
}

}  // namespace sherd
