// SPDX-License-Identifier: GPL-3.0-or-later
// sherd calibrate CAPTURES --out calibration.json: the rig solved again from the captures
// `sherd-scan calibrate` kept; or --import FILE: a calibration of another tool (OpenCV
// FileStorage) taken over, with its key names and R/T direction stated.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/calib/opencv_import.h"
#include "common/calib/rig_calibration.h"
#include "common/sim/render.h"
#include "host/cli/command.h"

namespace sherd::cli {
namespace fs = std::filesystem;

namespace {

struct Args {
  std::string dir, out, import, base, report;
  RigCalibrationOptions solve;
  OpenCvImport keys;
  std::string units = "mm";
};

void AddImportOptions(CLI::App& sub, Args& a) {
  auto& k = a.keys;
  sub.add_option("--import", a.import, "an OpenCV FileStorage calibration (YAML or XML) to take over")
      ->check(CLI::ExistingFile);
  sub.add_option("--base", a.base, "import: calibration.json for what the file lacks (default: the virtual rig's design)")
      ->check(CLI::ExistingFile);
  sub.add_option("--camera-matrix-key", k.camera_matrix, "import: key of the camera's 3x3 matrix")->capture_default_str();
  sub.add_option("--camera-distortion-key", k.camera_distortion, "import: key of its distortion")->capture_default_str();
  sub.add_option("--projector-matrix-key", k.projector_matrix, "import: key of the projector's 3x3 matrix");
  sub.add_option("--projector-distortion-key", k.projector_distortion, "import: key of its distortion");
  sub.add_option("--rotation-key", k.rotation, "import: key of R (3x3 or a rotation vector)");
  sub.add_option("--translation-key", k.translation, "import: key of T");
  sub.add_option("--rt", k.rt, "import: what R, T map")
      ->check(CLI::IsMember({"projector_from_camera", "camera_from_projector"}))
      ->capture_default_str();
  sub.add_option("--units", a.units, "import: the unit of T")->check(CLI::IsMember({"mm", "cm", "m"}))->capture_default_str();
  sub.add_option("--camera-width", k.camera_width, "import: camera width (when the file lacks image_width)");
  sub.add_option("--camera-height", k.camera_height, "import: camera height");
  sub.add_option("--projector-width", k.projector_width, "import: projector width");
  sub.add_option("--projector-height", k.projector_height, "import: projector height");
}

int Import(const Args& a, const Context& ctx) {
  OpenCvImport k = a.keys;
  k.millimetres_per_unit = a.units == "m" ? 1000 : a.units == "cm" ? 10 : 1;
  Calibration base = a.base.empty() ? VirtualRigModel::Default().TrueCalibration() : ReadCalibration(a.base);
  const Calibration c = ImportOpenCv(a.import, k, base);
  WriteCalibration(a.out, c);
  if (!ctx.quiet) std::cerr << "wrote " << a.out << " from " << a.import << "\n";
  return 0;
}

}  // namespace

Runner AddCalibrate(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  sub.add_option("CAPTURES", a->dir, "a directory from sherd-scan calibrate (or its captures/)");
  sub.add_option("--out", a->out, "calibration.json to write")->required();
  sub.add_option("--report", a->report, "the report (residuals, uncertainties, refused captures) as JSON");
  sub.add_option("--camera-model", a->solve.camera.distortion, "camera lens model: k1, k1k2, k1k2p1p2, k1k2p1p2k3, rational")
      ->capture_default_str();
  sub.add_option("--projector-model", a->solve.projector.distortion, "projector lens model")->capture_default_str();
  AddImportOptions(sub, *a);
  return [a](const Context& ctx) {
    if (!a->import.empty()) {
      SHERD_CHECK_INPUT(a->dir.empty(), "calibrate: give CAPTURES or --import, not both");
      return Import(*a, ctx);
    }
    SHERD_CHECK_INPUT(!a->dir.empty(), "calibrate: give CAPTURES (a sherd-scan calibrate directory) or --import FILE");
    fs::path dir = a->dir;
    if (!fs::exists(dir / kCapturesManifest) && fs::exists(dir / "captures" / kCapturesManifest)) dir /= "captures";
    const RigCalibration r = SolveRigCalibration(dir, a->solve);
    WriteCalibration(a->out, r.calibration);
    if (!a->report.empty()) WriteFileAtomically(a->report, r.report.dump(2) + "\n");
    for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
    if (!ctx.quiet) {
      const auto& c = r.calibration;
      std::cerr << "wrote " << a->out << ": camera RMS " << c.cameras[0].reprojection_rms_px << " px";
      if (r.report.contains("projector"))
        std::cerr << ", projector RMS " << r.report["projector"].value("rms_px", 0.0) << " px";
      if (r.report.contains("turntable"))
        std::cerr << ", turntable circles " << r.report["turntable"].value("circle_rms_mm", 0.0) << " mm";
      std::cerr << "\n";
    }
    return 0;
  };
}

}  // namespace sherd::cli
