// SPDX-License-Identifier: GPL-3.0-or-later
// The virtual rig as a test bed: trace a view of the 1.1 M-triangle amphora at 1.3 MP,
// then render a 44-frame pattern sequence from it.
#include <cstdio>
#include <opencv2/core.hpp>

#include "common/base/memory.h"
#include "bench/bench_util.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/object_scene.h"
#include "common/sim/render.h"

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  using namespace sherd;
  ObjectScene scene;
  const double build = bench::BestSeconds(1, [&] { scene = MakeObjectScene("builtin:amphora"); });
  VirtualRigModel rig = VirtualRigModel::Default();
  std::printf("scene: %zu triangles, generated and BVH built in %.2f s\n", scene.scene.TriangleCount(), build);
  for (int ss : {1, 2}) {
    rig.sensor.supersampling = ss;
    ViewTrace tr;
    const double trace = bench::BestSeconds(2, [&] { tr = TraceView(scene.scene, rig, rig.camera_from_turntable); });
    const auto& p = rig.projector.intrinsics;
    std::vector<cv::Mat> emitted;
    for (int k = 0; k < 44; ++k) {
      cv::Mat m(p.height, p.width, CV_8U);
      for (int x = 0; x < p.width; ++x) m.col(x).setTo(((x >> (k % 11)) & 1) ? 255 : 0);
      emitted.push_back(PreparePattern(m, rig.projector));
    }
    const double frames = bench::BestSeconds(2, [&] {
      for (int k = 0; k < 44; ++k) RenderFrame(tr, emitted[k], rig, 0, k);
    });
    const cv::Mat irradiance = RenderIrradiance(tr, emitted[5], rig);
    const double light = bench::BestSeconds(2, [&] {
      for (int k = 0; k < 44; ++k) RenderIrradiance(tr, emitted[k], rig);
    });
    const double sensor = bench::BestSeconds(2, [&] {
      for (int k = 0; k < 44; ++k) ApplySensor(irradiance, rig.sensor, k);
    });
    std::printf("%dx%d camera, %d ray(s)/pixel: trace %.2f s, 44 frames %.2f s (%.1f ms/frame: light %.1f, sensor %.1f), "
                "view total %.2f s\n",
                rig.camera.width, rig.camera.height, ss * ss, trace, frames, 1000 * frames / 44, 1000 * light / 44,
                1000 * sensor / 44, trace + frames);
  }
  return 0;
}
