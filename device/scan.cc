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

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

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
  cv::Mat white_colour, black_colour;                // a colour camera's, for the points' hue
  Rigid3d camera_from_object = Rigid3d::Identity();  // virtual rig truth
  double capture_s = 0;
};

// A bounded queue between two stages: the producer waits when the consumer falls behind
// by `capacity` items.
template <typename T>
class StageQueue {
 public:
  explicit StageQueue(std::size_t capacity) : capacity_(capacity) {}
  void Push(T v) {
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
  // The consumer takes the front item; it counts as busy until it asks for the next.
  std::optional<T> Pop() {
    std::unique_lock lock(m_);
    busy_ = false;
    idle_.notify_all();
    not_empty_.wait(lock, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return std::nullopt;
    T v = std::move(q_.front());
    q_.pop_front();
    busy_ = true;
    not_full_.notify_one();
    return v;
  }
  // Until the consumer has finished everything pushed so far.
  void WaitIdle() {
    std::unique_lock lock(m_);
    idle_.wait(lock, [&] { return q_.empty() && !busy_; });
  }

 private:
  std::mutex m_;
  std::condition_variable not_full_, not_empty_, idle_;
  std::deque<T> q_;
  std::size_t capacity_;
  bool closed_ = false, busy_ = false;
};

// A processed view on its way to the disk: the cloud already serialised, so the writer
// stage only waits on the storage (an SD card's sync can take longer than the processing).
struct ProcessedView {
  int index = 0;
  std::string file;
  std::string ply;
  nlohmann::json entry;
  double capture_s = 0, process_s = 0;
  long points = 0;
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

// One scan's run, three stages joined by bounded queues: capture on the calling thread,
// processing (decode, triangulate, crop, denoise) on its own thread, and a writer that
// puts each view on the disk and in the journal. The parallel loops of processing run in
// one arena of the rig's thread budget; capture and writing wait on devices and take no
// core of it, except on the virtual rig, whose rendering stands in for a camera and so
// runs in the same arena rather than beside it.
// Where frame k's colour is kept: the white and black frames' only.
cv::Mat* ColourOf(const ProjectedSequence& s, std::size_t k, CapturedView* v) {
  const FrameKind kind = s.sequence.frames.at(k).kind;
  return kind == FrameKind::kWhite ? &v->white_colour : kind == FrameKind::kBlack ? &v->black_colour : nullptr;
}

class ScanRun {
 public:
  ScanRun(const ScanOptions& o, Rig& rig, const SessionFile& session, std::map<int, json> done)
      : o_(o),
        rig_(rig),
        config_(rig.config),
        set_(ProjectedSequence::FromManifest(session.patterns, "session patterns")),
        tri_(rig.calibration),
        processing_(ProcessingFor(o.processing, rig)),
        turntable_from_camera_(rig.calibration.cameras[0].camera_from_turntable.inverse()),
        n_(session.plan ? session.plan->views : 0),
        start_deg_(session.plan ? session.plan->start_deg : 0),
        initially_done_(Keys(done)),
        writer_(o.out, session, std::move(done), rig.camera->Id(), rig.world != nullptr),
        arena_(config_.Threads()) {
    SHERD_CHECK_INPUT(session.plan, (o.out / "session.json").string(), ": no plan (a capture, not a scan)");
  }

  SessionFile Run() {
    t0_ = std::chrono::steady_clock::now();
    std::optional<DeviceFault> fault;
    std::thread processing([&] { ProcessingLoop(); });
    std::thread writing([&] { WritingLoop(); });
    try {
      CaptureAll();
    } catch (const DeviceFault& e) {
      fault.emplace(e);
    }
    captured_.Close();
    processing.join();
    processed_.Close();
    writing.join();
    if (error_) StopForProcessingError();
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

  // A failure while processing or writing (a full disk, say) must not escape its thread:
  // the first is kept, and capture stops at the next view. The loops drain their queues
  // after a failure so that no stage blocks on another.
  void Fail() {
    std::lock_guard lock(error_mutex_);
    if (!error_) error_ = std::current_exception();
    failed_ = true;
  }

  void ProcessingLoop() {
    while (auto v = captured_.Pop()) {
      if (failed_) continue;
      try {
        processed_.Push(arena_.execute([&] { return Process(*v); }));
      } catch (...) {
        Fail();
      }
    }
  }

  void WritingLoop() {
    while (auto v = processed_.Pop()) {
      if (failed_) continue;
      try {
        Write(*v);
      } catch (...) {
        Fail();
      }
    }
  }

  ProcessedView Process(const CapturedView& v) {
    const auto t_start = std::chrono::steady_clock::now();
    ProcessView(set_, v.frames, rig_.bits, tri_, processing_, &result_);  // buffers kept from the last view
    ApplyChroma(v.white_colour, v.black_colour, &result_.map);
    const PointCloud& decoded = result_.map.cloud;  // stays, its buffers reused by the next view
    PointCloud cloud = config_.crop_above_platter_mm >= 0 ? Select(decoded, AbovePlatter(decoded)) : decoded;
    if (!config_.denoise.empty()) cloud = Select(cloud, DenoiseKeep(cloud, config_.denoise));
    ProcessedView p;
    p.index = v.index;
    p.file = "views/" + ViewName(v.index) + ".ply";
    p.ply = ViewCloudBytes(cloud);
    p.points = long(cloud.size());
    p.capture_s = v.capture_s;
    p.entry = {{"view", v.index},
               {"file", p.file},
               {"points", p.points},
               {"angle_deg", v.angle_deg},
               {"camera_from_object", TransformToJson(v.camera_from_object)}};
    p.process_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return p;
  }

  std::vector<std::uint8_t> AbovePlatter(const PointCloud& cloud) const {
    std::vector<std::uint8_t> keep(cloud.size());
    const Eigen::Matrix3f r = turntable_from_camera_.linear().cast<float>();
    const float tz = float(turntable_from_camera_.translation().z());
    const float above = float(config_.crop_above_platter_mm);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cloud.size(), 16384),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t i = range.begin(); i < range.end(); ++i)
                          keep[i] = r.row(2).dot(cloud.positions[i]) + tz > above;
                      });
    return keep;
  }

  void Write(const ProcessedView& p) {
    const auto t_start = std::chrono::steady_clock::now();
    WriteFileAtomically(o_.out / p.file, p.ply);
    writer_.Finished(p.entry);
    const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    ++written_now_;
    const int done = writer_.DoneCount();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double eta = elapsed / written_now_ * (n_ - done);
    // The machine-readable progress log; times are wall-clock, so it is not part of the session proper.
    AppendLine(o_.out / "progress.jsonl", json{{"view", p.index},
                                               {"views_done", done},
                                               {"views", n_},
                                               {"points", p.points},
                                               {"capture_s", p.capture_s},
                                               {"process_s", p.process_s},
                                               {"write_s", write_s},
                                               {"elapsed_s", elapsed},
                                               {"eta_s", eta}});
    if (o_.progress) o_.progress({done, n_, p.points, eta});
  }

  void CaptureAll() {
    Camera& camera = *rig_.camera;
    rig_.turntable->Home(config_.turntable.HomeTimeout());
    rig_.projector->Upload(set_.Render());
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
      if (failed_) break;
      captured_.Push(rig_.world ? arena_.execute([&] { return Capture(k, start_deg_ + k * step); })
                                : Capture(k, start_deg_ + k * step));
      if (!o_.overlap) {
        captured_.WaitIdle();
        processed_.WaitIdle();
      }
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
        for (CameraFrame& f : CapturePatterns(*rig_.camera, *rig_.projector, int(set_.size()), pattern_capture)) {
          if (cv::Mat* keep = ColourOf(set_, v.frames.size(), &v)) *keep = std::move(f.colour);
          v.frames.push_back(std::move(f.image));
        }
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
      std::rethrow_exception(error_);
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
  const ProjectedSequence set_;
  const Triangulator tri_;
  const ViewOptions processing_;
  const Rigid3d turntable_from_camera_;
  const int n_;
  const double start_deg_;
  const std::set<int> initially_done_;  // the capture loop's own copy: the session writer's belongs to the writing stage
  SessionWriter writer_;
  tbb::task_arena arena_;
  ViewResult result_;  // the processing stage's buffers, kept across views
  StageQueue<CapturedView> captured_{1};
  StageQueue<ProcessedView> processed_{1};
  std::atomic<bool> failed_{false};
  std::mutex error_mutex_;
  std::exception_ptr error_;
  std::chrono::steady_clock::time_point t0_;
  int written_now_ = 0;
};

}  // namespace

SessionFile Scan(const ScanOptions& o) {
  o.Check();
  CreateSessionDir(o.out, "choose a new --out or use --resume");
  auto rig = OpenRig(o.rig, o.object);
  const ProjectorInfo info = rig->projector->Info();
  json ground_truth;
  SessionFile session;
  session.rig = WriteRigFiles(*rig, o.out, &ground_truth);
  json denoise = json::array();
  for (const auto& step : o.rig.denoise) denoise.push_back(DenoiseStepToJson(step));
  const int n = o.rig.views;
  session.plan = SessionPlan{n, o.rig.start_deg, 360.0 / n};
  session.extra["processing"] = {{"crop_above_platter_mm", o.rig.crop_above_platter_mm}, {"denoise", denoise}};
  session.patterns = MakeProjectedSequence(o.rig.patterns, info.width, info.height).Manifest();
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
