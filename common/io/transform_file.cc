// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/transform_file.h"

#include <nlohmann/json.hpp>

#include "common/base/file_util.h"
#include "common/base/json_util.h"

namespace sherd {

Rigid3d ParseTransformFile(const std::string& text, const std::string& name) {
  const nlohmann::json j = ParseJsonText(text, name);
  const nlohmann::json& m = j.is_object() && j.contains("target_from_source") ? j["target_from_source"] : j;
  return TransformFromJson(m, name + ": target_from_source");
}

Rigid3d ReadTransformFile(const std::filesystem::path& file) {
  const auto bytes = ReadFileBytes(file);
  return ParseTransformFile(std::string(bytes.begin(), bytes.end()), file.string());
}

}  // namespace sherd
