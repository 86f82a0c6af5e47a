// SPDX-License-Identifier: GPL-3.0-or-later
// Does on-device processing keep up with capture? A scan of the amphora on the virtual
// rig: per view, the processing time measured here (decode, triangulate, crop, denoise,
// write) against the time the real rig needs to capture a view, modelled from the rig
// configuration: the platter's move (trapezoidal speed profile), the settle time and the
// sequence's frames at the camera's frame rate. Processing of view k overlaps capture of
// view k+1, so it keeps up when processing <= capture. Rendering the virtual frames is
// not part of either (a real camera does not ray-trace).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <unistd.h>

#include "common/base/error.h"
#include "device/scan.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sherd;

namespace {

// Seconds to turn the platter by `deg` from rest to rest.
double MoveSeconds(const TurntableSettings& t, double deg) {
  const double v = t.speed_deg_s, a = t.accel_deg_s2;
  return deg >= v * v / a ? deg / v + v / a : 2 * std::sqrt(deg / a);
}

void RunOne(const char* label, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const fs::path dir = fs::temp_directory_path() / Cat("sherd_scan_bench_", ::getpid());
  fs::remove_all(dir);
  ScanOptions o;
  o.rig.views = 8;
  o.out = dir;
  const json s = Scan(o).ToJson();
  const int frames = int(s["patterns"]["patterns"].size());
  const RigConfig& r = o.rig;
  const double capture = MoveSeconds(r.turntable, 360.0 / r.views) + r.turntable.settle_ms / 1e3 + frames / r.camera.fps;
  std::ifstream in(dir / "progress.jsonl");
  std::string line;
  double sum = 0, worst = 0;
  int n = 0;
  long points = 0;
  while (std::getline(in, line)) {
    const json j = json::parse(line);
    const double p = j["process_s"].get<double>();
    sum += p;
    worst = std::max(worst, p);
    points += j["points"].get<long>();
    ++n;
  }
  fs::remove_all(dir);
  if (n == 0) throw Error("no progress was logged");
  std::printf("%-22s processing %.3f s/view (worst %.3f), %ld points/view; capture (modelled) %.3f s/view "
              "= move %.3f + settle %.3f + %d frames at %.0f fps; processing / capture = %.2f\n",
              label, sum / n, worst, points / n, capture, MoveSeconds(r.turntable, 360.0 / r.views),
              r.turntable.settle_ms / 1e3, frames, r.camera.fps, worst / capture);
}

}  // namespace

int main() {
  std::printf("scan_bench: 8-view scans of builtin:amphora, default rig (1280x1024 camera)\n");
  RunOne("all cores", tbb::info::default_concurrency());
  RunOne("1 core", 1);
  return 0;
}
