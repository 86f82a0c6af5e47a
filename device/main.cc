// SPDX-License-Identifier: GPL-3.0-or-later
// sherd-scan: the rig's device program.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "common/error.h"
#include "common/main_guard.h"
#include "common/file_util.h"
#include "common/progress.h"
#include "device/capture.h"
#include "device/scan.h"
#include "drivers/devices.h"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop = true; }

nlohmann::json ReadRigParams(const std::string& path) {
  if (path.empty()) return nlohmann::json::object();
  const auto bytes = sherd::ReadFileBytes(path);
  try {
    return nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw sherd::InputError(sherd::Cat(path, ": not valid JSON: ", e.what()));
  }
}

int Run(int argc, char** argv) {
  CLI::App app{"sherd-scan: drive the turntable structured-light rig and write scan sessions"};
  app.require_subcommand(1);
  app.fallthrough();  // global options may follow the subcommand
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "no progress output");

  auto* devices = app.add_subcommand("devices", "list the backends and the devices they find");
  std::string devices_rig = "sim";
  devices->add_option("--rig", devices_rig, "backend to probe (sim)");

  auto* capture = app.add_subcommand("capture", "capture one view into a new session directory");
  sherd::CaptureOptions co;
  std::string params_file;
  std::string out;
  std::string patterns;
  capture->add_option("--rig", co.rig, "rig backend: sim (the virtual rig)")->capture_default_str();
  capture->add_option("--object", co.object, "virtual rig scene: builtin:NAME or a mesh file")->capture_default_str();
  capture->add_option("--out", out, "session directory to create")->required();
  capture->add_option("--angle-deg", co.angle_deg, "platter angle of the view")->capture_default_str();
  capture->add_option("--patterns", patterns, "folder of PNG patterns to project, in name order");
  capture->add_option("--rig-config", params_file, "JSON file of virtual-rig parameters");
  capture->add_flag("--save-raw", co.save_raw, "keep the raw pattern images (raw/000/*.png)");
  capture->add_option("--phase-steps", co.patterns.phase_steps, "phase-shift steps (>= 4)")->capture_default_str();
  capture->add_option("--phase-period", co.patterns.phase_period_px, "phase-shift period, projector pixels")
      ->capture_default_str();
  capture->add_flag("--rows", co.patterns.rows, "also code projector rows (epipolar check)");

  auto* scan = app.add_subcommand("scan", "a turntable scan of N views into a session; --resume continues one");
  sherd::ScanOptions so;
  std::string scan_out, resume, scan_params;
  scan->add_option("--rig", so.rig, "rig backend: sim (the virtual rig)")->capture_default_str();
  scan->add_option("--object", so.object, "virtual rig scene: builtin:NAME or a mesh file")->capture_default_str();
  scan->add_option("--out", scan_out, "session directory to create");
  scan->add_option("--views", so.views, "views over one turn")->capture_default_str();
  scan->add_option("--start-deg", so.start_deg, "platter angle of the first view")->capture_default_str();
  scan->add_option("--retries", so.retries, "retries per view for transient faults")->capture_default_str();
  scan->add_option("--rig-config", scan_params, "JSON file of virtual-rig parameters");
  scan->add_option("--resume", resume, "continue this stopped or interrupted session")->check(CLI::ExistingDirectory);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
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
    } else {
      throw sherd::InputError(sherd::Cat("--rig ", devices_rig, ": no such backend is built yet"));
    }
    return 0;
  }
  if (*capture) {
    co.out = out;
    co.patterns_dir = patterns;
    co.rig_params = ReadRigParams(params_file);
    sherd::ProgressBar bar("capture", quiet);
    co.progress = [&](int done, int total) { bar.Update(done, total); };
    const auto session = sherd::CaptureView(co);
    bar.Finish();
    if (!quiet)
      std::cerr << "wrote " << out << ": view 0 " << session["views"][0]["status"].get<std::string>() << ", "
                << session["views"][0]["points"] << " points; ground truth of "
                << session["ground_truth"]["views"][0]["object_pixels"] << " object pixels\n";
    return 0;
  }
  if (*scan) {
    if (resume.empty() && scan_out.empty()) throw sherd::InputError("scan needs --out DIR (or --resume SESSION)");
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    so.stop = &g_stop;
    so.out = scan_out;
    so.rig_params = ReadRigParams(scan_params);
    sherd::ProgressBar bar("scan", quiet);
    so.progress = [&](const sherd::ScanProgress& p) { bar.Update(p.view, p.views); };
    const auto session = resume.empty() ? sherd::Scan(so) : sherd::ResumeScan(resume, so);
    bar.Finish();
    if (!quiet)
      std::cerr << "wrote " << (resume.empty() ? scan_out : resume) << ": " << session["views"].size() << " views\n";
    return 0;
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return sherd::GuardedMain("sherd-scan", [&] { return Run(argc, argv); });
}
