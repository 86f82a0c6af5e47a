// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/filters/denoise_pipeline.h"

#include <set>

#include "common/base/error.h"

namespace sherd {

using nlohmann::json;
using Method = DenoiseStep::Method;

void DenoiseStep::Check() const {
  switch (method) {
    case Method::kStatistical: statistical.Check(); break;
    case Method::kRadius: radius.Check(); break;
    case Method::kComponents: components.Check(); break;
    case Method::kKMeans: kmeans.Check(); break;
  }
}

std::string MethodName(Method m) {
  switch (m) {
    case Method::kStatistical: return "statistical";
    case Method::kRadius: return "radius";
    case Method::kComponents: return "components";
    case Method::kKMeans: return "kmeans";
  }
  return "?";
}

Method ParseMethod(const std::string& name) {
  for (Method m : {Method::kStatistical, Method::kRadius, Method::kComponents, Method::kKMeans})
    if (MethodName(m) == name) return m;
  throw InputError(Cat("unknown denoising method '", name, "' (statistical, radius, components, kmeans)"));
}

namespace {

template <typename T>
void Take(const json& j, const std::string& path, const char* key, T* out) {
  if (!j.contains(key)) return;
  const json& v = j.at(key);
  const bool ok = std::is_same_v<T, bool> ? v.is_boolean()
                  : std::is_integral_v<T> ? v.is_number_integer()
                                          : v.is_number();
  if (!ok) throw ConfigKeyError(Cat(path, ".", key), Cat(path, ".", key, ": expected a number, got ", v.dump()));
  *out = v.get<T>();
}

}  // namespace

DenoiseStep DenoiseStepFromJson(const json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigKeyError(path, Cat(path, ": a denoising step must be a table"));
  if (!j.contains("method") || !j["method"].is_string())
    throw ConfigKeyError(path, Cat(path, ": needs method = \"statistical\" | \"radius\" | \"components\" | \"kmeans\""));
  DenoiseStep s;
  try {
    s.method = ParseMethod(j["method"].get<std::string>());
  } catch (const InputError& e) {
    throw ConfigKeyError(path + ".method", Cat(path, ".method: ", e.what()));
  }
  std::set<std::string> allowed = {"method"};
  auto key = [&](const char* k) {
    allowed.insert(k);
    return k;
  };
  switch (s.method) {
    case Method::kStatistical:
      Take(j, path, key("k"), &s.statistical.k);
      Take(j, path, key("std_ratio"), &s.statistical.std_ratio);
      break;
    case Method::kRadius:
      Take(j, path, key("radius_mm"), &s.radius.radius_mm);
      Take(j, path, key("min_neighbors"), &s.radius.min_neighbors);
      break;
    case Method::kComponents:
      Take(j, path, key("radius_mm"), &s.components.radius_mm);
      Take(j, path, key("min_size"), &s.components.min_size);
      break;
    case Method::kKMeans:
      Take(j, path, key("k_r"), &s.kmeans.k_r);
      Take(j, path, key("points_per_layer"), &s.kmeans.points_per_layer);
      Take(j, path, key("min_classes"), &s.kmeans.min_classes);
      Take(j, path, key("max_classes"), &s.kmeans.max_classes);
      Take(j, path, key("iterations"), &s.kmeans.iterations);
      break;
  }
  for (const auto& [k, v] : j.items()) {
    if (allowed.count(k)) continue;
    std::string list;
    for (const auto& a : allowed) list += " " + a;
    throw ConfigKeyError(Cat(path, ".", k), Cat(path, ".", k, ": not a setting of method ", MethodName(s.method),
                                                " (", list.substr(1), ")"));
  }
  try {
    s.Check();
  } catch (const InputError& e) {
    throw ConfigKeyError(path, Cat(path, ": ", e.what()));
  }
  return s;
}

json DenoiseStepToJson(const DenoiseStep& s) {
  json j = {{"method", MethodName(s.method)}};
  switch (s.method) {
    case Method::kStatistical: j.update({{"k", s.statistical.k}, {"std_ratio", s.statistical.std_ratio}}); break;
    case Method::kRadius:
      j.update({{"radius_mm", s.radius.radius_mm}, {"min_neighbors", s.radius.min_neighbors}});
      break;
    case Method::kComponents:
      j.update({{"radius_mm", s.components.radius_mm}, {"min_size", s.components.min_size}});
      break;
    case Method::kKMeans:
      j.update({{"k_r", s.kmeans.k_r},
                {"points_per_layer", s.kmeans.points_per_layer},
                {"min_classes", s.kmeans.min_classes},
                {"max_classes", s.kmeans.max_classes},
                {"iterations", s.kmeans.iterations}});
      break;
  }
  return j;
}

std::vector<std::uint8_t> DenoiseKeep(const PointCloud& cloud, const std::vector<DenoiseStep>& steps) {
  std::vector<std::uint8_t> keep(cloud.size(), 1);
  std::vector<std::uint32_t> alive(cloud.size());
  for (std::size_t i = 0; i < alive.size(); ++i) alive[i] = std::uint32_t(i);
  const PointCloud* current = &cloud;  // the survivors so far, copied only once a step removes some
  PointCloud survivors;
  for (const auto& step : steps) {
    step.Check();
    std::vector<std::uint8_t> k;
    switch (step.method) {
      case Method::kStatistical: k = StatisticalKeep(*current, step.statistical); break;
      case Method::kRadius: k = RadiusKeep(*current, step.radius); break;
      case Method::kComponents: k = ComponentKeep(*current, step.components); break;
      case Method::kKMeans: k = KMeansKeep(*current, step.kmeans); break;
    }
    std::vector<std::uint32_t> next;
    for (std::size_t i = 0; i < k.size(); ++i) {
      if (k[i])
        next.push_back(alive[i]);
      else
        keep[alive[i]] = 0;
    }
    alive = std::move(next);
    if (&step != &steps.back()) {
      survivors = Select(*current, k);
      current = &survivors;
    }
  }
  return keep;
}

}  // namespace sherd
