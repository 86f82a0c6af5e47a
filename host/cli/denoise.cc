// SPDX-License-Identifier: GPL-3.0-or-later
// sherd denoise IN --out OUT: outliers removed from one cloud.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "common/filters/denoise_pipeline.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "host/cli/command.h"

namespace sherd::cli {

Runner AddDenoise(CLI::App& sub) {
  struct Args {
    std::string in, out, method = "statistical";
    DenoiseStep step;
    std::optional<double> radius;
  };
  auto a = std::make_shared<Args>();
  auto& sor = a->step.statistical;
  auto& ror = a->step.radius;
  auto& com = a->step.components;
  auto& km = a->step.kmeans;
  sub.add_option("IN", a->in, "PLY or OBJ point cloud")->required()->check(CLI::ExistingFile);
  sub.add_option("--out", a->out, "PLY file to write")->required();
  sub.add_option("--method", a->method, "statistical | radius | components | kmeans (paper 000, §3.4)")
      ->check(CLI::IsMember({"statistical", "radius", "components", "kmeans"}))
      ->capture_default_str();
  sub.add_option("--k", sor.k, "statistical: neighbours")->capture_default_str();
  sub.add_option("--std-ratio", sor.std_ratio, "statistical: standard deviations")->capture_default_str();
  sub.add_option("--radius", a->radius, "radius / components: radius in mm (default 1.0 / 1.5)");
  sub.add_option("--min-neighbors", ror.min_neighbors, "radius: neighbours needed")->capture_default_str();
  sub.add_option("--min-size", com.min_size, "components: smallest group kept")->capture_default_str();
  sub.add_option("--kr", km.k_r, "kmeans: K_r, the distance cut in mean distances to the centre")
      ->capture_default_str();
  sub.add_option("--layer-points", km.points_per_layer, "kmeans: points per layer")->capture_default_str();
  return [a](const Context& ctx) {
    const PointCloud cloud = ReadPointCloud(a->in);
    DenoiseStep step = a->step;
    if (a->radius) step.radius.radius_mm = step.components.radius_mm = *a->radius;
    step.method = ParseMethod(a->method);
    const PointCloud kept = Select(cloud, DenoiseKeep(cloud, {step}));
    WritePly(a->out, kept);
    if (!ctx.quiet) std::cerr << "wrote " << a->out << ": kept " << kept.size() << " of " << cloud.size() << " points\n";
    return 0;
  };
}

}  // namespace sherd::cli
