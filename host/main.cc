// SPDX-License-Identifier: GPL-3.0-or-later
// sherd: the host tool.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "common/error.h"
#include "common/main_guard.h"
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
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return sherd::GuardedMain("sherd", [&] { return Run(argc, argv); });
}
