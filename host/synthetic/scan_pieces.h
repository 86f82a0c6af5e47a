// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A fragment scanned on the virtual rig, as a conservator scans each piece: the mesh is
// laid on the platter (as the rig places any mesh: lowest point down, centred on the axis),
// `sherd-scan scan --rig sim` turns it and writes a session, and `sherd register` fuses the
// views into one cloud. The host links no drivers, so the scan runs as a program.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/geometry/transform.h"

namespace sherd {

struct PieceScanOptions {
  std::string scanner;  // the sherd-scan program; empty: found as FindScanner says
  int views = 0;        // views over the turn; 0: the virtual rig's plan
  void Check() const;
};

struct PieceScan {
  // Where the registered cloud's points lie in the mesh file's frame. Exact: it comes from
  // the rig's truth for the first view, which fixes the model's frame.
  Rigid3d mesh_from_model = Rigid3d::Identity();
  nlohmann::json registration;  // register's report
};

// `given` if set; else sherd-scan beside this program, or in the build tree's device/
// folder beside its host/; else "sherd-scan", to be looked up on PATH.
std::string FindScanner(const std::string& given);

// Runs argv[0] (looked up on PATH if it has no slash) and waits. Throws InputError naming
// `what` and the program when there is no such program, Error when it cannot start, exits
// non-zero or is killed.
void RunProgram(const std::vector<std::string>& argv, const std::string& what);

// Scans `mesh_file` (a mesh written in the piece's frame) into `session_dir` and registers
// the views into `model` (a PLY; the report goes beside it as .json). A session that an
// interrupted run left in `session_dir` is resumed, a complete one reused.
PieceScan ScanPiece(const std::filesystem::path& mesh_file, const std::filesystem::path& session_dir,
                    const std::filesystem::path& model, const PieceScanOptions& options);

}  // namespace sherd
