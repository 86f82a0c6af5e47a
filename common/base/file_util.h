// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Files that appear under their final name only when complete (docs/formats.md): write to a
// temporary name in the same directory, fsync, rename, fsync the directory. A power cut
// leaves either the old file, or the new one, never half of one.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace sherd {

// A whole file mapped read-only: loading costs no copy. Files of the project appear
// only complete (renamed into place), so a mapping never sees one shrink under it.
class MappedFile {
 public:
  // Throws InputError naming the file if it can't be opened or mapped.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  const char* data() const { return data_ ? data_ : ""; }  // never null, even when empty
  std::size_t size() const { return size_; }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
};

// Reads a whole file. Throws InputError naming the file if it can't be opened or read.
std::vector<char> ReadFileBytes(const std::filesystem::path& path);

// Calls write(tmp_path) and then renames tmp_path over `path`. If `write` throws, the
// temporary file is removed and the exception propagates; `path` is untouched.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write);
// The same for bytes already in memory.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);

}  // namespace sherd
