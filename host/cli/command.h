// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The host tool's subcommands, one file each, listed in one table (commands.cc). A command
// adds its options to its own CLI11 subcommand and hands back what runs it once the command
// line is parsed; the options' values live in state the runner owns.
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace sherd::cli {

struct Context {
  bool quiet = false;  // --quiet: no progress or summary on stderr
};

// Runs the parsed command; its value is the exit status (0, 1 or 2, docs/formats.md).
using Runner = std::function<int(const Context&)>;

struct Command {
  const char* name;
  const char* summary;
  Runner (*add)(CLI::App& sub);
};

const std::vector<Command>& Commands();

// One line per subcommand, in the table's order.
Runner AddInfo(CLI::App& sub);
Runner AddCalibrate(CLI::App& sub);
Runner AddDecode(CLI::App& sub);
Runner AddAlign(CLI::App& sub);
Runner AddDenoise(CLI::App& sub);
Runner AddRegister(CLI::App& sub);
Runner AddFracture(CLI::App& sub);
Runner AddPuzzle(CLI::App& sub);
Runner AddSplice(CLI::App& sub);
Runner AddEvaluate(CLI::App& sub);
Runner AddDraw(CLI::App& sub);
Runner AddProfile(CLI::App& sub);

}  // namespace sherd::cli
