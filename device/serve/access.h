// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Who may use the rig's web page, and which files a request may reach.

#include <filesystem>
#include <string>

#include "common/base/error.h"

namespace sherd::serve {

// A request refused, with the HTTP status that says why.
class Refused : public InputError {
 public:
  Refused(int status, const std::string& what) : InputError(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

struct AccessToken {
  std::string value;     // 64 hex digits
  bool created = false;  // made just now: print it once
};

// The token in `file`, or a new one (32 bytes from the kernel's random source) written
// there readable by its owner only.
AccessToken LoadOrCreateToken(const std::filesystem::path& file);

// Whether an Authorization header ("Bearer TOKEN") carries the token; compares in constant time.
bool Authorised(const std::string& token, const std::string& authorization);

// A session's name: 1-64 letters, digits, '-', '_' or '.', not starting with '.'.
bool ValidSessionName(const std::string& name);

// root/name/relative when it stays inside root: `relative` is made of valid names joined
// by '/', and no part of the way (root excepted) may be a symbolic link. Refused (404)
// otherwise, naming what.
std::filesystem::path InsideSessions(const std::filesystem::path& root, const std::string& name,
                                     const std::string& relative = "");

}  // namespace sherd::serve
