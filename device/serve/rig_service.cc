// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/serve/rig_service.h"

#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "common/base/file_util.h"
#include "common/io/session_file.h"
#include "device/calibrate.h"
#include "device/pattern_capture.h"
#include "device/scan.h"
#include "device/serve/access.h"

namespace sherd::serve {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The projector's white, and vertical fringes of 32 px: the focus aid wants edges on the object.
std::vector<cv::Mat> PreviewPatterns(const ProjectorInfo& p) {
  cv::Mat white(p.height, p.width, CV_8U, cv::Scalar(255)), fringe(p.height, p.width, CV_8U);
  for (int x = 0; x < p.width; ++x)
    fringe.col(x).setTo(cv::Scalar(127.5 + 127.5 * std::cos(2 * std::numbers::pi * x / 32.0)));
  return {white, fringe};
}

PreviewFrame Encode(const cv::Mat& grey, int bits, double exposure_us) {
  PreviewFrame f;
  f.stats = AnalysePreview(grey, bits, exposure_us);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", MarkPreview(grey, bits), jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
  f.jpeg.assign(jpeg.begin(), jpeg.end());
  return f;
}

}  // namespace

RigService::RigService(RigConfig rig, fs::path sessions) : rig_(std::move(rig)), sessions_(std::move(sessions)) {
  rig_.Check();
  fs::create_directories(sessions_);
  scan_ = {{"state", "idle"}};
}

RigService::~RigService() {
  stop_ = true;
  if (scan_thread_.joinable()) scan_thread_.join();
}

json RigService::Status() const {
  std::lock_guard lock(mu_);
  json platter = nullptr;  // known while the page holds the devices
  if (preview_rig_) platter = preview_rig_->turntable->Status().angle_rad * 180 / std::numbers::pi;
  return {{"rig", rig_.name},   {"virtual", rig_.IsVirtual()},          {"scanning", scanning_}, {"scan", scan_},
          {"views", rig_.views}, {"exposure_us", rig_.camera.exposure_us}, {"platter_deg", platter}};
}

void RigService::RefuseWhileScanning(const char* what) const {
  if (scanning_) throw Refused(409, Cat("a scan is running (", scan_.value("name", ""), "): ", what, " waits until it ends"));
}

Rig& RigService::PreviewRig() {
  if (!preview_rig_) {
    preview_rig_ = OpenRig(rig_);
    preview_rig_->turntable->Home(rig_.turntable.HomeTimeout());
    preview_rig_->projector->Upload(PreviewPatterns(preview_rig_->projector->Info()));
  }
  return *preview_rig_;
}

PreviewFrame RigService::Preview(const std::string& pattern, std::optional<double> exposure_us) {
  if (pattern != "white" && pattern != "fringe") throw Refused(400, Cat("pattern is white or fringe, not ", pattern));
  std::lock_guard lock(mu_);
  const double exposure = exposure_us.value_or(rig_.camera.exposure_us);
  SHERD_CHECK_INPUT(exposure > 0 && exposure <= 1e6, "exposure_us must be in (0, 1e6]");
  const bool fresh = std::chrono::steady_clock::now() - preview_at_ < min_interval && exposure == preview_exposure_us_;
  if (scanning_ || fresh) {
    PreviewFrame f = pattern == "white" ? white_ : fringe_;
    if (f.jpeg.empty()) throw Refused(409, "no preview yet: a scan holds the camera");
    f.live = !scanning_;
    return f;
  }
  Rig& rig = PreviewRig();
  CameraConfig camera = rig_.camera;
  camera.exposure_us = exposure;
  rig.camera->Configure(camera);
  rig.camera->Start();
  PatternCaptureOptions o;
  o.timing = rig_.Timing();
  o.timing.exposure_us = exposure;
  std::vector<CameraFrame> frames;
  try {
    frames = CapturePatterns(*rig.camera, *rig.projector, 2, o);
  } catch (...) {
    rig.camera->Stop();
    throw;
  }
  rig.camera->Stop();
  rig.projector->Stop();
  white_ = Encode(frames[0].image, rig.bits, exposure);
  fringe_ = Encode(frames[1].image, rig.bits, exposure);
  preview_at_ = std::chrono::steady_clock::now();
  preview_exposure_us_ = exposure;
  return pattern == "white" ? white_ : fringe_;
}

json RigService::Jog(double degrees) {
  SHERD_CHECK_INPUT(std::isfinite(degrees) && std::abs(degrees) <= 360, "degrees must be within +-360");
  std::lock_guard lock(mu_);
  RefuseWhileScanning("the platter");
  Turntable& t = *PreviewRig().turntable;
  t.MoveTo(std::fmod(t.Status().angle_rad + degrees * std::numbers::pi / 180 + 4 * std::numbers::pi,
                     2 * std::numbers::pi));
  const TurntableStatus s = t.Status();
  preview_at_ = {};  // the object has turned: the next preview is new
  return {{"angle_deg", s.angle_rad * 180 / std::numbers::pi}, {"homed", s.homed}, {"steps", s.steps}};
}

void RigService::Launch(const std::string& name, const char* kind, std::function<void()> run) {
  // Called with mu_ held: the devices go to the scan, which opens them itself.
  preview_rig_.reset();
  if (scan_thread_.joinable()) scan_thread_.join();  // the last scan's thread, finished
  stop_ = false;
  scanning_ = true;
  scan_ = {{"name", name}, {"kind", kind}, {"state", "scanning"}, {"view", 0}, {"views", 0}, {"points", 0}, {"eta_s", 0}};
  scan_thread_ = std::thread([this, run = std::move(run)] {
    std::string state = "complete", message;
    try {
      run();
      if (stop_) state = "stopped";
    } catch (const std::exception& e) {
      state = stop_ ? "stopped" : "failed";
      message = e.what();
    }
    std::lock_guard lock(mu_);
    scanning_ = false;
    scan_["state"] = state;
    scan_["message"] = message;
  });
}

std::function<void(const ScanProgress&)> RigService::ScanProgressSink() {
  return [this](const ScanProgress& p) {
    std::lock_guard progress_lock(mu_);
    scan_.update({{"view", p.view}, {"views", p.views}, {"points", p.points}, {"eta_s", p.eta_s}});
  };
}

void RigService::StartScan(const ScanRequest& r) {
  std::lock_guard lock(mu_);
  RefuseWhileScanning("another scan");
  const fs::path out = InsideSessions(sessions_, r.name);
  if (fs::exists(out)) throw Refused(409, Cat("session ", r.name, " exists; resume it or choose another name"));
  SHERD_CHECK_INPUT(r.views >= 0 && r.views <= 720, "views must be 0 (the rig's plan) to 720");
  ScanOptions o;
  o.rig = rig_;
  if (r.views > 0) o.rig.views = r.views;
  o.object = r.object;
  o.out = out;
  o.Check();
  Launch(r.name, "scan", [this, o]() mutable {
    o.stop = &stop_;
    o.progress = ScanProgressSink();
    Scan(o);
  });
}

void RigService::ResumeScan(const std::string& name) {
  std::lock_guard lock(mu_);
  RefuseWhileScanning("resuming");
  const fs::path dir = InsideSessions(sessions_, name);
  if (!fs::exists(dir / "session.json")) throw Refused(404, Cat("no session named ", name));
  Launch(name, "scan", [this, dir] {
    ScanOptions o;
    o.stop = &stop_;
    o.progress = ScanProgressSink();
    sherd::ResumeScan(dir, o);
  });
}

void RigService::StartCalibration(const CalibrationRequest& r) {
  std::lock_guard lock(mu_);
  RefuseWhileScanning("a calibration");
  CalibrateOptions o;
  o.rig = rig_;
  o.out = InsideSessions(sessions_, r.name);
  if (fs::exists(o.out)) throw Refused(409, Cat(r.name, " exists; choose another name"));
  o.held_poses = r.held_poses;
  o.platter_views = r.platter_views;
  o.camera = r.camera;
  o.projector = r.projector && r.camera;
  o.turntable = r.turntable;
  o.Check();
  Launch(r.name, "calibration", [this, o]() mutable {
    o.progress = [this](const std::string& step, int done, int total) {
      std::lock_guard progress_lock(mu_);
      scan_.update({{"step", step}, {"view", done}, {"views", total}});
    };
    o.tell = [this](const std::string& what) {
      std::lock_guard tell_lock(mu_);
      scan_["instruction"] = what;
    };
    const RigCalibration result = CalibrateRig(o);
    std::lock_guard done_lock(mu_);
    scan_["warnings"] = result.warnings;
    scan_["camera_rms_px"] = result.report.contains("camera") ? result.report["camera"].value("rms_px", 0.0) : 0.0;
  });
}

void RigService::StopScan() {
  std::lock_guard lock(mu_);
  if (!scanning_) throw Refused(409, "no scan is running");
  stop_ = true;
}

json RigService::Sessions() const {
  json list = json::array();
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(sessions_))
    if (e.is_directory() && !e.is_symlink() && ValidSessionName(e.path().filename().string())) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const fs::path& d : dirs) {
    json s = {{"name", d.filename().string()}, {"kind", "session"}};
    if (!fs::exists(d / "session.json") && fs::exists(d / "calibration_report.json")) {
      s.update({{"kind", "calibration"}, {"status", fs::exists(d / "calibration.json") ? "complete" : "failed"}});
      list.push_back(s);
      continue;
    }
    try {
      const SessionFile f = ReadSessionFile(d / "session.json");
      s["status"] = f.status;
      s["views"] = f.views.size();
    } catch (const std::exception& e) {
      s["status"] = "unreadable";
      s["error"] = e.what();
    }
    list.push_back(s);
  }
  return list;
}

json RigService::Files(const std::string& name) const {
  const fs::path dir = InsideSessions(sessions_, name);
  if (!fs::is_directory(dir)) throw Refused(404, Cat("no session named ", name));
  std::vector<std::pair<std::string, std::uintmax_t>> files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it)
    if (!it->is_symlink() && it->is_regular_file())
      files.emplace_back(fs::relative(it->path(), dir).generic_string(), it->file_size());
  std::sort(files.begin(), files.end());
  json list = json::array();
  for (const auto& [path, size] : files) list.push_back({{"path", path}, {"bytes", size}});
  return list;
}

}  // namespace sherd::serve
