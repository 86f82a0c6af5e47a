// SPDX-License-Identifier: GPL-3.0-or-later
// sherd align SRC TGT --out T.json: one cloud onto another.
#include <iostream>
#include <memory>
#include <string>

#include "host/cli/command.h"
#include "common/base/error.h"
#include "host/registration/align.h"

namespace sherd::cli {

Runner AddAlign(CLI::App& sub) {
  struct Args {
    std::string source, target, init, out, kernel = "tukey";
    AlignOptions options;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("SRC", a->source, "PLY or OBJ cloud to move")->required()->check(CLI::ExistingFile);
  sub.add_option("TGT", a->target, "PLY or OBJ cloud to move it onto (normals estimated if absent)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* init_option = sub.add_option("--init", a->init, "initial target_from_source (a transform JSON file)")->check(CLI::ExistingFile);
  sub.add_flag("--global", a->options.global,
               "no start: register globally first (FPFH + RANSAC, ICP at the data's scale), for a start far off")
      ->excludes(init_option);
  sub.add_option("--min-fitness", a->options.min_fitness, "a fit pairing less of the source is a failure")
      ->capture_default_str();
  sub.add_option("--out", a->out, "transform JSON file to write")->required();
  sub.add_option("--max-distance", a->options.icp.max_correspondence_mm, "pairs farther apart are ignored, mm")
      ->capture_default_str();
  sub.add_option("--kernel", a->kernel, "robust kernel: tukey | huber | l2")
      ->check(CLI::IsMember({"tukey", "huber", "l2"}))
      ->capture_default_str();
  sub.add_option("--kernel-scale", a->options.icp.kernel_scale_mm, "kernel scale on the point-to-plane residual, mm")
      ->capture_default_str();
  sub.add_option("--iterations", a->options.icp.max_iterations, "at most this many iterations")->capture_default_str();
  return [a](const Context& ctx) {
    AlignOptions o = a->options;
    o.icp.kernel = a->kernel == "l2"      ? RobustKernel::kL2
                   : a->kernel == "huber" ? RobustKernel::kHuber
                                          : RobustKernel::kTukey;
    const Rigid3d init = a->init.empty() ? Rigid3d::Identity() : ReadTransformFile(a->init);
    const auto r = AlignFiles(a->source, a->target, init, o, a->out);
    const std::string figures = Cat(r.icp.iterations, " iterations, fitness ", r.icp.fitness, ", RMSE ", r.icp.rmse_mm);
    if (!r.ok()) {  // a failure is said whatever --quiet says: it is the result
      std::cerr << "sherd align: " << r.failure << " (" << figures << "); " << a->out << " not written\n";
      return 1;
    }
    if (!ctx.quiet) std::cerr << "wrote " << a->out << ": " << figures << "\n";
    return 0;
  };
}

}  // namespace sherd::cli
