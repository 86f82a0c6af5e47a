// SPDX-License-Identifier: GPL-3.0-or-later
// The rig's calibration: the whole solve from captures (the virtual rig's capture itself is
// not timed), and its projector step, Moreno and Taubin's local homography about each board
// corner, against the direct reading of the decoded projector coordinates at the corner.
// Both against the truth the as-built virtual rig hides.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>

#include "common/base/memory.h"
#include "bench/bench_util.h"
#include "common/calib/projector.h"
#include "common/calib/rig_calibration.h"
#include "common/io/image_io.h"
#include "common/sim/board_poses.h"
#include "device/calibrate.h"
#include "drivers/sim/sim_rig.h"

namespace {

namespace fs = std::filesystem;
using namespace sherd;

// The decoded coordinates read at the corner itself (bilinear, all four neighbours decoded).
BoardDetection DirectCorners(const BoardDetection& cam, const cv::Mat& u, const cv::Mat& v) {
  BoardDetection out;
  for (std::size_t i = 0; i < cam.ids.size(); ++i) {
    const cv::Point2f p = cam.pixels[i];
    const int x = int(std::floor(p.x)), y = int(std::floor(p.y));
    if (x < 0 || y < 0 || x + 1 >= u.cols || y + 1 >= u.rows) continue;
    const float fx = p.x - float(x), fy = p.y - float(y);
    float su = 0, sv = 0;
    bool ok = true;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const float w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
        const float a = u.at<float>(y + dy, x + dx), b = v.at<float>(y + dy, x + dx);
        ok = ok && std::isfinite(a) && std::isfinite(b);
        su += w * a;
        sv += w * b;
      }
    if (!ok) continue;
    out.ids.push_back(cam.ids[i]);
    out.pixels.emplace_back(su, sv);
  }
  return out;
}

struct Errors {
  double rms = 0;
  long corners = 0;
};

// Against the true projector pixel of each corner.
void Score(const BoardDetection& d, const BoardSpec& b, const Rigid3d& proj_from_board, const PinholeCamera& proj,
           double* sq, long* n, std::vector<double>* all) {
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    Eigen::Vector2d truth;
    if (!proj.Project(proj_from_board * b.Corner(d.ids[i]), &truth)) continue;
    const Eigen::Vector2d e = Eigen::Vector2d(d.pixels[i].x, d.pixels[i].y) - truth;
    *sq += e.squaredNorm();
    all->push_back(e.norm());
    if (getenv("SHERD_BENCH_VERBOSE") && e.norm() > 0.5)
      std::printf("    corner %d at (%.1f, %.1f): off by (%.2f, %.2f)\n", d.ids[i], truth.x(), truth.y(), e.x(), e.y());
    ++*n;
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  const fs::path dir = fs::temp_directory_path() / "sherd_calibrate_bench";
  CalibrateOptions o;
  o.rig.sim["as_built_seed"] = 3;
  o.out = dir;
  if (!getenv("SHERD_BENCH_KEEP") || !fs::exists(dir / "captures")) {
    fs::remove_all(dir);
    std::printf("capturing the board on the as-built virtual rig (seed 3; not timed) ...\n");
    (void)CalibrateRig(o);
  }
  const fs::path captures = dir / "captures";
  const double whole = bench::BestSeconds(3, [&] { (void)SolveRigCalibration(captures); });

  // The projector step alone, on every held pose.
  const sim::WorldConfig world = sim::WorldConfig::FromJson(o.rig.BackendParams());
  const auto poses = HeldBoardPoses(world.rig, o.board, {.count = o.held_poses, .min_visible = 0.6, .in_projector = true});
  const Rigid3d proj_from_camera = world.rig.camera_from_projector.inverse();
  std::vector<BoardDetection> cams;
  std::vector<cv::Mat> us, vs;
  for (int i = 0; i < o.held_poses; ++i) {
    const fs::path p = captures / (i < 10 ? "held_00" : "held_0") += std::to_string(i);
    cams.push_back(DetectBoard(o.board, ReadImage(p / "board.png")));
    us.push_back(ReadImage(p / "u.tiff"));
    vs.push_back(ReadImage(p / "v.tiff"));
  }
  std::vector<BoardDetection> local(cams.size()), direct(cams.size());
  const double t_local = bench::BestSeconds(3, [&] {
    for (std::size_t i = 0; i < cams.size(); ++i) local[i] = ProjectorCorners(o.board, cams[i], us[i], vs[i]);
  });
  const double t_direct = bench::BestSeconds(3, [&] {
    for (std::size_t i = 0; i < cams.size(); ++i) direct[i] = DirectCorners(cams[i], us[i], vs[i]);
  });
  double sq_l = 0, sq_d = 0;
  long n_l = 0, n_d = 0;
  std::vector<double> all_l, all_d;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const Rigid3d pfb = proj_from_camera * poses[i];
    Score(local[i], o.board, pfb, world.rig.projector.intrinsics, &sq_l, &n_l, &all_l);
    Score(direct[i], o.board, pfb, world.rig.projector.intrinsics, &sq_d, &n_d, &all_d);
  }
  std::printf("\nwhole calibration from its captures (camera, projector, turntable): %.2f s\n", whole);
  std::printf("\nprojector corners over %zu held poses   time (ms)   corners   RMS to the truth (projector px)\n",
              cams.size());
  std::printf("  local homography (Moreno-Taubin)     %9.1f   %7ld   %.4f (median %.4f)\n", 1e3 * t_local, n_l,
              std::sqrt(sq_l / n_l), Median(all_l));
  std::printf("  direct decode at the corner          %9.1f   %7ld   %.4f (median %.4f)\n", 1e3 * t_direct, n_d,
              std::sqrt(sq_d / n_d), Median(all_d));
  std::printf("  the direct reading's error / the homography's: %.2fx the RMS, %.2fx the median, on %.0f %% of the "
              "corners\n",
              std::sqrt(sq_d / n_d) / std::sqrt(sq_l / n_l), Median(all_d) / Median(all_l), 100.0 * n_d / n_l);
  if (!getenv("SHERD_BENCH_KEEP")) fs::remove_all(dir);
  return 0;
}
