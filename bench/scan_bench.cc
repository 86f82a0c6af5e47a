// SPDX-License-Identifier: GPL-3.0-or-later
// Does on-device processing keep up with capture, and does it scale with the cores? A
// scan of the amphora on the virtual rig: per view, the processing time measured here
// (decode, triangulate, crop, denoise, serialise) against the time the real rig needs to
// capture a view, modelled from the rig configuration: the platter's move (trapezoidal
// speed profile), the settle time and the sequence's frames at the camera's frame rate.
// Processing of view k overlaps capture of view k+1, and the file's write and sync
// overlap the processing of the next, so the scan keeps up when processing <= capture.
// Processing is measured alone (the virtual rig renders nothing meanwhile: a real camera
// does not ray-trace) with the whole budget and with one core; the whole virtual scan,
// rendering included, shows that the budget is shared rather than oversubscribed.
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <unistd.h>

#include "common/base/memory.h"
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

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct Run {
  double process_s = 0, worst_s = 0, write_s = 0, wall_s = 0, capture_s = 0;  // medians over the views but wall
  long points = 0;
};

// An 8-view scan with a thread budget of `threads`; `overlap` false processes each view
// alone (the virtual rig's rendering, which a real camera does not do, takes no core from
// it), true is the scan as it runs.
Run ScanOnce(int threads, bool overlap) {
  const fs::path dir = fs::temp_directory_path() / Cat("sherd_scan_bench_", ::getpid());
  fs::remove_all(dir);
  ScanOptions o;
  o.rig.views = 8;
  o.rig.threads = threads;
  o.out = dir;
  o.overlap = overlap;
  const auto t0 = std::chrono::steady_clock::now();
  const json s = Scan(o).ToJson();
  Run run;
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / o.rig.views;
  const int frames = int(s["patterns"]["patterns"].size());
  const RigConfig& r = o.rig;
  run.capture_s = MoveSeconds(r.turntable, 360.0 / r.views) + r.turntable.settle_ms / 1e3 + frames / r.camera.fps;
  std::ifstream in(dir / "progress.jsonl");
  std::string line;
  std::vector<double> process, write;
  while (std::getline(in, line)) {
    const json j = json::parse(line);
    process.push_back(j["process_s"].get<double>());
    write.push_back(j["write_s"].get<double>());
    run.points += j["points"].get<long>();
  }
  fs::remove_all(dir);
  if (process.empty()) throw Error("no progress was logged");
  run.points /= long(process.size());
  run.worst_s = *std::max_element(process.begin(), process.end());
  // The first view allocates every buffer the later ones reuse: the worst, not the steady state.
  run.process_s = Median(std::vector<double>(process.begin() + (process.size() > 1), process.end()));
  run.write_s = Median(write);
  return run;
}

void Print(const char* label, int threads, const Run& r) {
  std::printf("%-8s %2d  %9.3f  %9.3f  %9.3f  %10.3f  %8ld  %6.2f\n", label, threads, r.process_s, r.worst_s, r.write_s,
              r.wall_s, r.points, r.worst_s / r.capture_s);
}

}  // namespace

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const int all = tbb::info::default_concurrency();
  std::printf("scan_bench: 8-view scans of builtin:amphora, default rig (1280x1024 camera), thread budget "
              "[processing] threads\n");
  std::printf("processing = decode, triangulate, crop, denoise, serialise (s/view: the median after the first\n"
              "view, and the worst); write = the writer stage's file + sync + journal, overlapped with the next\n"
              "view; scan = whole virtual scan, rendering included, wall s/view\n");
  std::printf("mode    thr  processing     worst      write    scan wall    points  worst/capture\n");
  // Processing alone, the better of two scans each: one view's 40 ms on a shared machine
  // is easily disturbed.
  auto best = [](int threads) {
    const Run a = ScanOnce(threads, false), b = ScanOnce(threads, false);
    return a.process_s <= b.process_s ? a : b;
  };
  const Run alone_all = best(all), alone_one = best(1);
  Print("alone", all, alone_all);
  Print("alone", 1, alone_one);
  const Run scan_all = ScanOnce(all, true), scan_one = ScanOnce(1, true);
  Print("scan", all, scan_all);
  Print("scan", 1, scan_one);
  std::printf("capture (modelled) %.3f s/view = move %.3f + settle %.3f + frames at the camera's rate\n",
              alone_all.capture_s, MoveSeconds(DefaultRigConfig().turntable, 45.0),
              DefaultRigConfig().turntable.settle_ms / 1e3);
  std::printf("processing on %d cores / on 1: %.2f (goal <= 0.6); whole scan on %d / on 1: %.2f (< 1: no "
              "oversubscription)\n",
              all, alone_all.process_s / alone_one.process_s, all, scan_all.wall_s / scan_one.wall_s);
  return 0;
}
