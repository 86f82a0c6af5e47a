// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A fracture set made, spliced and evaluated against its truth: shared by the splicing tests.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "host/splicing/splice.h"
#include "host/synthetic/evaluate.h"
#include "host/synthetic/fracture.h"

namespace sherd::testing {

struct Case {
  const char* source;
  int pieces;
  unsigned seed;
  int intruders = 0;
  int drop = 0;
  int points = 0;  // > 0: scanner-like clouds of this many points, seen from `views` sides
  int views = 3;
  bool scan = false;  // each piece scanned on the virtual rig and registered
  int scan_views = 0;  // 0: the rig's plan (24 views)
};

// With `reuse_set`, the set already written under dir/set is spliced again.
inline nlohmann::json SpliceAndEvaluate(const Case& c, const std::filesystem::path& dir,
                                        const SpliceOptions& options = {}, bool reuse_set = false) {
  if (!reuse_set) {
    std::filesystem::remove_all(dir);
    FractureOptions fo;
    fo.pieces = c.pieces;
    fo.seed = c.seed;
    fo.intruders = c.intruders;
    fo.drop = c.drop;
    fo.points = c.points;
    fo.views = c.views;
    fo.scan = c.scan;
    fo.scan_views = c.scan_views;
    fo.scanner = SHERD_SCAN_EXE;
    if (IsGlass(c.source)) {  // as `sherd fracture` breaks glass
      fo.roughness_mm = kGlassRoughnessMm;
      fo.wavelength_mm = kGlassWavelengthMm;
      fo.voxel_mm = GlassVoxel(c.source);
    }
    WriteFractureSet(c.source, dir / "set", fo);
  }
  const SpliceResult r = Splice(ExpandFragmentPaths({(dir / "set").string()}), options);
  WriteSplice(r, dir / "out");
  nlohmann::json e = EvaluateAssembly(dir / "out" / "assembly.json", dir / "set" / "truth.json").ToJson();
  std::printf(
      "%s, %d pieces (seed %u, %d dropped): %d placed, part accuracy %.3f, rotation RMSE %.4f deg, "
      "translation RMSE %.4f mm, splicing error %.4f mm, adjacency precision %.2f recall %.2f, mAP %.3f (%.1f s)\n",
      c.source, c.pieces, c.seed, c.drop, e["placed"].get<int>(), e["part_accuracy"].get<double>(),
      e["rotation_rmse_deg"].get<double>(), e["translation_rmse_mm"].get<double>(),
      e["splicing_error_mm"].get<double>(), e["adjacency_precision"].get<double>(), e["adjacency_recall"].get<double>(),
      e["retrieval_map"].get<double>(), r.seconds_analysis + r.seconds_matching + r.seconds_assembly);
  return e;
}

inline void ExpectSolved(const nlohmann::json& e, int pieces, double max_rotation_rmse_deg = 0.2) {
  EXPECT_EQ(e["placed"], pieces);
  EXPECT_DOUBLE_EQ(e["part_accuracy"].get<double>(), 1.0);
  EXPECT_LT(e["splicing_error_mm"].get<double>(), 0.2);  // paper 000: 1.72 mm
  EXPECT_LT(e["rotation_rmse_deg"].get<double>(), max_rotation_rmse_deg);
  EXPECT_DOUBLE_EQ(e["adjacency_precision"].get<double>(), 1.0);
}

}  // namespace sherd::testing
