// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/base/file_util.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "common/base/error.h"

namespace sherd {
namespace fs = std::filesystem;

std::vector<char> ReadFileBytes(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(Cat(path.string(), ": cannot open: ", std::strerror(errno)));
  std::vector<char> bytes;
  // The size comes from the file system, never from the file's own claims.
  const off_t size = ::lseek(fd, 0, SEEK_END);
  if (size < 0 || ::lseek(fd, 0, SEEK_SET) < 0) {
    ::close(fd);
    throw InputError(Cat(path.string(), ": not a regular file"));
  }
  bytes.resize(static_cast<std::size_t>(size));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      throw InputError(Cat(path.string(), ": read failed after ", done, " of ", bytes.size(),
                           " bytes: ", n == 0 ? "unexpected end of file" : std::strerror(err)));
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return bytes;
}

MappedFile::MappedFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(Cat(path.string(), ": cannot open: ", std::strerror(errno)));
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(Cat(path.string(), ": not a regular file"));
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      const int err = errno;
      ::close(fd);
      throw InputError(Cat(path.string(), ": cannot map: ", std::strerror(err)));
    }
    ::madvise(p, size_, MADV_SEQUENTIAL);
    data_ = static_cast<const char*>(p);
    mapped_ = true;
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (mapped_) ::munmap(const_cast<char*>(data_), size_);
}

namespace {

void SyncPath(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDWR) | O_CLOEXEC);
  if (fd < 0) return;  // best effort: some file systems refuse to open directories
  ::fsync(fd);
  ::close(fd);
}

fs::path TemporaryName(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  return path.parent_path() /
         Cat(".", path.filename().string(), ".tmp.", ::getpid(), ".", counter++);
}

}  // namespace

void WriteFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path& tmp)>& write) {
  const fs::path tmp = TemporaryName(path);
  try {
    write(tmp);
    SyncPath(tmp, false);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw Error(Cat(path.string(), ": cannot rename temporary file: ", ec.message()));
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
  SyncPath(path.parent_path().empty() ? fs::path(".") : path.parent_path(), true);
}

void WriteFileAtomically(const fs::path& path, std::string_view bytes) {
  WriteFileAtomically(path, [&](const fs::path& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw Error(Cat(tmp.string(), ": cannot create: ", std::strerror(errno)));
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    if (std::fclose(f) != 0 || !ok)
      throw Error(Cat(path.string(), ": write failed: ", std::strerror(errno)));
  });
}

}  // namespace sherd
