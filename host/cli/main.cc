// SPDX-License-Identifier: GPL-3.0-or-later
// sherd: the host tool. Its subcommands are listed in host/cli/commands.cc.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "common/base/main_guard.h"
#include "host/cli/command.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"sherd: turn scan sessions into models and reassemble broken relics"};
  app.require_subcommand(1);
  app.fallthrough();
  sherd::cli::Context ctx;
  app.add_flag("--quiet,-q", ctx.quiet, "no progress output");
  std::vector<std::pair<CLI::App*, sherd::cli::Runner>> commands;
  for (const auto& c : sherd::cli::Commands()) {
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    commands.emplace_back(sub, c.add(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  for (const auto& [sub, run] : commands)
    if (*sub) return run(ctx);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return sherd::GuardedMain("sherd", [&] { return Run(argc, argv); });
}
