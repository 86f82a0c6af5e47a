// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd-scan scan`: a turntable scan of N views into a session that survives faults.
// A capture thread turns the platter and captures each view's sequence while a processing
// thread decodes the previous one and a writer puts the one before on the disk (bounded
// queues between them; processing within the rig's `[processing] threads` budget). Every file is
// written under a temporary name and renamed; journal.jsonl records each finished view, so
// `--resume SESSION` continues after a crash, a power cut or Ctrl-C and ends with the
// session an uninterrupted scan would have written.

#include <atomic>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "common/io/session_file.h"
#include "common/sl/view_pipeline.h"
#include "device/rig_config.h"

namespace sherd {

struct ScanProgress {
  int view = 0, views = 0;  // views finished so far, of all
  long points = 0;          // of the last view
  double eta_s = 0;
};

struct ScanOptions {
  RigConfig rig = DefaultRigConfig();  // backends, plan, patterns, retries, on-device clean-up
  std::string object;                  // virtual rig: replaces the configuration's object
  std::filesystem::path out;
  ViewOptions processing;              // decoding and triangulation
  std::function<void(const ScanProgress&)> progress;
  const std::atomic<bool>* stop = nullptr;  // set (e.g. on SIGINT) to stop after the current view
  // Capture view k+1 while view k is processed. false: each view is processed before the
  // next is captured (processing measured alone; the virtual rig's rendering, which a real
  // camera does not do, then takes no cores from it).
  bool overlap = true;
  void Check() const;
};

// Starts a new session. Returns the final session.json, as written. On a fault that retries cannot
// cure, writes the session as "stopped" (the finished views kept) and throws DeviceFault
// whose message names the view and says how to resume.
SessionFile Scan(const ScanOptions& options);
// Continues a stopped or interrupted session with the rig, plan and processing it recorded
// (of `overrides` only the progress, stop and decoding options are used).
SessionFile ResumeScan(const std::filesystem::path& session, const ScanOptions& overrides);

}  // namespace sherd
