// SPDX-License-Identifier: GPL-3.0-or-later
// PLY loading speed on a 5 M-point binary cloud with normals: Sherd's reader against
// reading the file's bytes once (the floor), and against Open3D's reader (Debian's
// python3-open3d) on the same file, in one run.
#include <cstdio>
#include <filesystem>
#include <random>

#include "common/base/memory.h"
#include "bench/bench_util.h"
#include "common/base/file_util.h"
#include "common/io/ply.h"

int main(int argc, char** argv) {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  using namespace sherd;
  const std::size_t n = argc > 1 ? std::stoul(argv[1]) : 5'000'000;
  const auto path = std::filesystem::temp_directory_path() / "sherd_bench_5m.ply";
  PointCloud c;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-100, 100);
  for (std::size_t i = 0; i < n; ++i) {
    c.positions.emplace_back(u(rng), u(rng), u(rng));
    c.normals.push_back(Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized());
  }
  WritePly(path, c);
  const double mb = std::filesystem::file_size(path) / 1e6;
  // The floor: the faster of read(2) into memory and mapping the file and touching it.
  const double read_bytes = bench::BestSeconds(5, [&] { ReadFileBytes(path); });
  volatile char sink = 0;
  const double map_bytes = bench::BestSeconds(5, [&] {
    const MappedFile f(path);
    char x = 0;
    for (std::size_t i = 0; i < f.size(); i += 4096) x ^= f.data()[i];
    sink = x;
  });
  (void)sink;
  const double ours = bench::BestSeconds(5, [&] { ReadPly(path); });
  std::printf("file: %zu points, %.0f MB (binary little-endian float xyz + normals)\n", n, mb);
  std::printf("read(2) the file: %7.1f ms  (%.2f GB/s)\n", 1000 * read_bytes, mb / 1000 / read_bytes);
  std::printf("map + touch it  : %7.1f ms  (%.2f GB/s)\n", 1000 * map_bytes, mb / 1000 / map_bytes);
  // Mapping costs no copy; the parse's floor is writing the points into fresh memory,
  // which is what read(2) does with the bytes.
  std::printf("sherd ReadPly   : %7.1f ms  (%.2f GB/s)  = %.2fx the read(2) time\n", 1000 * ours, mb / 1000 / ours,
              ours / read_bytes);
  const std::string o3d = bench::Capture(
      "/usr/bin/python3 -c \"import open3d as o3d,time,sys\nb=1e9\nfor i in range(5):\n t=time.perf_counter(); "
      "o3d.io.read_point_cloud(sys.argv[1]); b=min(b,time.perf_counter()-t)\nprint(b)\" " + path.string() + " 2>/dev/null");
  if (!o3d.empty()) {
    const double t = std::stod(o3d);
    std::printf("open3d read     : %7.1f ms  -> sherd is %.1fx faster\n", 1000 * t, t / ours);
  } else {
    std::printf("open3d read     : not available (apt-get install python3-open3d)\n");
  }
  std::filesystem::remove(path);
  return 0;
}
