// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd register SCAN.ply SCAN.ply ... --out MODEL.ply`: scans from any scanner, each in
// its own frame and units, in any order, with no prior (multiway.h), fused into one model
// in millimetres; a Sherd session may stand among them (its views registered first, then
// taken as one scan). MODEL.json ("sherd-registration/1", docs/formats.md) gives each
// input's `model_from_scan`, every pair's overlap and RMSE, and which scans could not be
// placed and why.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "host/registration/multiway.h"
#include "host/registration/register.h"

namespace sherd {

// The files' length unit: stated, or told from the data (auto).
struct ScanUnits {
  std::string name = "mm";  // mm, cm, m
  double to_mm = 1;
  bool automatic = false;
  std::string why;          // how auto decided
};
// `asked` is "mm", "cm", "m" or "auto"; `raw` a scan's scale in its file's units (each
// file is told apart on its own: an archive may mix them).
// Auto takes metres when the scans are under 8 units across (no scanner of this kind sees a
// whole object smaller than 8 mm, and few objects are larger than 8 m), else millimetres.
ScanUnits DecideUnits(const std::string& asked, const ScanScale& raw);

struct ScanFileOptions {
  std::string units = "auto";
  std::filesystem::path poses;  // optional: initial model_from_scan per input (docs/formats.md)
  MultiwayOptions multiway;  // its turntable_deg: the inputs are views in order around an axis
  void Check() const;
};

// One input: a scan file, or a session directory.
struct ScanInput {
  std::filesystem::path path;
  bool session = false;
  long points = 0;
  bool normals_estimated = false;
  ScanUnits units;  // the file's (a session's are mm)
};

struct ScanRegistrationReport {
  std::filesystem::path model;
  std::vector<ScanInput> inputs;
  std::vector<RegisteredSession> sessions;  // the inputs that are sessions, their views dropped once fused
  MultiwayResult multiway;
  ExposureResult exposure;
  double fusion_cell_mm = 0;
  FusionReport fusion;
  std::optional<MeshReport> mesh;
  double seconds = 0;
  int placed() const;
  nlohmann::json ToJson() const;
};

// Reads the inputs, registers them, writes the model (the placed scans fused, mm) and
// MODEL.json beside it. Throws InputError for unreadable inputs or bad options; scans that
// fit nothing are left out and named in the report. `o.fusion.cell_mm` 0: two spacings.
ScanRegistrationReport RegisterScanFiles(const std::vector<std::filesystem::path>& inputs,
                                         const std::filesystem::path& out_model, const RegisterOptions& o,
                                         const ScanFileOptions& f);

// Initial poses for the inputs from a poses file: a registration report (its "scans", by
// file name) or an array of transforms in input order. Throws InputError naming the file.
std::vector<std::optional<Rigid3d>> ReadPosesFile(const std::filesystem::path& file,
                                                  const std::vector<std::filesystem::path>& inputs);

}  // namespace sherd
