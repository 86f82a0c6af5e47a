// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/serve/tar.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/base/error.h"
#include "common/base/file_util.h"

namespace sherd::serve {
namespace fs = std::filesystem;
namespace {

void Octal(char* field, std::size_t width, std::uint64_t value) {
  std::snprintf(field, width, "%0*llo", int(width - 1), static_cast<unsigned long long>(value));
}

// A 512-byte ustar header (POSIX.1-1988): a name over 100 bytes is split at a '/' into
// prefix (155) and name (100).
std::string Header(const std::string& path, std::uint64_t size, bool folder) {
  char h[512] = {};
  std::string name = path, prefix;
  if (name.size() > 100) {
    const std::size_t cut = path.rfind('/', std::min<std::size_t>(path.size() - 1, 155));
    SHERD_CHECK_INPUT(cut != std::string::npos && path.size() - cut - 1 <= 100 && cut <= 155, path,
                      ": too long a name for a tar archive");
    prefix = path.substr(0, cut);
    name = path.substr(cut + 1);
  }
  std::memcpy(h, name.data(), name.size());
  Octal(h + 100, 8, folder ? 0755 : 0644);
  Octal(h + 108, 8, 0);
  Octal(h + 116, 8, 0);
  Octal(h + 124, 12, folder ? 0 : size);
  Octal(h + 136, 12, 0);
  h[156] = folder ? '5' : '0';
  std::memcpy(h + 257, "ustar", 6);
  std::memcpy(h + 263, "00", 2);
  std::memcpy(h + 345, prefix.data(), prefix.size());
  std::memset(h + 148, ' ', 8);  // the checksum counts its own field as spaces
  unsigned sum = 0;
  for (unsigned char c : h) sum += c;
  std::snprintf(h + 148, 8, "%06o", sum);
  return std::string(h, 512);
}

}  // namespace

std::string TarOf(const fs::path& dir, const std::string& prefix) {
  std::vector<fs::path> entries;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it)
    if (!it->is_symlink() && (it->is_regular_file() || it->is_directory())) entries.push_back(it->path());
  std::sort(entries.begin(), entries.end());
  std::string out = Header(prefix + "/", 0, true);
  for (const fs::path& p : entries) {
    const std::string name = prefix + "/" + fs::relative(p, dir).generic_string();
    if (fs::is_directory(p)) {
      out += Header(name + "/", 0, true);
      continue;
    }
    const std::vector<char> bytes = ReadFileBytes(p);
    out += Header(name, bytes.size(), false);
    out.append(bytes.begin(), bytes.end());
    out.append((512 - bytes.size() % 512) % 512, '\0');
  }
  out.append(1024, '\0');  // two zero blocks end the archive
  return out;
}

}  // namespace sherd::serve
