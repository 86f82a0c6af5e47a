// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Reading JSON a user's file holds: every failure is an InputError that names the file and
// the key, never a bare JSON library exception.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>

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
  const nlohmann::json& v = j.at(key);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!v.is_number()) throw InputError(Cat(where, ".", key, ": wrong type (", v.type_name(), ")"));
    // The library converts a fraction, or a number the type cannot hold, with undefined
    // behaviour; a file's 1.3e114 for a width must be an error instead. A whole float
    // (1280.0, as some writers give integers) is taken.
    bool fits = false;
    if (v.is_number_unsigned()) {
      fits = std::in_range<T>(v.get<std::uint64_t>());
    } else if (v.is_number_integer()) {
      fits = std::in_range<T>(v.get<std::int64_t>());
    } else if (v.is_number_float()) {
      const double d = v.get<double>();
      fits = std::abs(d) < 0x1p53 && std::trunc(d) == d && std::in_range<T>(std::int64_t(d));
    }
    if (!fits) throw InputError(Cat(where, ".", key, ": expected a whole number in the range of its use, got ", v.dump()));
  }
  try {
    return v.get<T>();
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
