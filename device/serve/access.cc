// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/serve/access.h"

#include <sys/stat.h>

#include <array>
#include <cstdio>
#include <random>
#include <sstream>

#include "common/base/file_util.h"

namespace sherd::serve {
namespace fs = std::filesystem;

AccessToken LoadOrCreateToken(const fs::path& file) {
  AccessToken t;
  if (fs::exists(file)) {
    const auto bytes = ReadFileBytes(file);
    t.value.assign(bytes.begin(), bytes.end());
    while (!t.value.empty() && (t.value.back() == '\n' || t.value.back() == '\r')) t.value.pop_back();
    SHERD_CHECK_INPUT(t.value.size() >= 32, file.string(), ": the token is too short (delete the file for a new one)");
    return t;
  }
  std::random_device random;  // the kernel's getrandom on Linux
  static const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) {
    const unsigned byte = random() & 0xff;
    t.value += hex[byte >> 4];
    t.value += hex[byte & 15];
  }
  fs::create_directories(file.parent_path());
  const mode_t old = ::umask(077);  // owner only, from the moment it exists
  try {
    WriteFileAtomically(file, t.value + "\n");
  } catch (...) {
    ::umask(old);
    throw;
  }
  ::umask(old);
  t.created = true;
  return t;
}

bool Authorised(const std::string& token, const std::string& authorization) {
  static const std::string scheme = "Bearer ";
  if (authorization.size() != scheme.size() + token.size() || authorization.compare(0, scheme.size(), scheme) != 0)
    return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < token.size(); ++i) diff |= static_cast<unsigned char>(token[i] ^ authorization[scheme.size() + i]);
  return diff == 0;
}

bool ValidSessionName(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.') return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  return true;
}

fs::path InsideSessions(const fs::path& root, const std::string& name, const std::string& relative) {
  if (!ValidSessionName(name)) throw Refused(404, Cat("no session named \"", name, "\""));
  std::vector<std::string> parts = {name};
  std::stringstream rest(relative);
  for (std::string part; std::getline(rest, part, '/');) {
    if (!ValidSessionName(part)) throw Refused(404, Cat("no file \"", relative, "\" in session ", name));
    parts.push_back(part);
  }
  fs::path walk = root;
  for (const std::string& part : parts) {
    walk /= part;
    if (fs::is_symlink(fs::symlink_status(walk)))
      throw Refused(404, Cat(name, "/", relative, ": a symbolic link on the way; not served"));
  }
  return walk;
}

}  // namespace sherd::serve
