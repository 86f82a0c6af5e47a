// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the PLY and OBJ readers: any input must either parse or throw
// InputError. Anything else (a crash, a sanitizer report, another exception, an
// allocation beyond -malloc_limit_mb) is a bug.
#include <cstddef>
#include <cstdint>

#include "common/base/error.h"
#include "common/io/obj.h"
#include "common/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const char* bytes = reinterpret_cast<const char*>(data);
  for (bool drop : {false, true}) {
    try {
      sherd::PlyReadOptions o;
      o.drop_nonfinite = drop;
      const sherd::PlyData d = sherd::ParsePly(bytes, size, "fuzz.ply", o);
      d.cloud.Check();
    } catch (const sherd::InputError&) {
    }
  }
  try {
    sherd::ParseObj(bytes, size, "fuzz.obj").Check();
  } catch (const sherd::InputError&) {
  }
  return 0;
}
