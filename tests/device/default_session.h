// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The virtual rig's default scan (the amphora, 24 views, on-device denoising), made once per
// test run by the `default_session` fixture (tests/CMakeLists.txt) and read by every case
// that needs it; a case run on its own, outside ctest, scans it itself. Read only: a case
// writes its own results elsewhere.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/base/error.h"
#include "common/io/session_file.h"
#include "device/scan.h"
#include "tests/cli_util.h"

namespace sherd::testing {

inline std::filesystem::path DefaultSession() {
  namespace fs = std::filesystem;
  if (const char* shared = std::getenv("SHERD_DEFAULT_SESSION"); shared && *shared) {
    const fs::path dir = shared;
    const SessionFile s = ReadSessionFile(dir / "session.json");
    if (s.status != "complete") throw Error(Cat(dir.string(), ": the shared scan is ", s.status, ", not complete"));
    return dir;
  }
  static const fs::path own = [] {
    ScanOptions o;
    o.out = ScratchDir("sherd_default_session");
    fs::remove_all(o.out);
    Scan(o);
    return o.out;
  }();
  return own;
}

}  // namespace sherd::testing
