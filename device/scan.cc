// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/scan.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <atomic>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <set>
#include <thread>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/filters/denoise_pipeline.h"
#include "common/io/ply.h"
#include "common/io/session_file.h"
#include "common/sl/calibration.h"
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

// The session as the processing thread leaves it after each view: views finished, in the
// journal and on disk, written to session.json whole each time.
class SessionWriter {
 public:
  SessionWriter(fs::path out, SessionFile session, std::map<int, json> done, std::string camera, bool truth)
      : out_(std::move(out)), session_(std::move(session)), done_(std::move(done)), camera_(std::move(camera)),
        truth_(truth) {}

  // A view finished: into the journal first, so a crash after it cannot lose it.
  void Finished(const json& entry) {
    AppendJournal(out_, entry);
    std::lock_guard lock(mutex_);
    done_[entry["view"].get<int>()] = entry;
    WriteLocked("scanning", "");
  }
  void Write(const std::string& status, const std::string& message) {
    std::lock_guard lock(mutex_);
    WriteLocked(status, message);
  }
  void SetCameraWarnings(const std::vector<std::string>& warnings) {
    std::lock_guard lock(mutex_);
    session_.rig["camera_warnings"] = warnings;
  }
  int DoneCount() const {
    std::lock_guard lock(mutex_);
    return int(done_.size());
  }
  int FirstMissing(int n) const {
    std::lock_guard lock(mutex_);
    for (int k = 0; k < n; ++k)
      if (!done_.count(k)) return k;
    return n;
  }
  SessionFile session() const {
    std::lock_guard lock(mutex_);
    return session_;
  }

 private:
  void WriteLocked(const std::string& status, const std::string& message) {
    session_.views.clear();
    std::vector<SessionFileTruthView> truth;
    for (const auto& [k, entry] : done_) {
      SessionFileView v;
      v.index = k;
      v.angle_deg = entry["angle_deg"].get<double>();
      v.camera = camera_;
      v.file = entry["file"].get<std::string>();
      v.points = entry["points"].get<long>();
      v.status = "decoded";
      session_.views.push_back(v);
      truth.push_back({k, TransformFromJson(entry["camera_from_object"], "journal"), json::object()});
    }
    if (truth_) {
      if (!session_.ground_truth) session_.ground_truth.emplace();
      session_.ground_truth->views = truth;
    }
    session_.status = status;
    session_.message = message;
    WriteSessionFile(out_ / "session.json", session_);
  }

  const fs::path out_;
  mutable std::mutex mutex_;
  SessionFile session_;
  std::map<int, json> done_;
  const std::string camera_;
  const bool truth_;
};

// One scan's run: the capture loop on the calling thread, processing on its own, the
// session writer between them.
class ScanRun {
 public:
  ScanRun(const ScanOptions& o, Rig& rig, const SessionFile& session, std::map<int, json> done)
      : o_(o),
        rig_(rig),
        config_(rig.config),
        set_(PatternSet::FromManifest(session.patterns, "session patterns")),
        tri_(rig.calibration),
        turntable_from_camera_(rig.calibration.cameras[0].camera_from_turntable.inverse()),
        n_(session.plan ? session.plan->views : 0),
        start_deg_(session.plan ? session.plan->start_deg : 0),
        initially_done_(Keys(done)),
        writer_(o.out, session, std::move(done), rig.camera->Id(), rig.world != nullptr) {
    SHERD_CHECK_INPUT(session.plan, (o.out / "session.json").string(), ": no plan (a capture, not a scan)");
  }

  SessionFile Run() {
    t0_ = std::chrono::steady_clock::now();
    std::optional<DeviceFault> fault;
    std::thread processing([&] { ProcessingLoop(); });
    try {
      CaptureAll();
    } catch (const DeviceFault& e) {
      fault.emplace(e);
    }
    queue_.Close();
    processing.join();
    if (processing_error_) StopForProcessingError();
    if (fault) StopForFault(*fault);
    writer_.Write("complete", "");
    return writer_.session();
  }

 private:
  static std::set<int> Keys(const std::map<int, json>& done) {
    std::set<int> keys;
    for (const auto& [k, unused] : done) keys.insert(k);
    return keys;
  }

  std::string ResumeHint() const {
    return Cat(". Views finished: ", writer_.DoneCount(), " of ", n_,
               ", all kept. Resume with: sherd-scan scan --resume ", o_.out.string());
  }

  // A failure while processing (a full disk, say) must not escape the thread: it is kept,
  // the queue is drained so capture never blocks on it, and capture stops at the next view.
  void ProcessingLoop() {
    while (auto v = queue_.Pop()) {
      if (processing_failed_) continue;
      try {
        Process(*v);
      } catch (...) {
        processing_error_ = std::current_exception();
        processing_failed_ = true;
      }
    }
  }

  void Process(const CapturedView& v) {
    const auto t_start = std::chrono::steady_clock::now();
    ViewResult r;
    ProcessView(set_, v.frames, rig_.bits, tri_, o_.processing, &r);
    PointCloud cloud = std::move(r.map.cloud);
    if (config_.crop_above_platter_mm >= 0) {
      std::vector<std::uint8_t> keep(cloud.size());
      for (std::size_t i = 0; i < cloud.size(); ++i)
        keep[i] = (turntable_from_camera_ * cloud.positions[i].cast<double>()).z() > config_.crop_above_platter_mm;
      cloud = Select(cloud, keep);
    }
    if (!config_.denoise.empty()) cloud = Select(cloud, DenoiseKeep(cloud, config_.denoise));
    const std::string file = "views/" + ViewName(v.index) + ".ply";
    WriteViewCloud(o_.out / file, cloud);
    const double process_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    writer_.Finished({{"view", v.index},
                      {"file", file},
                      {"points", cloud.size()},
                      {"angle_deg", v.angle_deg},
                      {"camera_from_object", TransformToJson(v.camera_from_object)}});
    ++processed_now_;
    const int done = writer_.DoneCount();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double eta = elapsed / processed_now_ * (n_ - done);
    // The machine-readable progress log; times are wall-clock, so it is not part of the session proper.
    AppendLine(o_.out / "progress.jsonl", json{{"view", v.index},
                                               {"views_done", done},
                                               {"views", n_},
                                               {"points", cloud.size()},
                                               {"capture_s", v.capture_s},
                                               {"process_s", process_s},
                                               {"elapsed_s", elapsed},
                                               {"eta_s", eta}});
    if (o_.progress) o_.progress({done, n_, long(cloud.size()), eta});
  }

  void CaptureAll() {
    Camera& camera = *rig_.camera;
    rig_.turntable->Home(config_.turntable.HomeTimeout());
    rig_.projector->Upload(RenderPatterns(set_));
    camera.Configure(config_.camera);
    // What the camera could not do as configured (a missing exposure control, a rate it
    // rounded) stays with the session, where whoever looks at the scan will see it.
    const std::vector<std::string> warnings = camera.Warnings();
    writer_.SetCameraWarnings(warnings);
    for (const std::string& w : warnings) std::fprintf(stderr, "sherd-scan: %s: %s\n", camera.Id().c_str(), w.c_str());
    camera.Start();
    const double step = 360.0 / n_;
    for (int k = 0; k < n_; ++k) {
      if (initially_done_.count(k)) continue;
      if (o_.stop && o_.stop->load()) throw DeviceFault("scan", FaultKind::kIo, Cat("interrupted before view ", k));
      if (processing_failed_) break;
      queue_.Push(Capture(k, start_deg_ + k * step));
    }
  }

  // One view's sequence, retried where the fault may pass (a late or damaged frame, a
  // stall after which the platter is homed again).
  CapturedView Capture(int k, double angle) {
    PatternCaptureOptions pattern_capture;
    pattern_capture.timing = config_.Timing();
    CapturedView v;
    v.index = k;
    const auto t_capture = std::chrono::steady_clock::now();
    for (int attempt = 0;; ++attempt) {
      try {
        rig_.turntable->MoveTo(angle * std::numbers::pi / 180);
        v.frames.clear();
        for (CameraFrame& f : CapturePatterns(*rig_.camera, *rig_.projector, int(set_.frames.size()), pattern_capture))
          v.frames.push_back(std::move(f.image));
        break;
      } catch (const DeviceFault& e) {
        rig_.projector->Stop();
        const bool stall = e.kind() == FaultKind::kStall;
        if (attempt >= config_.retries || !(Transient(e.kind()) || stall)) throw;
        std::fprintf(stderr, "sherd-scan: view %d: %s; retrying (%d of %d)\n", k, e.what(), attempt + 1,
                     config_.retries);
        if (stall) rig_.turntable->Home(config_.turntable.HomeTimeout());  // position is lost after a stall
      }
    }
    v.capture_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_capture).count();
    v.angle_deg = rig_.turntable->Status().angle_rad * 180 / std::numbers::pi;
    if (rig_.world) v.camera_from_object = rig_.world->CameraFromObject();
    return v;
  }

  [[noreturn]] void StopForProcessingError() {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(processing_error_);
    } catch (const std::exception& e) {
      what = e.what();
    }
    const std::string msg = Cat("processing failed: ", what, ResumeHint());
    writer_.Write("stopped", msg);
    throw Error(msg);
  }

  [[noreturn]] void StopForFault(const DeviceFault& fault) {
    const std::string msg = Cat(fault.what(), ResumeHint());
    writer_.Write("stopped", msg);
    throw DeviceFault(fault.device(), fault.kind(), Cat("scan stopped at view ", writer_.FirstMissing(n_), ": ", msg));
  }

  const ScanOptions& o_;
  Rig& rig_;
  const RigConfig& config_;
  const PatternSet set_;
  const Triangulator tri_;
  const Rigid3d turntable_from_camera_;
  const int n_;
  const double start_deg_;
  const std::set<int> initially_done_;  // the capture loop's own copy: the writer's belongs to processing
  SessionWriter writer_;
  ViewQueue queue_{1};
  std::atomic<bool> processing_failed_{false};
  std::exception_ptr processing_error_;
  std::chrono::steady_clock::time_point t0_;
  int processed_now_ = 0;
};

}  // namespace

SessionFile Scan(const ScanOptions& o) {
  o.Check();
  CreateSessionDir(o.out, "choose a new --out or use --resume");
  auto rig = OpenRig(o.rig, o.object);
  const ProjectorInfo info = rig->projector->Info();
  PatternOptions po = o.rig.patterns;
  po.width = info.width;
  po.height = info.height;
  json ground_truth;
  SessionFile session;
  session.rig = WriteRigFiles(*rig, o.out, &ground_truth);
  json denoise = json::array();
  for (const auto& step : o.rig.denoise) denoise.push_back(DenoiseStepToJson(step));
  const int n = o.rig.views;
  session.plan = SessionPlan{n, o.rig.start_deg, 360.0 / n};
  session.extra["processing"] = {{"crop_above_platter_mm", o.rig.crop_above_platter_mm}, {"denoise", denoise}};
  session.patterns = MakePatternSet(po).Manifest();
  session.status = "scanning";
  if (!ground_truth.is_null()) session.ground_truth = SessionFileTruth::FromJson(ground_truth, "the rig's truth");
  WriteSessionFile(o.out / "session.json", session);
  return ScanRun(o, *rig, session, {}).Run();
}

SessionFile ResumeScan(const fs::path& dir, const ScanOptions& overrides) {
  const fs::path file = dir / "session.json";
  const SessionFile session = ReadSessionFile(file);
  SHERD_CHECK_INPUT(session.plan && session.rig.is_object() && !session.rig.empty(), file.string(),
                    ": not a scan session");
  auto rig = OpenRecordedRig(session.rig, dir);
  ScanOptions o = overrides;
  o.out = dir;
  o.rig = rig->config;
  return ScanRun(o, *rig, session, ReadJournal(dir)).Run();
}

}  // namespace sherd
