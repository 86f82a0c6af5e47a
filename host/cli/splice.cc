// SPDX-License-Identifier: GPL-3.0-or-later
// sherd splice FRAGMENT... --out DIR: the fragments of a broken object reassembled.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/drawing/completion.h"
#include "host/splicing/splice.h"

namespace sherd::cli {

Runner AddSplice(CLI::App& sub) {
  struct Args {
    std::vector<std::string> fragments;
    std::string out, kind = "auto", descriptor = "ppf";
    std::vector<std::string> reject;
    bool completion = true;
    SpliceOptions options;
  };
  auto a = std::make_shared<Args>();
  auto& sp = a->options;
  sub.add_option("FRAGMENT", a->fragments, "fragment files (PLY or OBJ meshes or point clouds), or directories of them")
      ->required();
  sub.add_option("--out", a->out, "directory for assembly.json, assembled.ply and report.html")->required();
  sub.add_option("--units", sp.units,
                 "the fragments' units: mm | input (any other, or none: the spacing follows the data) | auto (mm when the "
                 "pieces' median diagonal is 10 or more)")
      ->check(CLI::IsMember({"auto", "mm", "input"}))
      ->capture_default_str();
  sub.add_option("--spacing", sp.spacing_mm,
                 "sample spacing, in the fragments' units (0: 1 mm for millimetres, else about --points per fragment)")
      ->capture_default_str();
  sub.add_option("--points", sp.points_per_fragment, "sample points per fragment, on average")->capture_default_str();
  sub.add_option(
          "--small-points", sp.small_points,
          "fewer sample points per fragment than this, on average: sample again at 0.8 x the spacing (0: never)")
      ->capture_default_str();
  sub.add_option("--kind", a->kind,
                 "what pairs are matched by: surface (the break faces) | contour (thin shards' break contours, paper "
                 "001) | auto (the contours too when most pieces are thin shells)")
      ->check(CLI::IsMember({"auto", "surface", "contour", "ppf", "fpfh", "curvature"}))
      ->capture_default_str();
  sub.add_option("--descriptor", a->descriptor,
                 "surface descriptor: ppf (point pair features) | fpfh | curvature (paper 000's principal curvatures)")
      ->check(CLI::IsMember({"ppf", "fpfh", "curvature"}))
      ->capture_default_str();
  sub.add_option("--contour-poses", sp.contour_poses, "poses the break contours propose per pair, best first")
      ->capture_default_str();
  sub.add_flag("--paper-contours", sp.paper_contours,
               "with --kind contour: paper 001's own path (LTSA IoU retrieval and score, length search, plain "
               "minimum spanning tree), to compare against");
  sub.add_option("--reject", a->reject,
                 "A:B -- never use the match of fragments A and B (names as in assembly.json); repeatable")
      ->check([](const std::string& v) {
        const auto c = v.find(':');
        return c == std::string::npos || c == 0 || c + 1 == v.size() ? std::string("expected A:B, two fragment names")
                                                                      : std::string();
      });
  sub.add_option("--min-contact", sp.match.min_contact_share,
                     "a credible match touches over this share of the smaller fracture area")
      ->capture_default_str();
  sub.add_flag("!--no-gap-fill", sp.assembly.fill_gaps,
                   "do not match the pieces left out against the assembled groups' open breaks");
  sub.add_flag("!--no-group-join", sp.assembly.join_groups,
                   "do not match the assembled groups against each other as wholes");
  sub.add_flag("!--no-report", sp.report, "do not write report.html");
  sub.add_flag("!--no-completion", a->completion,
               "report.html without the completion from symmetry (the ghost of the missing part of a vessel)");
  return [a](const Context& ctx) {
    SpliceOptions o = a->options;
    // --kind ppf | fpfh | curvature: the descriptor's old flag, which meant the surface path.
    const bool old = a->kind == "ppf" || a->kind == "fpfh" || a->kind == "curvature";
    o.kind = old ? SpliceKind::kSurface : ParseSpliceKind(a->kind);
    o.match.kind = ParseMatchKind(old ? a->kind : a->descriptor);
    for (const auto& pair : a->reject) {
      const auto c = pair.find(':');
      o.reject.emplace_back(pair.substr(0, c), pair.substr(c + 1));
    }
    if (a->completion) o.report_sections.push_back(CompletionReportSection);
    const auto r = Splice(ExpandFragmentPaths(a->fragments), o);
    const auto doc = WriteSplice(r, a->out, o);
    if (!ctx.quiet) {
      int placed = 0;
      for (int c : r.assembly.component) placed += c >= 0;
      std::cerr << "wrote " << a->out << ": " << placed << " of " << r.fragments.size() << " fragments placed in "
                << r.assembly.components << " component(s)";
      if (!doc["excluded"].empty()) std::cerr << "; excluded: " << doc["excluded"].dump();
      std::cerr << " (" << r.seconds_analysis + r.seconds_matching + r.seconds_assembly << " s)\n";
    }
    return 0;
  };
}

}  // namespace sherd::cli
