// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/scan.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <set>
#include <thread>

#include "common/calibration.h"
#include "common/error.h"
#include "common/file_util.h"
#include "common/ply.h"
#include "common/denoise_pipeline.h"
#include "device/pattern_capture.h"
#include "device/rig.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

void ScanOptions::Check() const {
  SHERD_CHECK_INPUT(!out.empty(), "--out is required");
  SHERD_CHECK_INPUT(std::isfinite(rig.start_deg), "--start-deg must be a number");
  rig.Check();
  processing.decode.Check();
  processing.triangulate.Check();
}

namespace {

std::string ViewName(int k) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%03d", k);
  return buf;
}

struct CapturedView {
  int index = 0;
  double angle_deg = 0;
  std::vector<cv::Mat> frames;
  Rigid3d camera_from_object = Rigid3d::Identity();  // virtual rig truth
  double capture_s = 0;
};

// A bounded queue: capture waits when processing falls behind by `capacity` views.
class ViewQueue {
 public:
  explicit ViewQueue(std::size_t capacity) : capacity_(capacity) {}
  void Push(CapturedView v) {
    std::unique_lock lock(m_);
    not_full_.wait(lock, [&] { return q_.size() < capacity_; });
    q_.push_back(std::move(v));
    not_empty_.notify_one();
  }
  void Close() {
    std::lock_guard lock(m_);
    closed_ = true;
    not_empty_.notify_all();
  }
  std::optional<CapturedView> Pop() {
    std::unique_lock lock(m_);
    not_empty_.wait(lock, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return std::nullopt;
    CapturedView v = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return v;
  }

 private:
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<CapturedView> q_;
  std::size_t capacity_;
  bool closed_ = false;
};

// The journal: one JSON line per finished view, flushed and synced. A torn last line
// (power cut mid-write) is ignored on reading.
std::map<int, json> ReadJournal(const fs::path& session) {
  std::map<int, json> done;
  std::ifstream in(session / "journal.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    try {
      json j = json::parse(line);
      if (j.contains("view") && fs::exists(session / j.value("file", std::string()))) done[j["view"].get<int>()] = j;
    } catch (const json::exception&) {
    }
  }
  return done;
}

void AppendLine(const fs::path& path, const json& entry) {
  const std::string line = entry.dump() + "\n";
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (!f) throw Error(Cat(path.string(), ": cannot append"));
  const bool ok = std::fwrite(line.data(), 1, line.size(), f) == line.size() && std::fflush(f) == 0;
  ::fsync(::fileno(f));
  std::fclose(f);
  if (!ok) throw Error(Cat(path.string(), ": write failed"));
}

void AppendJournal(const fs::path& session, const json& entry) { AppendLine(session / "journal.jsonl", entry); }

bool Transient(FaultKind k) {
  return k == FaultKind::kTimeout || k == FaultKind::kCorruptFrame || k == FaultKind::kDroppedFrame;
}

json RunScan(const ScanOptions& o, Rig& rig, json session, std::map<int, json> done) {
  const fs::path& out = o.out;
  const RigConfig& config = rig.config;
  Camera* camera = rig.camera.get();
  Projector* projector = rig.projector.get();
  Turntable* turntable = rig.turntable.get();
  const PatternSet set = PatternSet::FromManifest(session["patterns"], "session patterns");
  const int bits = rig.bits;
  const Triangulator tri(rig.calibration);
  const Rigid3d turntable_from_camera = rig.calibration.cameras[0].camera_from_turntable.inverse();
  const auto home_timeout = config.turntable.HomeTimeout();
  const int n = session["plan"]["views"].get<int>();
  const double start = session["plan"]["start_deg"].get<double>(), step = 360.0 / n;

  std::mutex session_mutex;  // the processing thread writes it after each view
  auto write_session = [&](const std::string& status, const std::string& message) {
    std::lock_guard lock(session_mutex);
    json views = json::array(), truth = json::array();
    for (const auto& [k, entry] : done) {
      views.push_back({{"index", k},
                       {"angle_deg", entry["angle_deg"]},
                       {"camera", camera->Id()},
                       {"file", entry["file"]},
                       {"points", entry["points"]},
                       {"status", "decoded"}});
      truth.push_back({{"index", k}, {"camera_from_object", entry["camera_from_object"]}});
    }
    session["views"] = views;
    if (rig.world) session["ground_truth"]["views"] = truth;
    session["status"] = status;
    if (message.empty())
      session.erase("message");
    else
      session["message"] = message;
    WriteFileAtomically(out / "session.json", session.dump(2) + "\n");
  };

  std::set<int> initially_done;  // the capture loop's own copy: `done` belongs to the processing thread
  for (const auto& [k, unused] : done) initially_done.insert(k);
  ViewQueue queue(1);
  std::mutex fault_mutex;
  std::optional<DeviceFault> fault;
  const auto t0 = std::chrono::steady_clock::now();
  int processed_now = 0;

  // A failure while processing (a full disk, say) must not escape the thread: it is kept,
  // the queue is drained so capture never blocks on it, and capture stops at the next view.
  std::atomic<bool> processing_failed{false};
  std::exception_ptr processing_error;
  std::thread processing([&] {
    while (auto v = queue.Pop()) {
      if (processing_failed) continue;
      try {
        const auto t_start = std::chrono::steady_clock::now();
        ViewResult r;
        ProcessView(set, v->frames, bits, tri, o.processing, &r);
        PointCloud cloud = std::move(r.map.cloud);
        if (config.crop_above_platter_mm >= 0) {
          std::vector<std::uint8_t> keep(cloud.size());
          for (std::size_t i = 0; i < cloud.size(); ++i)
            keep[i] = (turntable_from_camera * cloud.positions[i].cast<double>()).z() > config.crop_above_platter_mm;
          cloud = Select(cloud, keep);
        }
        if (!config.denoise.empty()) cloud = Select(cloud, DenoiseKeep(cloud, config.denoise));
        const std::string file = "views/" + ViewName(v->index) + ".ply";
        WriteViewCloud(out / file, cloud);
        const double process_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        const json entry = {{"view", v->index},
                            {"file", file},
                            {"points", cloud.size()},
                            {"angle_deg", v->angle_deg},
                            {"camera_from_object", TransformToJson(v->camera_from_object)}};
        AppendJournal(out, entry);
        done[v->index] = entry;
        write_session("scanning", "");
        ++processed_now;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double eta = elapsed / processed_now * (n - int(done.size()));
        // The machine-readable progress log; times are wall-clock, so it is not part of the session proper.
        AppendLine(out / "progress.jsonl", json{{"view", v->index},
                                                {"views_done", done.size()},
                                                {"views", n},
                                                {"points", cloud.size()},
                                                {"capture_s", v->capture_s},
                                                {"process_s", process_s},
                                                {"elapsed_s", elapsed},
                                                {"eta_s", eta}});
        if (o.progress) o.progress({int(done.size()), n, long(cloud.size()), eta});
      } catch (...) {
        processing_error = std::current_exception();
        processing_failed = true;
      }
    }
  });

  PatternCaptureOptions pattern_capture;
  pattern_capture.timing = config.Timing();
  try {
    turntable->Home(home_timeout);
    projector->Upload(RenderPatterns(set));
    camera->Configure(config.camera);
    // What the camera could not do as configured (a missing exposure control, a rate it
    // rounded) stays with the session, where whoever looks at the scan will see it.
    const std::vector<std::string> warnings = camera->Warnings();
    {
      std::lock_guard lock(session_mutex);
      session["rig"]["camera_warnings"] = warnings;
    }
    for (const std::string& w : warnings) std::fprintf(stderr, "sherd-scan: %s: %s\n", camera->Id().c_str(), w.c_str());
    camera->Start();
    for (int k = 0; k < n; ++k) {
      if (initially_done.count(k)) continue;
      if (o.stop && o.stop->load()) throw DeviceFault("scan", FaultKind::kIo, Cat("interrupted before view ", k));
      if (processing_failed) break;
      const double angle = start + k * step;
      CapturedView v;
      v.index = k;
      const auto t_capture = std::chrono::steady_clock::now();
      for (int attempt = 0;; ++attempt) {
        try {
          turntable->MoveTo(angle * std::numbers::pi / 180);
          v.frames.clear();
          for (CameraFrame& f : CapturePatterns(*camera, *projector, int(set.frames.size()), pattern_capture))
            v.frames.push_back(std::move(f.image));
          break;
        } catch (const DeviceFault& e) {
          projector->Stop();
          const bool stall = e.kind() == FaultKind::kStall;
          if (attempt >= config.retries || !(Transient(e.kind()) || stall)) throw;
          std::fprintf(stderr, "sherd-scan: view %d: %s; retrying (%d of %d)\n", k, e.what(), attempt + 1,
                       config.retries);
          if (stall) turntable->Home(home_timeout);  // position is lost after a stall
        }
      }
      v.capture_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_capture).count();
      v.angle_deg = turntable->Status().angle_rad * 180 / std::numbers::pi;
      if (rig.world) v.camera_from_object = rig.world->CameraFromObject();
      queue.Push(std::move(v));
    }
  } catch (const DeviceFault& e) {
    std::lock_guard lock(fault_mutex);
    fault.emplace(e);
  }
  queue.Close();
  processing.join();
  if (processing_error) {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(processing_error);
    } catch (const std::exception& e) {
      what = e.what();
    }
    const std::string msg = Cat("processing failed: ", what, ". Views finished: ", done.size(), " of ", n,
                                ", all kept. Resume with: sherd-scan scan --resume ", out.string());
    write_session("stopped", msg);
    throw Error(msg);
  }
  if (fault) {
    const std::string msg = Cat(fault->what(), ". Views finished: ", done.size(), " of ", n,
                                ", all kept. Resume with: sherd-scan scan --resume ", out.string());
    write_session("stopped", msg);
    throw DeviceFault(fault->device(), fault->kind(),
                      Cat(
                          "scan stopped at view ",
                          [&] {
                            for (int k = 0; k < n; ++k)
                              if (!done.count(k)) return k;
                            return n;
                          }(),
                          ": ", msg));
  }
  write_session("complete", "");
  return session;
}

}  // namespace

json Scan(const ScanOptions& o) {
  o.Check();
  CreateSessionDir(o.out, "choose a new --out or use --resume");
  auto rig = OpenRig(o.rig, o.object);
  const ProjectorInfo info = rig->projector->Info();
  PatternOptions po = o.rig.patterns;
  po.width = info.width;
  po.height = info.height;
  json ground_truth;
  json rig_block = WriteRigFiles(*rig, o.out, &ground_truth);
  json denoise = json::array();
  for (const auto& step : o.rig.denoise) denoise.push_back(DenoiseStepToJson(step));
  const int n = o.rig.views;
  json session = {{"format", "sherd-session/1"},
                  {"rig", rig_block},
                  {"plan", {{"views", n}, {"start_deg", o.rig.start_deg}, {"step_deg", 360.0 / n}}},
                  {"processing", {{"crop_above_platter_mm", o.rig.crop_above_platter_mm}, {"denoise", denoise}}},
                  {"patterns", MakePatternSet(po).Manifest()},
                  {"views", json::array()},
                  {"status", "scanning"}};
  if (!ground_truth.is_null()) session["ground_truth"] = ground_truth;
  WriteFileAtomically(o.out / "session.json", session.dump(2) + "\n");
  return RunScan(o, *rig, session, {});
}

json ResumeScan(const fs::path& dir, const ScanOptions& overrides) {
  const auto bytes = ReadFileBytes(dir / "session.json");
  json session;
  try {
    session = json::parse(bytes.begin(), bytes.end());
  } catch (const json::parse_error& e) {
    throw InputError(Cat((dir / "session.json").string(), ": not valid JSON: ", e.what()));
  }
  SHERD_CHECK_INPUT(session.value("format", "") == "sherd-session/1" && session.contains("plan") &&
                        session.contains("rig"),
                    (dir / "session.json").string(), ": not a scan session");
  auto rig = OpenRecordedRig(session["rig"], dir);
  ScanOptions o = overrides;
  o.out = dir;
  o.rig = rig->config;
  return RunScan(o, *rig, session, ReadJournal(dir));
}

}  // namespace sherd
