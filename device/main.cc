// SPDX-License-Identifier: GPL-3.0-or-later
// sherd-scan: the rig's device program.
#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>
#include <sstream>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/main_guard.h"
#include "common/base/progress.h"
#include "device/calibrate.h"
#include "device/capture.h"
#include "device/rig_config.h"
#include "device/scan.h"
#include "device/serve/server.h"
#include "drivers/builtin_backends.h"
#include "drivers/devices.h"

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop = true; }

// --rig, --as-built and --calibration, as each command that opens a rig takes them.
struct RigChoice {
  std::string rig = "sim";
  std::optional<std::uint64_t> as_built;
  std::string calibration;

  void Add(CLI::App* sub, const std::string& calibration_help) {
    sub->add_option("--rig", rig, "sim (the virtual rig) or a rig configuration file (TOML; see sherd-scan config)")
        ->capture_default_str();
    sub->add_option("--as-built", as_built,
                    "virtual rig: build it with the hidden as-built state of seed N ([sim] as_built_seed)");
    sub->add_option("--calibration", calibration, calibration_help)->check(CLI::ExistingFile);
  }
  bool Given() const { return rig != "sim" || as_built || !calibration.empty(); }
  sherd::RigConfig Load() const {
    sherd::RigConfig c = sherd::LoadRigConfig(rig);
    if (as_built) {
      if (!c.IsVirtual()) throw sherd::InputError(sherd::Cat("--as-built is for the virtual rig (--rig sim), not ", c.name));
      c.sim["as_built_seed"] = *as_built;
      c.Check();
    }
    if (!calibration.empty()) c.calibration = calibration;
    return c;
  }
};

void PrintCalibrationSummary(const sherd::RigCalibration& r, const std::string& out) {
  const auto& rep = r.report;
  std::cerr << "wrote " << out << "/calibration.json: camera RMS " << rep["camera"].value("rms_px", 0.0) << " px over "
            << rep["camera"]["views"].size() << " views";
  if (rep.contains("projector"))
    std::cerr << "; projector RMS " << rep["projector"].value("rms_px", 0.0) << " px, stereo "
              << rep["projector"].value("stereo_rms_px", 0.0) << " px";
  if (rep.contains("turntable")) std::cerr << "; turntable circles " << rep["turntable"].value("circle_rms_mm", 0.0) << " mm";
  std::cerr << "\n";
}

int Run(int argc, char** argv) {
  CLI::App app{"sherd-scan: drive the turntable structured-light rig and write scan sessions"};
  app.require_subcommand(1);
  app.fallthrough();  // global options may follow the subcommand
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "no progress output");

  auto* devices = app.add_subcommand("devices", "list the backends and the devices they find");
  std::string devices_rig = "sim";
  devices->add_option("--rig", devices_rig, "sim also lists the virtual rig's devices; real hardware is always listed");

  auto* config = app.add_subcommand("config", "print the default rig configuration (the virtual rig), to edit");

  const std::string calibration_help = "calibration.json to scan with (instead of the rig file's, or the virtual rig's design)";
  auto* capture = app.add_subcommand("capture", "capture one view into a new session directory");
  sherd::CaptureOptions co;
  RigChoice capture_rig;
  std::string out;
  std::string patterns;
  std::optional<int> phase_steps;
  std::optional<double> phase_period;
  bool rows = false;
  capture_rig.Add(capture, calibration_help);
  capture->add_option("--object", co.object, "virtual rig scene: builtin:NAME or a mesh file (default: the rig's)");
  capture->add_option("--out", out, "session directory to create")->required();
  capture->add_option("--angle-deg", co.angle_deg, "platter angle of the view")->capture_default_str();
  capture->add_option("--patterns", patterns, "folder of PNG patterns to project, in name order");
  capture->add_flag("--save-raw", co.save_raw, "keep the raw pattern images (raw/000/*.png)");
  capture->add_option("--phase-steps", phase_steps, "phase-shift steps (>= 4; default: the rig's)");
  capture->add_option("--phase-period", phase_period, "phase-shift period, projector pixels (default: the rig's)");
  capture->add_flag("--rows", rows, "also code projector rows (epipolar check)");

  auto* scan = app.add_subcommand("scan", "a turntable scan of N views into a session; --resume continues one");
  sherd::ScanOptions so;
  RigChoice scan_rig;
  std::string scan_out, resume;
  std::optional<int> views, retries;
  std::optional<double> start_deg;
  scan_rig.Add(scan, calibration_help);
  scan->add_option("--object", so.object, "virtual rig scene: builtin:NAME or a mesh file (default: the rig's)");
  scan->add_option("--out", scan_out, "session directory to create");
  scan->add_option("--views", views, "views over one turn (default: the rig's plan)");
  scan->add_option("--start-deg", start_deg, "platter angle of the first view (default: the rig's plan)");
  scan->add_option("--retries", retries, "retries per view for transient faults (default: the rig's)");
  scan->add_option("--resume", resume, "continue this stopped or interrupted session")->check(CLI::ExistingDirectory);
  bool keep_going = false;
  scan->add_flag("--continue", keep_going,
                 "with --out: if DIR already holds a session, resume it (with the rig and plan it recorded), or "
                 "leave it if complete; the rig service runs this one command until it succeeds");

  auto* serve = app.add_subcommand("serve", "the rig's web page: preview, platter, scans and sessions from a browser");
  sherd::serve::ServeOptions serve_options;
  RigChoice serve_rig;
  std::string sessions_dir;
  serve_rig.Add(serve, calibration_help);
  serve->add_option("--sessions", sessions_dir, "directory the scans go to (the access token is kept in it)")->required();
  serve->add_option("--host", serve_options.host, "address to listen on; 0.0.0.0 serves the lab network")
      ->capture_default_str();
  serve->add_option("--port", serve_options.port, "TCP port")->capture_default_str();

  auto* calibrate = app.add_subcommand("calibrate", "calibrate the rig from captures of a board: camera, projector, turntable");
  sherd::CalibrateOptions cal;
  RigChoice calibrate_rig;
  std::string calibrate_out, skip;
  calibrate_rig.Add(calibrate, "the calibration to start from (what is skipped stays as it has it)");
  calibrate->add_option("--out", calibrate_out, "directory to create: calibration.json, its report and the captures")
      ->required();
  calibrate->add_option("--held", cal.held_poses, "board poses held before the camera")->capture_default_str();
  calibrate->add_option("--platter", cal.platter_views, "views of the board turning on the platter")
      ->capture_default_str();
  std::string board_kind = "charuco", squares;
  calibrate->add_option("--board", board_kind, "the board: charuco (may be seen in part) or checkerboard (seen whole)")
      ->check(CLI::IsMember({"charuco", "checkerboard"}))
      ->capture_default_str();
  calibrate->add_option("--squares", squares, "squares across and down, e.g. 11x8 (default: 11x8)");
  calibrate->add_option("--square-mm", cal.board.square_mm, "side of a square as printed, mm")->capture_default_str();
  calibrate->add_option("--marker-mm", cal.board.marker_mm, "charuco: side of a marker, mm")->capture_default_str();
  calibrate->add_option("--dictionary", cal.board.dictionary, "charuco: OpenCV's ArUco dictionary (DICT_<name>)")
      ->capture_default_str();
  calibrate->add_option("--board-thickness-mm", cal.board.thickness_mm, "the card's thickness under its print, mm")
      ->capture_default_str();
  calibrate->add_option("--board-white", cal.board.white_albedo,
                        "the board paper's reflectance (0..1), which the colours' white level is measured against")
      ->capture_default_str();
  calibrate->add_option("--skip", skip,
                        "steps to leave out, comma-separated: camera (and with it the projector: they stay as the "
                        "rig's calibration has them), projector, turntable");
  calibrate->add_option("--camera-model", cal.solve.camera.distortion,
                        "camera lens model: k1, k1k2, k1k2p1p2, k1k2p1p2k3, rational")
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (*config) {
    std::cout << sherd::DefaultRigToml();
    return 0;
  }
  if (*devices) {
    std::cout << "camera backends:";
    for (const auto& b : sherd::CameraBackends()) std::cout << ' ' << b;
    std::cout << "\nprojector backends:";
    for (const auto& b : sherd::ProjectorBackends()) std::cout << ' ' << b;
    std::cout << "\nturntable backends:";
    for (const auto& b : sherd::TurntableBackends()) std::cout << ' ' << b;
    std::cout << '\n';
    if (devices_rig == "sim") {
      sherd::BackendContext ctx;
      auto cam = sherd::MakeCamera("sim", {{"platter", true}}, ctx);
      auto proj = sherd::MakeProjector("sim", {}, ctx);
      for (const auto& m : cam->Modes())
        std::cout << "camera " << cam->Id() << ": " << m.width << "x" << m.height << " " << m.pixel_format << " up to "
                  << m.max_fps << " fps\n";
      const auto pi = proj->Info();
      std::cout << "projector " << proj->Id() << ": " << pi.width << "x" << pi.height << ", up to " << pi.max_rate_hz
                << " patterns/s, " << (pi.hardware_trigger ? "hardware trigger" : "no trigger") << '\n';
      std::cout << "turntable sim0: stepper, simulated\n";
    }
    std::cout << sherd::DescribeHardware();
    return 0;
  }
  if (*capture) {
    co.rig = capture_rig.Load();
    if (phase_steps) co.rig.patterns.gray_phase.phase_steps = *phase_steps;
    if (phase_period) co.rig.patterns.gray_phase.phase_period_px = *phase_period;
    if (rows) co.rig.patterns.gray_phase.rows = true;
    co.out = out;
    co.patterns_dir = patterns;
    sherd::ProgressBar bar("capture", quiet);
    co.progress = [&](int done, int total) { bar.Update(done, total); };
    const auto session = sherd::CaptureView(co);
    bar.Finish();
    if (!quiet) {
      const auto& view = session.views.at(0);
      std::cerr << "wrote " << out << ": view 0 " << view.status << ", " << view.points << " points";
      // Only the virtual rig knows the truth; a real rig's session has none.
      if (session.ground_truth && !session.ground_truth->views.empty())
        std::cerr << "; ground truth of " << session.ground_truth->views[0].extra.value("object_pixels", 0L)
                  << " object pixels";
      std::cerr << "\n";
    }
    return 0;
  }
  if (*calibrate) {
    cal.rig = calibrate_rig.Load();
    cal.out = calibrate_out;
    cal.board.kind = board_kind == "charuco" ? sherd::BoardKind::kCharuco : sherd::BoardKind::kCheckerboard;
    if (!squares.empty() && std::sscanf(squares.c_str(), "%dx%d", &cal.board.squares_x, &cal.board.squares_y) != 2)
      throw sherd::InputError(sherd::Cat("--squares: '", squares, "' is not WxH (e.g. 11x8)"));
    std::stringstream steps(skip);
    for (std::string step; std::getline(steps, step, ',');) {
      if (step == "camera") cal.camera = false;
      else if (step == "projector") cal.projector = false;
      else if (step == "turntable") cal.turntable = false;
      else throw sherd::InputError(sherd::Cat("--skip: unknown step '", step, "' (camera, projector, turntable)"));
    }
    std::optional<sherd::ProgressBar> bar;
    std::string step_now;
    cal.progress = [&](const std::string& step, int done, int total) {
      if (step != step_now) {
        if (bar) bar->Finish();
        bar.emplace(step, quiet);
        step_now = step;
      }
      bar->Update(done, total);
    };
    cal.tell = [&](const std::string& what) { std::cerr << "\r" << what << "\n"; };
    const auto r = sherd::CalibrateRig(cal);
    if (bar) bar->Finish();
    for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
    if (!quiet) PrintCalibrationSummary(r, calibrate_out);
    return 0;
  }
  if (*serve) {
    serve_options.rig = serve_rig.Load();
    serve_options.sessions = sessions_dir;
    sherd::serve::Server server(serve_options);
    const int port = server.Bind();
    if (server.token_created())
      std::cout << "access token (shown this once; kept in " << (fs::path(sessions_dir) / ".sherd-serve-token").string()
                << "): " << server.token() << std::endl;
    std::cerr << "sherd-scan: serving http://" << serve_options.host << ":" << port << "/ (sessions in " << sessions_dir
              << "); Ctrl-C stops\n";
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    std::thread watcher([&] {
      while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      server.Stop();
    });
    server.Run();
    g_stop = true;
    watcher.join();
    return 0;
  }
  if (*scan) {
    if (resume.empty() && scan_out.empty()) throw sherd::InputError("scan needs --out DIR (or --resume SESSION)");
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    so.stop = &g_stop;
    so.out = scan_out;
    if (keep_going) {
      if (scan_out.empty() || !resume.empty()) throw sherd::InputError("--continue goes with --out DIR, not --resume");
      const fs::path recorded = fs::path(scan_out) / "session.json";
      if (fs::exists(recorded)) {
        const auto bytes = sherd::ReadFileBytes(recorded);
        const auto j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
        const std::string status = j.is_object() ? j.value("status", std::string()) : std::string();
        if (status == "complete") {
          if (!quiet) std::cerr << scan_out << ": the session is complete; nothing to do\n";
          return 0;
        }
        resume = scan_out;  // its recorded rig and plan win over the options given
      }
    }
    if (resume.empty()) {
      so.rig = scan_rig.Load();
      if (views) so.rig.views = *views;
      if (start_deg) so.rig.start_deg = *start_deg;
      if (retries) so.rig.retries = *retries;
    } else if (!keep_going && (views || start_deg || retries || scan_rig.Given() || !so.object.empty())) {
      throw sherd::InputError("--resume continues with the rig and plan the session recorded; drop the other options");
    }
    sherd::ProgressBar bar("scan", quiet);
    so.progress = [&](const sherd::ScanProgress& p) {
      const long eta = std::lround(p.eta_s);
      bar.Update(p.view, p.views,
                 sherd::Cat(p.points, " points in the last view, ",
                            eta >= 60 ? sherd::Cat(eta / 60, " min ", eta % 60, " s") : sherd::Cat(eta, " s"), " left"));
    };
    const auto session = resume.empty() ? sherd::Scan(so) : sherd::ResumeScan(resume, so);
    bar.Finish();
    if (!quiet)
      std::cerr << "wrote " << (resume.empty() ? scan_out : resume) << ": " << session.views.size() << " views\n";
    return 0;
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return sherd::GuardedMain("sherd-scan", [&] { return Run(argc, argv); });
}
