// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd puzzle PIECES... --out DIR`: a puzzle from pieces stored where they belong -- as the
// Breaking Bad dataset stores its fractures (a folder of piece_*.obj, unit-normalised) and as
// most published scans of broken objects are kept. Each piece is written under a random rigid
// motion, with truth.json (sherd-fracture/1, docs/formats.md) giving where it belongs and
// which pieces it touches, so that `sherd splice` and `sherd evaluate` run on it as on a set
// made by `sherd fracture`. Units stay the files' own (truth.json says "units": "input").

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

namespace sherd {

struct PuzzleOptions {
  std::uint32_t seed = 1;
  // The motions' translations, up to this many times the set's bounding-box diagonal.
  double shift_diagonals = 2;
  // Two pieces are neighbours when this share of either one's vertices lies within
  // touch_diagonals of the set's diagonal from the other's vertices (or within 1.5 times
  // their median vertex spacing, if that is more).
  double touch_diagonals = 0.005;
  double min_touch_share = 0.01;
  void Check() const;
};

// Writes DIR/NAME.ply per piece (a mesh stays a mesh), DIR/truth/original.ply (the pieces
// where they belong) and DIR/truth.json; returns truth.json's content. Throws InputError
// naming the file for one that cannot be read, and for fewer than two pieces.
nlohmann::json WritePuzzle(const std::vector<std::filesystem::path>& pieces, const std::filesystem::path& out,
                           const PuzzleOptions& options = {});

}  // namespace sherd
