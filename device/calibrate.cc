// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/calibrate.h"

#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/image_io.h"
#include "common/sim/board_poses.h"
#include "common/calib/intrinsics.h"
#include "common/sl/decode.h"
#include "device/pattern_capture.h"
#include "device/rig.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The virtual room's light, as a fraction of the projector's white: the board's frame is lit
// by the room alone (the edge of the projector's light across a square would shift its
// corners), the pattern sequence in a dimmed room.
constexpr double kRoomLight = 1.0, kDimmedRoomLight = 0.1;

std::string Numbered(const char* stem, int i) { return Cat(stem, i < 10 ? "_00" : i < 100 ? "_0" : "_", i); }

std::string IsoDate() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

class Session {
 public:
  Session(const CalibrateOptions& o, Rig& rig) : o_(o), rig_(rig) {
    const ProjectorInfo p = rig.projector->Info();
    // The device's own sequence, whatever the rig scans with: calibration needs rows, and
    // its local homographies want the phase's precision.
    PatternOptions po = o.rig.patterns.gray_phase;
    po.width = p.width;
    po.height = p.height;
    po.rows = true;  // the projector's rows are half of what it is calibrated from
    set_ = MakePatternSet(po);
    rig.projector->Upload(RenderPatterns(set_));
    CameraConfig c = o.rig.camera;
    c.exposure_us *= o.exposure_scale;
    rig.camera->Configure(c);
    rig.camera->Start();
  }
  ~Session() {
    try {
      rig_.camera->Stop();
      rig_.projector->Stop();
    } catch (...) {  // a device already gone: the error that got us here is the one to report
    }
  }

  // One frame of the board in the room's light, the projector dark.
  cv::Mat BoardFrame() {
    if (rig_.world) rig_.world->SetRoomLight(kRoomLight);
    rig_.projector->Show(-1);
    CameraFrame f = rig_.camera->Capture(std::chrono::milliseconds(1000));
    if (rig_.world) rig_.world->SetRoomLight(kDimmedRoomLight);
    return BoardGrey(f.image, rig_.bits);
  }

  // The sequence, decoded to projector columns and rows per camera pixel.
  DecodedView Sequence() {
    PatternCaptureOptions pc;
    pc.timing = o_.rig.Timing();
    pc.timing.exposure_us *= o_.exposure_scale;
    std::vector<CameraFrame> captured = CapturePatterns(*rig_.camera, *rig_.projector, int(set_.frames.size()), pc);
    std::vector<cv::Mat> frames;
    for (auto& f : captured) frames.push_back(std::move(f.image));
    return Decode(set_, frames, rig_.bits);
  }

 private:
  const CalibrateOptions& o_;
  Rig& rig_;
  PatternSet set_;
};

// The uncovered parts of the image so far, for the operator.
std::string StillMissing(const std::vector<BoardDetection>& taken, int width, int height) {
  std::vector<const BoardDetection*> detections;
  for (const auto& d : taken) detections.push_back(&d);
  std::string missing;
  for (const auto& part : UncoveredParts(detections, width, height)) missing += (missing.empty() ? "" : ", ") + part;
  return missing.empty() ? std::string() : "; not yet reached: " + missing;
}

// One held pose: on the virtual rig the board is put there; on a real one the operator shows
// it, and the pose is taken once it is still and unlike those `taken` (the board is found in
// the frames there; on the virtual rig only the solve finds it).
void HoldPose(const CalibrateOptions& o, Rig& rig, Session& s, const Rigid3d* pose, std::vector<BoardDetection>* taken,
              cv::Mat* frame) {
  if (pose) {
    rig.world->HoldBoard(o.board, *pose);
    *frame = s.BoardFrame();
    return;
  }
  const auto& cam = rig.calibration.cameras.at(0).intrinsics;
  if (o.tell) o.tell(Cat("pose ", taken->size() + 1, " of ", o.held_poses, StillMissing(*taken, cam.width, cam.height)));
  rig.projector->Show(-1);
  SteadyBoard b = WaitForSteadyBoard(*rig.camera, o.board, *taken, o.steady, o.tell);
  *frame = b.image;
  taken->push_back(b.detection);
}

json CaptureHeld(const CalibrateOptions& o, Rig& rig, Session& s, const fs::path& dir) {
  std::vector<Rigid3d> poses;
  if (!o.operator_shows_board) {
    // A checkerboard is found only whole; a ChArUco board may leave the image in part.
    const double visible = o.board.kind == BoardKind::kCheckerboard ? 1.0 : 0.6;
    poses = HeldBoardPoses(rig.world->rig(), o.board,
                           {.count = o.held_poses, .min_visible = visible, .in_projector = o.projector});
  }
  std::vector<BoardDetection> taken;
  json held = json::array();
  for (int i = 0; i < o.held_poses; ++i) {
    const std::string name = Numbered("held", i);
    fs::create_directories(dir / name);
    cv::Mat frame;
    HoldPose(o, rig, s, poses.empty() ? nullptr : &poses[std::size_t(i)], &taken, &frame);
    WriteImage(dir / name / "board.png", frame);
    json entry = {{"name", name}, {"board", name + "/board.png"}};
    if (o.projector) {
      const DecodedView d = s.Sequence();
      WriteImage(dir / name / "u.tiff", d.u);
      WriteImage(dir / name / "v.tiff", d.v);
      WriteImage(dir / name / "contrast.tiff", d.contrast);
      entry["u"] = name + "/u.tiff";
      entry["v"] = name + "/v.tiff";
      entry["contrast"] = name + "/contrast.tiff";
    }
    held.push_back(entry);
    if (o.progress) o.progress("held poses", i + 1, o.held_poses);
  }
  return held;
}

json CapturePlatter(const CalibrateOptions& o, Rig& rig, Session& s, const fs::path& dir) {
  rig.turntable->Home(o.rig.turntable.HomeTimeout());
  if (!o.operator_shows_board) {
    rig.world->LayBoard(o.board, PlatterBoardPose(o.board));
  } else {
    if (o.tell) o.tell("lay the board face up on the platter, near its centre, and let go");
    rig.projector->Show(-1);
    (void)WaitForSteadyBoard(*rig.camera, o.board, {}, o.steady, o.tell);
  }
  json platter = json::array();
  for (int i = 0; i < o.platter_views; ++i) {
    const std::string name = Numbered("platter", i);
    // A small first step, so that a motor off by any factor cannot fold its turn; the rest
    // spread over the whole turn.
    const double commanded = i == 0 ? 0.0 : i == 1 ? 15.0 : 360.0 * (i - 1) / (o.platter_views - 1);
    rig.turntable->MoveTo(commanded * std::numbers::pi / 180);
    fs::create_directories(dir / name);
    WriteImage(dir / name / "board.png", s.BoardFrame());
    platter.push_back({{"name", name}, {"board", name + "/board.png"}, {"commanded_deg", commanded},
                       {"steps", rig.turntable->Status().steps}});
    if (o.progress) o.progress("platter views", i + 1, o.platter_views);
  }
  if (rig.world) rig.world->RemoveBoard();
  return platter;
}

json Manifest(const CalibrateOptions& o, const Rig& rig) {
  const auto& cam = rig.calibration.cameras.at(0).intrinsics;
  return {{"format", kCapturesFormat},
          {"date", IsoDate()},
          {"rig", o.rig.name},
          {"board", o.board.ToJson()},
          {"camera", {{"name", rig.camera->Id()}, {"width", cam.width}, {"height", cam.height}, {"bits", rig.bits},
                      {"exposure_us", o.rig.camera.exposure_us * o.exposure_scale}, {"gain", o.rig.camera.gain}}},
          {"projector", {{"width", rig.calibration.projector.width}, {"height", rig.calibration.projector.height}}},
          {"design", json::parse(SerializeCalibration(rig.calibration))},
          {"configured_steps_per_turn", o.rig.turntable.StepsPerTurn()}};
}

}  // namespace

void CalibrateOptions::Check() const {
  SHERD_CHECK_INPUT(!out.empty(), "--out is required");
  rig.Check();
  board.Check();
  solve.Check();
  SHERD_CHECK_INPUT(!camera || (held_poses >= 6 && held_poses <= 200), "calibration needs 6 to 200 held board poses");
  SHERD_CHECK_INPUT(camera || turntable, "calibration: nothing left to calibrate (camera and turntable both skipped)");
  SHERD_CHECK_INPUT(!turntable || (platter_views >= 4 && platter_views <= 72), "calibration needs 4 to 72 platter views");
  SHERD_CHECK_INPUT(exposure_scale > 0 && exposure_scale <= 4, "exposure scale must be in (0, 4]");
}

RigCalibration CalibrateRig(const CalibrateOptions& o) {
  o.Check();
  CreateOutputDir(o.out, "choose a new --out");
  auto rig = OpenRig(o.rig, "builtin:sphere");
  CalibrateOptions with = o;
  with.operator_shows_board = o.operator_shows_board || !rig->world;
  with.steady.bits = rig->bits;
  const fs::path dir = o.out / "captures";
  fs::create_directories(dir);
  json manifest = Manifest(o, *rig);
  {
    Session s(with, *rig);
    manifest["held"] = o.camera ? CaptureHeld(with, *rig, s, dir) : json::array();
    manifest["platter"] = o.turntable ? CapturePlatter(with, *rig, s, dir) : json::array();
  }
  if (rig->world) rig->world->SetRoomLight(-1);
  WriteFileAtomically(dir / kCapturesManifest, manifest.dump(2) + "\n");
  if (rig->world) {  // the virtual rig's hidden truth, for scoring only (nothing reads it to calibrate)
    fs::create_directories(o.out / "truth");
    WriteCalibration(o.out / "truth" / "calibration.json", rig->world->TrueCalibration());
  }
  RigCalibration r = SolveRigCalibration(dir, o.solve);
  WriteFileAtomically(o.out / "calibration_report.json", r.report.dump(2) + "\n");
  WriteCalibration(o.out / "calibration.json", r.calibration);
  return r;
}

}  // namespace sherd
