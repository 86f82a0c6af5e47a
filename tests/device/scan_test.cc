// SPDX-License-Identifier: GPL-3.0-or-later
// Turntable scans on the virtual rig: accuracy, faults, resume after a kill.
#include "device/scan.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/ply.h"
#include "common/sl/calibration.h"
#include "drivers/devices.h"
#include "tests/cli_util.h"

extern char** environ;

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kViews = 3;
constexpr int kFrames = 38;  // the default sequence

class ScanTest : public ::testing::Test {
 protected:
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
  ScanOptions Options(const std::string& name, json faults = json::object()) {
    ScanOptions o;
    o.object = "builtin:sphere";
    o.rig.views = kViews;
    o.out = dir_ / name;
    if (!faults.empty()) o.rig.sim["faults"] = faults;
    return o;
  }
  static json Read(const fs::path& p) {
    const auto b = ReadFileBytes(p);
    return json::parse(b.begin(), b.end());
  }
  static std::string Bytes(const fs::path& p) {
    const auto b = ReadFileBytes(p);
    return std::string(b.begin(), b.end());
  }
  void ExpectSameViews(const fs::path& a, const fs::path& b) {
    for (int k = 0; k < kViews; ++k) {
      const std::string f = "views/00" + std::to_string(k) + ".ply";
      EXPECT_EQ(Bytes(a / f), Bytes(b / f)) << f;
    }
    EXPECT_EQ(Read(a / "session.json")["views"], Read(b / "session.json")["views"]);
  }
  fs::path dir_ = sherd::testing::ScratchDir("sherd_scan_test");
};

TEST_F(ScanTest, ViewsLieOnTheTrueSurface) {
  const json s = Scan(Options("a")).ToJson();
  EXPECT_EQ(s["status"], "complete");
  ASSERT_EQ(s["views"].size(), std::size_t(kViews));
  for (int k = 0; k < kViews; ++k) {
    const json& v = s["views"][k];
    EXPECT_NEAR(v["angle_deg"].get<double>(), 360.0 / kViews * k, 0.02);
    const Rigid3d object_from_camera = TransformFromJson(s["ground_truth"]["views"][k]["camera_from_object"], "truth").inverse();
    const PlyData d = ReadPly(dir_ / "a" / v["file"].get<std::string>());
    double s2 = 0;
    long n = 0;
    for (const auto& p : d.cloud.positions) {
      const Eigen::Vector3d q = object_from_camera * p.cast<double>();
      EXPECT_GT(q.z(), 1.0);  // the platter is cropped on the device
      const double e = (q - Eigen::Vector3d(0, 0, 40)).norm() - 40;
      s2 += e * e;
      ++n;
    }
    EXPECT_GT(n, 50000) << k;
    EXPECT_LT(std::sqrt(s2 / n), 0.05) << k;
  }
  for (const char* log : {"journal.jsonl", "progress.jsonl"}) {
    std::ifstream in(dir_ / "a" / log);
    int lines = 0;
    for (std::string l; std::getline(in, l);) {
      EXPECT_TRUE(json::parse(l).is_object()) << l;
      ++lines;
    }
    EXPECT_EQ(lines, kViews) << log;
  }
}

TEST_F(ScanTest, DisconnectStopsCleanlyAndResumeMatchesAnUninterruptedScan) {
  Scan(Options("reference"));
  ScanOptions o = Options("b", {{"camera_disconnect_at_frame", 2 * kFrames + 5}});
  try {
    Scan(o);
    FAIL() << "the scan should have stopped";
  } catch (const DeviceFault& f) {
    const std::string what = f.what();
    EXPECT_EQ(f.kind(), FaultKind::kDisconnected);
    EXPECT_NE(what.find("view 2"), std::string::npos) << what;
    EXPECT_NE(what.find("--resume " + o.out.string()), std::string::npos) << what;
  }
  const json stopped = Read(o.out / "session.json");
  EXPECT_EQ(stopped["status"], "stopped");
  EXPECT_EQ(stopped["views"].size(), 2u);  // the views before the fault are kept
  // The camera is back (the virtual one's fault counts frames from its start).
  const json resumed = ResumeScan(o.out, {}).ToJson();
  EXPECT_EQ(resumed["status"], "complete");
  ExpectSameViews(dir_ / "reference", o.out);
}

// The thread budget and the stages' overlap decide only when work runs: one core, each
// view processed before the next is captured, writes the same bytes as all cores overlapped.
TEST_F(ScanTest, TheThreadBudgetChangesNoByte) {
  Scan(Options("all"));
  ScanOptions o = Options("one");
  o.rig.threads = 1;
  o.overlap = false;
  Scan(o);
  ExpectSameViews(dir_ / "all", o.out);
  std::ifstream in(o.out / "progress.jsonl");
  for (std::string l; std::getline(in, l);) EXPECT_GE(json::parse(l)["write_s"].get<double>(), 0) << l;
}

TEST_F(ScanTest, TransientFaultsAreRetried) {
  const json s = Scan(Options("t", {{"camera_timeout_at_frame", kFrames + 3}, {"corrupt_frame_at", 2 * kFrames + 10},
                                    {"turntable_stall_at_move", 2}})).ToJson();
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["views"].size(), std::size_t(kViews));
}

TEST_F(ScanTest, AWriteFailureStopsTheScanWithoutACrash) {
  ScanOptions o = Options("w");
  Scan(o);
  // View 1 must be written again, and a directory in its place makes the rename fail.
  fs::remove(o.out / "views" / "001.ply");
  fs::create_directories(o.out / "views" / "001.ply");
  {
    std::ifstream in(o.out / "journal.jsonl");
    std::string first;
    std::getline(in, first);
    in.close();
    std::ofstream(o.out / "journal.jsonl", std::ios::trunc) << first << "\n";  // forget views 1 and 2
  }
  try {
    ResumeScan(o.out, {});
    FAIL() << "the scan should have stopped";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("processing failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Read(o.out / "session.json")["status"], "stopped");
}

TEST_F(ScanTest, HomeNeverFoundStopsBeforeAnyView) {
  try {
    Scan(Options("h", {{"home_not_found", true}}));
    FAIL();
  } catch (const DeviceFault& f) {
    EXPECT_EQ(f.kind(), FaultKind::kHomeNotFound);
    EXPECT_NE(std::string(f.what()).find("view 0"), std::string::npos) << f.what();
  }
  EXPECT_EQ(Read(dir_ / "h" / "session.json")["views"].size(), 0u);
}

// Starts `args` and kills it with SIGKILL (a power cut, as far as the session can tell)
// once its first view is in the journal of `session`.
void KillAfterFirstView(std::vector<std::string> args, const fs::path& session) {
  // The program may be given with its emulator in front (a cross build): "qemu ... path".
  std::vector<std::string> words;
  std::istringstream program(args[0]);
  for (std::string w; program >> w;) words.push_back(w);
  args.erase(args.begin());
  args.insert(args.begin(), words.begin(), words.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  ASSERT_EQ(posix_spawnp(&pid, args[0].c_str(), nullptr, nullptr, argv.data(), environ), 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream j(session / "journal.jsonl");
    std::string line;
    if (std::getline(j, line) && !line.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
}

std::string Join(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += (s.empty() ? "" : " ") + a;
  return s;
}

TEST_F(ScanTest, SigkillMidScanThenResumeGivesTheSameViews) {
  Scan(Options("reference"));
  const fs::path s = dir_ / "killed";
  const std::string exe = SHERD_SCAN_EXE;
  KillAfterFirstView({exe, "scan", "--rig", "sim", "--object", "builtin:sphere", "--views", std::to_string(kViews),
                      "--quiet", "--out", s.string()},
                     s);
  const auto r = sherd::testing::RunCommand(exe + " scan --quiet --resume " + s.string());
  ASSERT_EQ(r.status, 0) << r.output;
  ExpectSameViews(dir_ / "reference", s);
  for (const auto& e : fs::recursive_directory_iterator(s))  // a temporary from the kill may remain, never a torn file
    if (e.path().extension() == ".ply") {
      EXPECT_NO_THROW(ReadPly(e.path())) << e.path();
    }
}

// What the rig's service runs, again and again until it succeeds: one command that starts
// the session, resumes it after a power cut, and once it is complete does nothing more.
TEST_F(ScanTest, ContinueStartsResumesAndThenLeavesACompleteSession) {
  Scan(Options("reference"));
  const fs::path s = dir_ / "service";
  const std::vector<std::string> args = {SHERD_SCAN_EXE, "scan", "--rig", "sim", "--object", "builtin:sphere",
                                         "--views", std::to_string(kViews), "--quiet", "--out", s.string(),
                                         "--continue"};
  KillAfterFirstView(args, s);
  EXPECT_NE(Read(s / "session.json")["status"], "complete");
  auto r = sherd::testing::RunCommand(Join(args));
  ASSERT_EQ(r.status, 0) << r.output;
  ExpectSameViews(dir_ / "reference", s);
  EXPECT_EQ(Read(s / "session.json")["status"], "complete");
  const auto journal = ReadFileBytes(s / "journal.jsonl");
  r = sherd::testing::RunCommand(Join(args));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadFileBytes(s / "journal.jsonl"), journal) << "a complete session is left as it is";
  // Without --continue the same command refuses the directory, as it always has.
  r = sherd::testing::RunCommand(Join({args.begin(), args.end() - 1}));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("already exists"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace sherd
