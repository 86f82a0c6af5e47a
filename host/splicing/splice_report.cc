// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/splice_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/image_io.h"
#include "host/splicing/gluing.h"
#include "host/splicing/splice.h"

namespace sherd {

namespace fs = std::filesystem;

Rgb FragmentColour(int k) {
  // Hues a golden-ratio step apart, so neighbours in the list never look alike.
  const double h = std::fmod(k * 0.381966, 1.0) * 6, x = 1 - std::abs(std::fmod(h, 2) - 1);
  double r = 0, g = 0, b = 0;
  switch (int(h)) {
    case 0: r = 1, g = x; break;
    case 1: r = x, g = 1; break;
    case 2: g = 1, b = x; break;
    case 3: g = x, b = 1; break;
    case 4: r = x, b = 1; break;
    default: r = 1, b = x; break;
  }
  auto c = [](double v) { return std::uint8_t(std::lround(40 + 200 * v)); };
  return {c(r), c(g), c(b)};
}

cv::Mat RenderSplats(const std::vector<const PointCloud*>& clouds, const std::vector<Rigid3d>& world_from_cloud,
                     const std::vector<Rgb>& colours, const Rigid3d& view_from_world, int width, int height) {
  SHERD_CHECK_INPUT(clouds.size() == world_from_cloud.size() && clouds.size() == colours.size(),
                    "render: clouds, poses and colours differ in number");
  BoundingBox box;
  std::size_t total = 0;
  for (std::size_t c = 0; c < clouds.size(); ++c)
    for (const auto& p : clouds[c]->positions) box.Extend(view_from_world * (world_from_cloud[c] * p.cast<double>())), ++total;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  if (box.empty) return image;
  const Eigen::Vector3d size = box.Size();
  const double scale = 0.9 * std::min(width / std::max(size.x(), 1e-9), height / std::max(size.y(), 1e-9));
  // Splats large enough to close the gaps between samples: the picture's area over the points'.
  const double covered = size.x() * size.y() * scale * scale;
  const int radius = std::clamp(int(std::ceil(0.9 * std::sqrt(covered / std::max<std::size_t>(1, total)))), 1, 6);
  std::vector<float> depth(std::size_t(width) * std::size_t(height), std::numeric_limits<float>::max());
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    const Rigid3d t = view_from_world * world_from_cloud[c];
    for (std::size_t i = 0; i < clouds[c]->size(); ++i) {
      const Eigen::Vector3d p = t * clouds[c]->positions[i].cast<double>();
      const double nz = clouds[c]->HasNormals() ? (t.linear() * clouds[c]->normals[i].cast<double>()).z() : -1;
      const double shade = 0.25 + 0.75 * std::max(0.0, -nz);
      const int u = int(std::lround((p.x() - box.min.x()) * scale + 0.5 * (width - size.x() * scale)));
      const int v = int(std::lround((p.y() - box.min.y()) * scale + 0.5 * (height - size.y() * scale)));
      for (int dv = -radius; dv <= radius; ++dv)
        for (int du = -radius; du <= radius; ++du) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= width || y >= height || du * du + dv * dv > radius * radius) continue;
          float& d = depth[std::size_t(y) * std::size_t(width) + std::size_t(x)];
          if (float(p.z()) >= d) continue;
          d = float(p.z());
          image.at<cv::Vec3b>(y, x) = cv::Vec3b(std::uint8_t(colours[c][2] * shade), std::uint8_t(colours[c][1] * shade),
                                                std::uint8_t(colours[c][0] * shade));
        }
    }
  }
  return image;
}

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s)
    o += c == '<'    ? "&lt;"
         : c == '>'  ? "&gt;"
         : c == '&'  ? "&amp;"
         : c == '\'' ? "&#39;"
         : c == '"'  ? "&quot;"
                     : std::string(1, c);
  return o;
}

namespace {

std::string Hex(const Rgb& c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c[0], c[1], c[2]);
  return b;
}

Eigen::Vector3d Centroid(const PointCloud& c, const Rigid3d& t) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& p : c.positions) s += t * p.cast<double>();
  return s / double(std::max<std::size_t>(1, c.size()));
}

// The graph on a circle: tree edges solid, loop edges dashed, rejected ones grey.
std::string MatchGraphSvg(const SpliceResult& r) {
  const int n = int(r.fragments.size());
  const double cx = 260, cy = 230, rad = 180;
  auto at = [&](int i) {
    const double a = 2 * M_PI * i / n - M_PI / 2;
    return Eigen::Vector2d(cx + rad * std::cos(a), cy + rad * std::sin(a));
  };
  double top = 1;
  for (const auto& m : r.matches) top = std::max(top, m.score);
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='520' height='470' font-family='sans-serif' font-size='12'>\n";
  for (std::size_t e = 0; e < r.matches.size(); ++e) {
    const PairMatch& m = r.matches[e];
    const EdgeUse u = r.assembly.edge_use[e];
    if (u == EdgeUse::kNotCredible) continue;
    const Eigen::Vector2d a = at(m.a), b = at(m.b);
    const char* colour = u == EdgeUse::kTree ? "#1a7f37" : u == EdgeUse::kLoop ? "#0969da" : "#999999";
    s << "<line x1='" << a.x() << "' y1='" << a.y() << "' x2='" << b.x() << "' y2='" << b.y() << "' stroke='" << colour
      << "' stroke-width='" << 1 + 5 * std::max(0.0, m.score) / top << "'"
      << (u == EdgeUse::kTree ? "" : " stroke-dasharray='6 4'") << "><title>" << Escape(r.fragments[std::size_t(m.a)].name)
      << " - " << Escape(r.fragments[std::size_t(m.b)].name) << ": " << ToString(u) << ", score " << m.score
      << " mm2</title></line>\n";
  }
  // Pieces that meet without a pairwise match of their own: dotted, in `colour`.
  auto dotted = [&](int x, int k, const char* colour, const char* why) {
    const Eigen::Vector2d a = at(x), b = at(k);
    s << "<line x1='" << a.x() << "' y1='" << a.y() << "' x2='" << b.x() << "' y2='" << b.y() << "' stroke='" << colour
      << "' stroke-width='3' stroke-dasharray='2 3'><title>" << Escape(r.fragments[std::size_t(x)].name) << " - "
      << Escape(r.fragments[std::size_t(k)].name) << ": " << why << "</title></line>\n";
  };
  for (const GapFill& g : r.assembly.gap_fills)
    for (int k : g.touches) dotted(g.fragment, k, "#bf8700", "placed against the open breaks");
  for (const GroupJoin& g : r.assembly.group_joins)
    for (const auto& [x, k] : g.touches) dotted(x, k, "#8250df", "met when their groups were joined");
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = at(i);
    const bool placed = r.assembly.component[std::size_t(i)] >= 0;
    s << "<circle cx='" << p.x() << "' cy='" << p.y() << "' r='14' fill='" << Hex(FragmentColour(i)) << "' stroke='"
      << (placed ? "#222" : "#d00") << "' stroke-width='" << (placed ? 1 : 3) << "'/>\n";
    s << "<text x='" << p.x() << "' y='" << p.y() + 30 << "' text-anchor='middle'>" << Escape(r.fragments[std::size_t(i)].name)
      << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace

namespace {

// The review a person makes (paper 001's user in the loop): the matches the assembly
// rests on, most confident first, each to be confirmed or rejected; the rejected make a
// `sherd splice --reject` command that solves again without them.
void Review(const SpliceResult& r, const fs::path& out, std::ostringstream& h) {
  std::vector<std::size_t> used;
  for (std::size_t e = 0; e < r.matches.size(); ++e)
    if (r.assembly.edge_use[e] == EdgeUse::kTree || r.assembly.edge_use[e] == EdgeUse::kLoop) used.push_back(e);
  std::sort(used.begin(), used.end(), [&](std::size_t x, std::size_t y) { return r.matches[x].score > r.matches[y].score; });
  h << "<h2>Review</h2>\n<p>The matches the assembly rests on, most confident first. Untick a match that is "
       "wrong and run the command below it: the set is solved again without it.</p>\n<table id='review'><tr><th>keep</th>"
       "<th>a</th><th>b</th><th>use</th><th>score</th><th>contact (mm&sup2;)</th><th>RMS</th></tr>\n";
  for (std::size_t e : used) {
    const PairMatch& m = r.matches[e];
    const std::string a = Escape(r.fragments[std::size_t(m.a)].name), b = Escape(r.fragments[std::size_t(m.b)].name);
    h << "<tr><td><input type='checkbox' checked data-pair='" << a << ":" << b << "' onchange='rejects()'></td><td>" << a
      << "</td><td>" << b << "</td><td>" << ToString(r.assembly.edge_use[e]) << "</td><td>" << m.score << "</td><td>"
      << m.contact.contact_mm2 << "</td><td>" << m.contact.rms_mm << "</td></tr>\n";
  }
  std::ostringstream rejected, files;
  for (const PairMatch& m : r.matches)
    if (m.rejected) rejected << " --reject " << r.fragments[std::size_t(m.a)].name << ':' << r.fragments[std::size_t(m.b)].name;
  for (const auto& f : r.fragments) files << ' ' << f.file.string();
  h << "</table>\n<pre id='command' data-base='sherd splice" << Escape(files.str()) << " --kind " << ToString(r.kind)
    << " --out " << Escape(out.string()) << Escape(rejected.str()) << "'></pre>\n"
    << "<script>function rejects(){const c=document.getElementById('command');let s=c.dataset.base;"
       "for(const b of document.querySelectorAll('#review input'))if(!b.checked)s+=' --reject '+b.dataset.pair;"
       "c.textContent=s;}rejects();</script>\n";
}

}  // namespace

// The reassembly guide: per component, the gluing order, each step pictured from outside
// its joint -- the pieces glued so far in grey, the one to glue in its colour.
void Guide(const SpliceResult& r, const std::vector<GluingPlan>& plans, const fs::path& pictures,
           std::ostringstream& h) {
  h << "<h2>Reassembly guide</h2>\n<p>A gluing order: the two pieces that hold best first, then at each step the "
       "piece with the most contact onto those already glued. Each picture looks at the step's joint from outside; "
       "the pieces glued so far are grey.</p>\n";
  const Rgb grey{205, 205, 205};
  for (const GluingPlan& plan : plans) {
    if (plan.steps.size() < 2) continue;
    h << "<h3>Component " << plan.component << "</h3>\n<div>";
    std::vector<const PointCloud*> clouds;
    std::vector<Rigid3d> poses;
    std::vector<Rgb> colours;
    for (std::size_t s = 0; s < plan.steps.size(); ++s) {
      const GluingStep& step = plan.steps[s];
      const AnalysedFragment& f = r.fragments[std::size_t(step.fragment)];
      for (auto& c : colours) c = grey;
      clouds.push_back(&f.sample), poses.push_back(r.assembly.assembly_from_fragment[std::size_t(step.fragment)]);
      colours.push_back(FragmentColour(step.fragment));
      h << "<div class='step'><b>" << s + 1 << ".</b> ";
      if (s == 0) {
        h << "Start from " << Escape(f.name) << ".</div>";
        continue;
      }
      h << "Glue " << Escape(f.name) << " onto";
      for (const int g : step.onto) h << " " << Escape(r.fragments[std::size_t(g)].name);
      h << " (contact " << std::lround(step.contact_mm2) << (r.units == "mm" ? " mm&sup2;" : "") << ")<br>";
      const Eigen::Vector3d up = std::abs(step.outside.z()) > 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
      const Rigid3d view_from_world = LookAt(step.joint + 1000 * step.outside, step.joint, up).inverse();
      const std::string file = "guide" + std::to_string(plan.component) + "_step" + std::to_string(s + 1) + ".png";
      WriteImage(pictures / file, RenderSplats(clouds, poses, colours, view_from_world, 360, 300));
      h << "<img src='report/" << file << "' width='360' height='300'></div>";
    }
    h << "</div>\n";
  }
}

void WriteSpliceReport(const SpliceResult& r, const std::vector<GluingPlan>& gluing, const fs::path& out,
                       const std::vector<ReportSection>& sections) {
  const fs::path pictures = out / "report";
  fs::create_directories(pictures);
  const Assembly& as = r.assembly;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>sherd splice</title><style>"
       "body{font-family:sans-serif;margin:2em;max-width:1100px}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}img{margin:4px;border:1px solid #ddd}"
       ".sw{display:inline-block;width:1em;height:1em;vertical-align:middle}"
       ".step{display:inline-block;vertical-align:top;width:370px;margin:4px}"
       "@media print{body{margin:0}.step{page-break-inside:avoid}h2{page-break-before:always}}</style></head><body>\n";
  int placed = 0;
  for (int c : as.component) placed += c >= 0;
  h << "<h1>Splice: " << placed << " of " << r.fragments.size() << " fragments placed in " << as.components
    << " component" << (as.components == 1 ? "" : "s") << "</h1>\n";
  const long credible = std::count_if(r.matches.begin(), r.matches.end(), [](const PairMatch& m) { return m.credible; });
  if (credible == 0)
    h << "<p><b>Nothing credible:</b> none of the " << r.matches.size()
      << " pairs meets as a break does (docs/splicing.md, step 5); no fragment is placed.</p>\n";
  const char* unit = r.units == "mm" ? " mm" : " (the files' units)";
  h << "<p>Sample spacing " << r.fragments.front().spacing_mm << unit << "; " << credible << " credible matches of "
    << r.matches.size() << " pairs. Time: analysis " << r.seconds_analysis << " s, matching " << r.seconds_matching
    << " s (point pair features coarsened " << r.ppf_coarsening << "x; " << r.whole_retries
    << " pairs retried with a whole fragment), assembly " << r.seconds_assembly << " s; " << as.contacts
    << " contacts in the final refinement.</p>\n";

  for (int c = 0; c < as.components; ++c) {
    std::vector<const PointCloud*> clouds;
    std::vector<Rigid3d> poses;
    std::vector<Rgb> colours;
    for (std::size_t i = 0; i < r.fragments.size(); ++i)
      if (as.component[i] == c)
        clouds.push_back(&r.fragments[i].sample), poses.push_back(as.assembly_from_fragment[i]), colours.push_back(FragmentColour(int(i)));
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < clouds.size(); ++k) centre += Centroid(*clouds[k], poses[k]);
    centre /= double(clouds.size());
    h << "<h2>Component " << c << "</h2>\n";
    const Eigen::Vector3d eyes[4] = {{0, -1, 0.3}, {1, 0, 0.3}, {0, 1, 0.3}, {0, 0, 1}};
    for (int v = 0; v < 4; ++v) {
      const Eigen::Vector3d up = v == 3 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
      const Rigid3d view_from_world = LookAt(centre + 1000 * eyes[v].normalized(), centre, up).inverse();
      const std::string file = "component" + std::to_string(c) + "_view" + std::to_string(v) + ".png";
      WriteImage(pictures / file, RenderSplats(clouds, poses, colours, view_from_world, 360, 300));
      h << "<img src='report/" << file << "' width='360' height='300'>";
    }
    h << "\n";
  }

  Guide(r, gluing, pictures, h);
  for (const ReportSection& section : sections) h << section(r, out);

  h << "<h2>Match graph</h2>\n<p>Green: spanning-tree edges; blue dashed: loops that agree; grey dashed: credible "
       "matches rejected (collision or disagreement); amber dotted: a piece placed against a group's open breaks, "
       "and the pieces it meets there; violet dotted: pieces that meet where two groups were joined as wholes. Red "
       "rings: fragments not placed.</p>\n"
    << MatchGraphSvg(r);
  if (!as.gap_fills.empty()) {
    h << "<p>Placed against the open breaks of the pieces already joined (no pairwise match placed them):</p>\n<ul>\n";
    for (const GapFill& g : as.gap_fills) {
      h << "<li>" << Escape(r.fragments[std::size_t(g.fragment)].name) << ": contact " << g.contact.contact_mm2
        << " mm&sup2;, RMS " << g.contact.rms_mm << " mm; meets";
      for (int k : g.touches) h << " " << Escape(r.fragments[std::size_t(k)].name);
      h << "</li>\n";
    }
    h << "</ul>\n";
  }
  if (!as.group_joins.empty()) {
    h << "<p>Groups joined as wholes, one's open breaks against the other's (no pairwise match joined "
         "them):</p>\n<ul>\n";
    for (const GroupJoin& g : as.group_joins) {
      h << "<li>";
      for (int k : g.moved) h << Escape(r.fragments[std::size_t(k)].name) << " ";
      h << "moved: contact " << g.contact.contact_mm2 << " mm&sup2;, RMS " << g.contact.rms_mm << " mm; meets";
      for (const auto& [x, k] : g.touches)
        h << " " << Escape(r.fragments[std::size_t(x)].name) << "&ndash;" << Escape(r.fragments[std::size_t(k)].name);
      h << "</li>\n";
    }
    h << "</ul>\n";
  }

  Review(r, out, h);

  h << "<h2>Fragments</h2>\n<table><tr><th>fragment</th><th>placed</th><th>component</th><th>sample points</th>"
       "<th>fracture share</th><th>fracture faces</th></tr>\n";
  for (std::size_t i = 0; i < r.fragments.size(); ++i) {
    const auto& f = r.fragments[i];
    const double share = double(std::count(f.fracture.begin(), f.fracture.end(), 1)) / double(f.sample.size());
    h << "<tr><td style='text-align:left'><span class='sw' style='background:" << Hex(FragmentColour(int(i))) << "'></span> "
      << Escape(f.name) << "</td><td>" << (as.component[i] >= 0 ? "yes" : "<b>no</b>") << "</td><td>" << as.component[i]
      << "</td><td>" << f.sample.size() << "</td><td>" << 100 * share << " %" << (f.segmented ? "" : " (not segmented)")
      << "</td><td>" << f.fracture_faces << "</td></tr>\n";
  }
  h << "</table>\n";

  h << "<h2>Matches</h2>\n<table><tr><th>a</th><th>b</th><th>use</th><th>score (mm&sup2;)</th><th>contact (mm&sup2;)</th>"
       "<th>penetration (mm&sup2;)</th><th>RMS (mm)</th><th>picture</th></tr>\n";
  std::vector<std::size_t> order;
  for (std::size_t e = 0; e < r.matches.size(); ++e)
    if (r.matches[e].credible) order.push_back(e);
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return r.matches[x].score > r.matches[y].score; });
  for (std::size_t e : order) {
    const PairMatch& m = r.matches[e];
    const auto& fa = r.fragments[std::size_t(m.a)];
    const auto& fb = r.fragments[std::size_t(m.b)];
    // The pair from the side: across the line joining the two pieces.
    const Eigen::Vector3d ca = Centroid(fa.sample, m.b_from_a), cb = Centroid(fb.sample, Rigid3d::Identity());
    const Eigen::Vector3d mid = 0.5 * (ca + cb), axis = (cb - ca).normalized();
    const Eigen::Vector3d side = axis.unitOrthogonal();
    const std::string file = "match_" + fa.name + "_" + fb.name + ".png";
    WriteImage(pictures / file, RenderSplats({&fa.sample, &fb.sample}, {m.b_from_a, Rigid3d::Identity()},
                                             {FragmentColour(m.a), FragmentColour(m.b)},
                                             LookAt(mid + 1000 * side, mid, axis).inverse(), 240, 200));
    h << "<tr><td>" << Escape(fa.name) << "</td><td>" << Escape(fb.name) << "</td><td>" << ToString(as.edge_use[e]) << "</td><td>"
      << m.score << "</td><td>" << m.contact.contact_mm2 << "</td><td>" << m.contact.penetration_mm2 << "</td><td>"
      << m.contact.rms_mm << "</td><td><img src='report/" << file << "' width='240' height='200'></td></tr>\n";
  }
  h << "</table>\n</body></html>\n";
  WriteFileAtomically(out / "report.html", h.str());
}

}  // namespace sherd
