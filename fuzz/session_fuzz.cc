// SPDX-License-Identifier: GPL-3.0-or-later
// A scan session's session.json, as `sherd register` reads a session directory. The input
// is the file's text; the directory around it holds a valid calibration and no views, so a
// view the file names is a missing file, which must be named too.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "common/base/file_util.h"
#include "fuzz/fuzz_util.h"
#include "host/registration/session.h"

namespace {

// The virtual rig's nominal calibration, as `sherd-scan capture --rig sim` writes it.
constexpr const char* kCalibration = R"({"cameras":[{"K":[1800.0,0.0,639.5,0.0,1800.0,511.5,0.0,0.0,1.0],"distortion":[],"height":1024,"name":"sim0","reprojection_rms_px":0.0,"width":1280}],"format":"sherd-calibration/1","projector":{"K":[1600.0,0.0,639.5,0.0,1600.0,399.5,0.0,0.0,1.0],"camera_from_projector":[[0.931703441044118,0.12422852328807822,-0.3413150625861876,136.52602503447505,-0.12422852328807822,0.9920108202582094,0.02195009094053363,-8.780036376213445,0.34131506258618766,0.021950090940533566,0.9396926207859084,24.12295168563662,0.0,0.0,0.0,1.0]],"distortion":[],"height":800,"width":1280},"turntable":{"camera_from_turntable":[[1.0,6.123233995736766e-17,-0.0,3.1554436208840472e-30,2.0942693688384956e-17,-0.34202014332566866,-0.9396926207859084,65.7784834550136,-5.753957801139251e-17,0.9396926207859084,-0.34202014332566866,423.94141003279685,0.0,0.0,0.0,1.0]],"direction":1,"steps_per_turn":51200},"units":"mm"})";

std::filesystem::path SessionDir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("sherd-session-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    sherd::WriteFileAtomically(d / "calibration.json", kCalibration);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = SessionDir();
  sherd::WriteFileAtomically(dir / "session.json", sherd::fuzz::Text(data, size));
  sherd::fuzz::Expect([&] { sherd::ReadSession(dir); });
  return 0;
}
