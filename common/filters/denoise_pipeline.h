// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A denoising pipeline as a rig configures it: outlier filters applied one after the
// other, each to the survivors of the previous. The same steps run on the device after
// each view and in `sherd denoise` on the host.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/filters/denoise.h"

namespace sherd {

struct DenoiseStep {
  enum class Method { kStatistical, kRadius, kComponents, kKMeans };
  Method method = Method::kStatistical;
  StatisticalOptions statistical;
  RadiusOptions radius;
  ComponentOptions components;
  KMeansOptions kmeans;
  void Check() const;
};

std::string MethodName(DenoiseStep::Method m);
// "statistical" | "radius" | "components" | "kmeans"; throws InputError otherwise.
DenoiseStep::Method ParseMethod(const std::string& name);

// One step from its JSON form ({"method": "radius", "radius_mm": 0.8, ...}); `path` names it
// in errors, which are ConfigKeyError naming the key at fault.
DenoiseStep DenoiseStepFromJson(const nlohmann::json& j, const std::string& path);
nlohmann::json DenoiseStepToJson(const DenoiseStep& step);

// The keep mask of the whole pipeline over `cloud`.
std::vector<std::uint8_t> DenoiseKeep(const PointCloud& cloud, const std::vector<DenoiseStep>& steps);

}  // namespace sherd
