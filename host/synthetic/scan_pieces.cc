// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/scan_pieces.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/base/error.h"
#include "common/io/obj.h"
#include "common/sim/object_scene.h"
#include "common/sl/calibration.h"
#include "host/registration/register.h"
#include "host/registration/session.h"

extern char** environ;

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

void PieceScanOptions::Check() const {
  SHERD_CHECK_INPUT(views >= 0, "scanning pieces: views must be >= 0, not ", views);
}

std::string FindScanner(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // Installed, the two programs share a folder; in the build tree each has its own.
    for (const fs::path& p :
         {self.parent_path() / "sherd-scan", self.parent_path().parent_path() / "device" / "sherd-scan"})
      if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return "sherd-scan";
}

void RunProgram(const std::vector<std::string>& args, const std::string& what) {
  SHERD_CHECK_INPUT(!args.empty(), what, ": no program to run");
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc == ENOENT || rc == EACCES)  // a wrong path is the caller's
    throw InputError(Cat(what, ": cannot run ", args[0], " (", std::strerror(rc), ")"));
  if (rc != 0) throw Error(Cat(what, ": cannot run ", args[0], " (", std::strerror(rc), ")"));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error(Cat(what, ": waiting for ", args[0], ": ", std::strerror(errno)));
  if (WIFSIGNALED(status)) throw Error(Cat(what, ": ", args[0], " was killed by signal ", WTERMSIG(status)));
  if (WEXITSTATUS(status) != 0) throw Error(Cat(what, ": ", args[0], " exited with status ", WEXITSTATUS(status)));
}

PieceScan ScanPiece(const fs::path& mesh_file, const fs::path& session_dir, const fs::path& model,
                    const PieceScanOptions& o) {
  o.Check();
  const std::string what = Cat("scanning ", mesh_file.string(), " on the virtual rig");
  // --continue: a session left by an interrupted run is resumed, a complete one kept.
  std::vector<std::string> args = {
      FindScanner(o.scanner), "--quiet",   "scan", "--rig", "sim", "--object", mesh_file.string(), "--out",
      session_dir.string(),   "--continue"};
  if (o.views > 0) args.insert(args.end(), {"--views", std::to_string(o.views)});
  RunProgram(args, what);

  RegisterOptions ro;
  ro.quiet = true;
  PieceScan out;
  const RegistrationReport report = RegisterSessions({session_dir}, model, ro);
  out.registration = report.ToJson();
  // The model's frame is view 0's estimated object frame; the rig's truth for that view
  // says where it lies in the object frame, which is the mesh file's shifted onto the platter.
  const Session session = ReadSession(session_dir);
  SHERD_CHECK_INPUT(!session.views.empty() && session.views[0].true_camera_from_object, session_dir.string(),
                    ": the session has no ground truth for its first view; was it scanned on the virtual rig?");
  const Rigid3d& object_from_camera = report.sessions[0].multiview.object_from_camera[0];
  const Rigid3d model_from_object = object_from_camera * *session.views[0].true_camera_from_object;
  Rigid3d mesh_from_object = Rigid3d::Identity();
  mesh_from_object.translation() = -PlatterShift(ReadMesh(mesh_file));
  out.mesh_from_model = mesh_from_object * model_from_object.inverse();
  return out;
}

}  // namespace sherd
