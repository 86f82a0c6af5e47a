// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/base/json_util.h"

#include "common/base/file_util.h"

namespace sherd {

nlohmann::json ParseJsonText(const std::string& text, const std::string& name) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // a syntax error, or a number out of range
    throw InputError(Cat(name, ": not valid JSON: ", e.what()));
  }
}

nlohmann::json ReadJsonFile(const std::filesystem::path& file) {
  const auto bytes = ReadFileBytes(file);
  return ParseJsonText(std::string(bytes.begin(), bytes.end()), file.string());
}

}  // namespace sherd
