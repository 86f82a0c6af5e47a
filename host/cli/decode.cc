// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/cli/decode.h"
#include "host/cli/command.h"

#include <iostream>
#include <memory>

#include "common/base/error.h"
#include "common/sl/calibration.h"

namespace sherd {

nlohmann::json DecodeRawFolder(const std::filesystem::path& raw_dir, const std::filesystem::path& calibration,
                               const std::filesystem::path& out, int camera, const ViewOptions& options) {
  const Calibration cal = ReadCalibration(calibration);
  SHERD_CHECK_INPUT(camera >= 0 && camera < int(cal.cameras.size()), calibration.string(), ": has no camera ", camera);
  const RawView raw = ReadRawView(raw_dir);
  const PinholeCamera& c = cal.cameras[camera].intrinsics;
  SHERD_CHECK_INPUT(raw.frames[0].cols == c.width && raw.frames[0].rows == c.height, raw_dir.string(), ": frames are ",
                    raw.frames[0].cols, "x", raw.frames[0].rows, " but camera ", cal.cameras[camera].name, " of ",
                    calibration.string(), " is ", c.width, "x", c.height);
  SHERD_CHECK_INPUT(raw.set.options.width == cal.projector.width && raw.set.options.height == cal.projector.height,
                    raw_dir.string(), ": patterns are for a ", raw.set.options.width, "x", raw.set.options.height,
                    " projector, the calibration's is ", cal.projector.width, "x", cal.projector.height);
  const ViewResult r = ProcessView(raw.set, raw.frames, raw.bits, Triangulator(cal, camera), options);
  WriteViewCloud(out, r.map.cloud);
  return {{"points", r.map.cloud.size()}, {"decoded_pixels", r.decoded.Valid()}, {"noise_dn", r.decoded.noise}};
}

}  // namespace sherd

namespace sherd::cli {

Runner AddDecode(CLI::App& sub) {
  struct Args {
    std::string raw_dir, calibration, out;
    int camera = 0;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("RAW_DIR", a->raw_dir, "folder with patterns.json and the frames")->required()->check(CLI::ExistingDirectory);
  sub.add_option("--calibration", a->calibration, "calibration.json of the rig")->required()->check(CLI::ExistingFile);
  sub.add_option("--out", a->out, "PLY file to write")->required();
  sub.add_option("--camera", a->camera, "camera index in the calibration")->capture_default_str();
  return [a](const Context& ctx) {
    const auto r = DecodeRawFolder(a->raw_dir, a->calibration, a->out, a->camera);
    if (!ctx.quiet)
      std::cerr << "wrote " << a->out << ": " << r["points"] << " points (camera noise " << r["noise_dn"].get<double>()
                << " grey levels)\n";
    return 0;
  };
}

}  // namespace sherd::cli
