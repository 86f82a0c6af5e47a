// SPDX-License-Identifier: GPL-3.0-or-later
// sherd evaluate ASSEMBLY --truth TRUTH: an assembly scored against its fracture set's truth.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "host/cli/command.h"
#include "host/synthetic/evaluate.h"

namespace sherd::cli {

namespace {

void PrintText(const Evaluation& e) {
  std::printf("placed %d of %d fragments\n", e.placed, e.fragments);
  std::printf("rotation RMSE      %.4f deg\ntranslation RMSE   %.4f mm\n", e.rotation_rmse_deg, e.translation_rmse_mm);
  std::printf("part accuracy      %.1f %% (chamfer < %.3f mm)\n", 100 * e.part_accuracy, e.part_threshold_mm);
  std::printf("shape chamfer      %.4f mm\nsplicing error     %.4f mm (mean, points on the breaks)\n",
              e.shape_chamfer_mm, e.splicing_error_mm);
  std::printf("adjacency          precision %.3f, recall %.3f\n", e.adjacency_precision, e.adjacency_recall);
  std::printf("retrieval mAP      %.3f (k-means curvature words: %.3f)\n", e.retrieval_map, e.retrieval_map_kmeans);
  std::printf("intruders          %d of %d excluded; true fragments excluded: %d\n", e.intruders_excluded, e.intruders,
              e.true_fragments_excluded);
}

}  // namespace

Runner AddEvaluate(CLI::App& sub) {
  struct Args {
    std::string assembly, truth;
    EvaluateOptions options;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("ASSEMBLY", a->assembly, "assembly.json written by sherd splice")->required()->check(CLI::ExistingFile);
  sub.add_option("--truth", a->truth, "truth.json written by sherd fracture")->required()->check(CLI::ExistingFile);
  sub.add_option("--part-threshold", a->options.part_threshold_mm,
                 "part accuracy's chamfer threshold, mm (0: 1 % of the object's diagonal)")
      ->capture_default_str();
  sub.add_flag("--json", a->json, "print JSON instead of text");
  return [a](const Context&) {
    const auto e = EvaluateAssembly(a->assembly, a->truth, a->options);
    if (a->json)
      std::cout << e.ToJson().dump(2) << "\n";
    else
      PrintText(e);
    return 0;
  };
}

}  // namespace sherd::cli
