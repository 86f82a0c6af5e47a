// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Reading JSON a user's file holds: every failure is an InputError that names the file and
// the key, never a bare JSON library exception.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/base/error.h"

namespace sherd {

// The text parsed; InputError naming `name` when it is not JSON.
nlohmann::json ParseJsonText(const std::string& text, const std::string& name);
// A file parsed; InputError naming it when it is missing or not JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& file);

// Key `key` of object `j` as T; `where` is the JSON path so far, for the error.
template <typename T>
T JsonGet(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw InputError(Cat(where, ": missing key '", key, "'"));
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(Cat(where, ".", key, ": wrong type (", j.at(key).type_name(), ")"));
  }
}

// The same, or `fallback` when the key is absent or null.
template <typename T>
T JsonGetOr(const nlohmann::json& j, const char* key, const T& fallback, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || j.at(key).is_null()) return fallback;
  return JsonGet<T>(j, key, where);
}

}  // namespace sherd
