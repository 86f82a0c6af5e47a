// SPDX-License-Identifier: GPL-3.0-or-later
// Without libFuzzer (GCC builds): runs the fuzz target over every file of the given
// folders, so the corpus stays a regression test.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "common/base/file_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  long files = 0;
  for (int i = 1; i < argc; ++i)
    for (const auto& e : std::filesystem::recursive_directory_iterator(argv[i])) {
      if (!e.is_regular_file()) continue;
      const std::vector<char> b = sherd::ReadFileBytes(e.path());
      // Every prefix too: truncation is the commonest damage.
      for (std::size_t n = 0; n <= b.size(); n += 1 + b.size() / 64)
        LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(b.data()), n);
      ++files;
    }
  std::printf("replayed %ld files\n", files);
  return files > 0 ? 0 : 1;
}
