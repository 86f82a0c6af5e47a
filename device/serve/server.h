// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd-scan serve`: the rig's web page and its JSON API (docs/formats.md) over HTTP.
// Safe by default: it listens on localhost only unless told otherwise, every request but
// the page itself and the login carries the device's token, bodies are small, and no
// path in a request leaves the sessions directory.

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include "device/rig_config.h"

namespace sherd::serve {

struct ServeOptions {
  RigConfig rig = DefaultRigConfig();
  std::filesystem::path sessions;   // where scans go; the token is kept in it
  std::string host = "127.0.0.1";   // "0.0.0.0" to serve the lab network
  int port = 8080;                  // 0: any free port (tests)
  std::size_t max_body_bytes = 64 * 1024;
  int threads = 32;                 // requests served at once
  void Check() const;
};

class Server {
 public:
  explicit Server(const ServeOptions& options);
  ~Server();
  // Binds, and returns the port. Throws Error if the address is taken.
  int Bind();
  // Serves until Stop (from another thread or a signal's watcher).
  void Run();
  void Stop();
  const std::string& token() const;
  bool token_created() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sherd::serve
