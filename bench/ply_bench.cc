// SPDX-License-Identifier: GPL-3.0-or-later
// PLY loading speed on a 5 M-point binary cloud with normals: Sherd's reader against
// reading the file's bytes once (the floor), and against Open3D's reader (Debian's
// python3-open3d) on the same file, in one run.
#include <cstdio>
#include <filesystem>
#include <random>

#include "bench/bench_util.h"
#include "common/file_util.h"
#include "common/ply.h"

int main(int argc, char** argv) {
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
  const double bytes = bench::BestSeconds(5, [&] { ReadFileBytes(path); });
  const double ours = bench::BestSeconds(5, [&] { ReadPly(path); });
  std::printf("file: %zu points, %.0f MB (binary little-endian float xyz + normals)\n", n, mb);
  std::printf("read bytes once : %7.1f ms  (%.2f GB/s)\n", 1000 * bytes, mb / 1000 / bytes);
  std::printf("sherd ReadPly   : %7.1f ms  (%.2f GB/s)  = %.2fx the byte read\n", 1000 * ours, mb / 1000 / ours, ours / bytes);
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
