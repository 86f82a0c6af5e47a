// SPDX-License-Identifier: GPL-3.0-or-later
// sherd: the host tool.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "common/error.h"
#include "common/main_guard.h"
#include "host/decode.h"
#include "host/info.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"sherd: turn scan sessions into models and reassemble broken relics"};
  app.require_subcommand(1);
  app.fallthrough();
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "no progress output");

  auto* info = app.add_subcommand("info", "print what a PLY or OBJ file holds (elements, properties, bounding box)");
  std::vector<std::string> files;
  bool as_json = false;
  sherd::InfoOptions io;
  info->add_option("FILE", files, "PLY or OBJ files")->required()->check(CLI::ExistingFile);
  info->add_flag("--json", as_json, "print JSON instead of text");
  info->add_flag("--drop-nonfinite", io.drop_nonfinite, "drop points with NaN or infinite values instead of failing");

  auto* decode = app.add_subcommand("decode", "decode a raw capture folder (raw/NNN of a session) into a partial cloud");
  std::string raw_dir, calibration, out;
  int camera = 0;
  decode->add_option("RAW_DIR", raw_dir, "folder with patterns.json and the frames")->required()->check(CLI::ExistingDirectory);
  decode->add_option("--calibration", calibration, "calibration.json of the rig")->required()->check(CLI::ExistingFile);
  decode->add_option("--out", out, "PLY file to write")->required();
  decode->add_option("--camera", camera, "camera index in the calibration")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (*info) {
    for (const auto& f : files) {
      const auto j = sherd::FileInfo(f, io);
      std::cout << (as_json ? j.dump(2) + "\n" : sherd::FormatInfo(j));
    }
    return 0;
  }
  if (*decode) {
    const auto r = sherd::DecodeRawFolder(raw_dir, calibration, out, camera);
    if (!quiet)
      std::cerr << "wrote " << out << ": " << r["points"] << " points (camera noise " << r["noise_dn"].get<double>()
                << " grey levels)\n";
    return 0;
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return sherd::GuardedMain("sherd", [&] { return Run(argc, argv); });
}
