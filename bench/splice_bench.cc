// SPDX-License-Identifier: GPL-3.0-or-later
// Splicing speed and accuracy: the amphora broken into 4, 7 and 10 pieces, each given as a
// scanner-like cloud of about 300 000 points (seen from many sides, 0.03 mm noise), and the
// same pieces as clean meshes. Time from reading the files to the assembly, against the
// times paper 000 reports (Table 3: 39.3 s for 4 fragments of 141 k points, 98.8 s for 5 of
// 419 k, 75.9 s for 7 of 302 k).
// Not a test: the tests check correctness, this prints figures.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "host/splicing/splice.h"
#include "host/synthetic/evaluate.h"
#include "host/synthetic/fracture.h"

namespace fs = std::filesystem;
using namespace sherd;

int main() {
  const fs::path root = fs::temp_directory_path() / "sherd_splice_bench";
  fs::remove_all(root);
  std::printf("%-6s %-7s %10s %8s %8s %8s %8s %7s %9s %10s %9s\n", "pieces", "input", "points", "read+", "match",
              "assemble", "total", "placed", "part acc", "splice mm", "vs paper");
  for (const bool clouds : {true, false})
    for (const int pieces : {4, 7, 10}) {
      FractureOptions fo;
      fo.pieces = pieces;
      fo.seed = 2;
      if (clouds) fo.points = 330000, fo.views = 40;
      const fs::path set = root / (std::to_string(pieces) + (clouds ? "p" : "m"));
      const auto truth = WriteFractureSet("builtin:amphora", set, fo);
      long points = 0;
      for (const auto& f : truth["fragments"]) {
        const auto a = ReadFragment(set / f["file"].get<std::string>());
        points += long(a.input.size());
      }
      const auto t0 = std::chrono::steady_clock::now();
      const SpliceResult r = Splice(ExpandFragmentPaths({set.string()}));
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      SpliceOptions quiet;
      quiet.report = false;
      WriteSplice(r, set / "out", quiet);
      const auto e = EvaluateAssembly(set / "out" / "assembly.json", set / "truth.json");
      const double paper = pieces == 4 ? 39.302 : pieces == 5 ? 98.763 : pieces == 7 ? 75.945 : 0;
      char vs[32] = "-";
      if (paper > 0) std::snprintf(vs, sizeof vs, "%.0fx", paper / total);
      std::printf("%-6d %-7s %10ld %8.2f %8.2f %8.2f %8.2f %4d/%-2d %9.3f %10.4f %9s\n", pieces, clouds ? "clouds" : "meshes",
                  points / pieces, r.seconds_analysis, r.seconds_matching, r.seconds_assembly, total, e.placed,
                  pieces, e.part_accuracy, e.splicing_error_mm, vs);
    }
  std::printf("points: per piece, on average; times in seconds on this machine; paper 000 Table 3: 39.3 s (4 pieces, "
              "141 k points), 98.8 s (5, 419 k), 75.9 s (7, 302 k); its mean splicing error 1.72 mm\n");
  fs::remove_all(root);
  return 0;
}
