// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A directory as a POSIX ustar archive, the same bytes for the same files: entries in
// name order, owner 0, mode 0644 (0755 for folders), time 0. What `tar -xf` unpacks.

#include <filesystem>
#include <string>

namespace sherd::serve {

// The regular files and folders under `dir` (symbolic links are left out), named
// `prefix`/relative path. Throws InputError for a name too long for ustar (255 bytes).
std::string TarOf(const std::filesystem::path& dir, const std::string& prefix);

}  // namespace sherd::serve
