// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/cli/command.h"

namespace sherd::cli {

const std::vector<Command>& Commands() {
  static const std::vector<Command> table = {
      {"info", "print what a PLY or OBJ file holds (elements, properties, bounding box)", AddInfo},
      {"calibrate", "solve the rig's calibration again from sherd-scan calibrate's captures, or import one", AddCalibrate},
      {"decode", "decode a raw capture folder (a session's raw/NNN, or any rig's with a sherd-patterns/2 manifest)",
       AddDecode},
      {"align", "register one cloud onto another (point-to-plane ICP)", AddAlign},
      {"denoise", "remove outliers from a point cloud", AddDenoise},
      {"register", "register a scan session's views and fuse them into one model", AddRegister},
      {"fracture", "break a solid into a ground-truth set of fragments under random poses", AddFracture},
      {"puzzle", "move pieces stored assembled apart into a puzzle with its truth (Breaking Bad's layout)", AddPuzzle},
      {"splice", "reassemble the fragments of a broken object", AddSplice},
      {"evaluate", "compare an assembly with the truth of a fracture set", AddEvaluate},
      {"draw", "draw a model's feature lines in orthographic views (SVG, PDF, PNG)", AddDraw},
      {"profile", "a vessel's or a sherd's profile: its axis, walls, thickness and rim diameter", AddProfile},
  };
  return table;
}

}  // namespace sherd::cli
