// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What every fuzz target asks of a reader: any input either parses or throws InputError
// naming what is wrong. Anything else (a crash, a sanitizer report, another exception such
// as a bare JSON type error, an allocation beyond -malloc_limit_mb) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/base/error.h"

namespace sherd::fuzz {

inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

template <typename Read>
void Expect(Read&& read) {
  try {
    read();
  } catch (const InputError&) {
  }
}

}  // namespace sherd::fuzz
