// SPDX-License-Identifier: GPL-3.0-or-later
// sherd puzzle PIECES... --out DIR: pieces stored where they belong, moved apart into a puzzle.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/splicing/splice.h"
#include "host/synthetic/puzzle.h"

namespace sherd::cli {

Runner AddPuzzle(CLI::App& sub) {
  struct Args {
    std::vector<std::string> pieces;
    std::string out;
    PuzzleOptions options;
  };
  auto a = std::make_shared<Args>();
  auto& o = a->options;
  sub.add_option("PIECE", a->pieces,
                 "pieces stored assembled (PLY or OBJ), or directories of them (Breaking Bad's piece_*.obj)")
      ->required();
  sub.add_option("--out", a->out, "directory for the moved pieces, truth.json and truth/original.ply")->required();
  sub.add_option("--seed", o.seed, "random seed of the motions")->capture_default_str();
  sub.add_option("--shift", o.shift_diagonals, "the motions' translations, up to this many set diagonals")
      ->capture_default_str();
  sub.add_option("--touch", o.touch_diagonals,
                 "neighbours: vertices within this share of the set's diagonal of the other piece")
      ->capture_default_str();
  return [a](const Context& ctx) {
    const auto truth = WritePuzzle(ExpandFragmentPaths(a->pieces), a->out, a->options);
    if (!ctx.quiet) {
      std::cerr << "wrote " << truth["fragments"].size() << " pieces to " << a->out << ":";
      for (const auto& f : truth["fragments"])
        std::cerr << " " << f["name"].get<std::string>() << " (" << f["neighbours"].size() << " neighbours)";
      std::cerr << "\n";
    }
    return 0;
  };
}

}  // namespace sherd::cli
