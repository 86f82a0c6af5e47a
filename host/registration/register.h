// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd register SESSION --out model.ply`: the session's views, from the rig's prior
// (calibration + platter angles), registered to each other and fused into one model in
// the object frame. Beside the model, MODEL.json records every view's pose, every edge
// of the registration and, on the virtual rig, the error against the true poses.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "host/meshing/poisson_mesh.h"
#include "host/registration/exposure.h"
#include "host/registration/fusion.h"
#include "host/registration/global_registration.h"
#include "host/registration/multiview.h"
#include "host/registration/session.h"

namespace sherd {

struct RegisterOptions {
  MultiviewOptions multiview;
  ExposureOptions exposure;
  FusionOptions fusion;
  GlobalOptions global;  // joining two sessions
  int join_attempts = 3;              // RANSAC runs (own seeds) at most
  double join_accept_fitness = 0.5;   // stop trying once ICP pairs this much of the second model
  double join_min_fitness = 0.2;      // below this the join is refused
  std::filesystem::path mesh;  // if set: a watertight mesh of the model too (.ply, .stl, .obj)
  PoissonOptions poisson;
  bool quiet = false;
};

// Per-view pose error against the truth, with the gauge (the whole model's placement,
// which no registration can know) removed by taking poses relative to view 0.
struct PoseErrors {
  double max_rotation_deg = 0, mean_rotation_deg = 0, max_translation_mm = 0, mean_translation_mm = 0;
};
PoseErrors ComparePoses(const std::vector<Rigid3d>& object_from_camera, const std::vector<Rigid3d>& true_object_from_camera);

// The views of a session in their camera frames (normals estimated where the file has none).
std::vector<PointCloud> ReadSessionViews(const Session& session);

// One session's views registered, each cloud moved into the object frame.
struct RegisteredSession {
  Session session;
  std::vector<PointCloud> views;  // object frame
  std::vector<Rigid3d> prior;     // object_from_camera from the rig
  MultiviewResult multiview;
};
RegisteredSession RegisterOneSession(const std::filesystem::path& dir, const RegisterOptions& options = {});

// Two models of one object with no prior between them: global registration, then ICP,
// tried up to options.join_attempts times. Throws Error when no alignment pairs at least
// join_min_fitness of the source (not the same object, or too little in common).
struct JoinResult {
  Rigid3d target_from_source = Rigid3d::Identity();
  GlobalResult global;
  IcpResult icp;
  int attempts = 0;  // RANSAC runs it took
};
JoinResult JoinModels(const PointCloud& source, const PointCloud& target, const RegisterOptions& options = {});

// The watertight mesh of the model, when one was asked for.
struct MeshReport {
  std::filesystem::path file;
  PoissonOptions options;
  ScreenedPoissonReport solver;  // the screened mesher's grids
  std::size_t vertices = 0, triangles = 0;
  double seconds = 0;
};

// MODEL.json beside MODEL.ply (or any extension), written atomically.
void WriteReportBeside(const std::filesystem::path& model, const nlohmann::json& report);

// One registered session as MODEL.json reports it.
nlohmann::json SessionReport(const RegisteredSession& session);

// The mesh file's extension, checked before the work (InputError); the mesh made and written.
void CheckMeshFile(const std::filesystem::path& mesh);
MeshReport MeshModel(const PointCloud& model, const RegisterOptions& options);
nlohmann::json MeshJson(const MeshReport& report);

// What a registration did; ToJson() is MODEL.json ("format": "sherd-registration/1",
// docs/formats.md).
struct RegistrationReport {
  std::filesystem::path model;
  std::vector<RegisteredSession> sessions;  // their views' clouds dropped once fused
  std::optional<JoinResult> join;           // two sessions: B joined into A's object frame
  ExposureResult exposure;
  double fusion_cell_mm = 0;
  FusionReport fusion;
  std::optional<MeshReport> mesh;
  double seconds = 0;
  nlohmann::json ToJson() const;
};

// How the views' exposures were normalised, as MODEL.json reports it.
nlohmann::json ExposureJson(const ExposureResult& exposure);

// One session, or two of the same object (upright, then flipped: the second is joined to
// the first and the model is in the first one's object frame). Writes the model and,
// beside it, MODEL.json.
RegistrationReport RegisterSessions(const std::vector<std::filesystem::path>& session_dirs,
                                    const std::filesystem::path& out_model, const RegisterOptions& options = {});
RegistrationReport RegisterSession(const std::filesystem::path& session_dir, const std::filesystem::path& out_model,
                                   const RegisterOptions& options = {});

}  // namespace sherd
