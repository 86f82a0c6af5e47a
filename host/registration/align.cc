// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/align.h"

#include <cmath>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/json_util.h"
#include "common/io/obj.h"
#include "common/sl/calibration.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

void AlignOptions::Check() const {
  icp.Check();
  SHERD_CHECK_INPUT(min_fitness >= 0 && min_fitness <= 1, "align: min fitness must be in [0, 1]");
}

json AlignReport::ToJson() const {
  json j = {{"source", source.string()},
            {"target", target.string()},
            {"target_from_source", TransformToJson(icp.target_from_source)},
            {"method", global ? "global registration (FPFH + RANSAC, ICP), then point-to-plane ICP" : "point-to-plane ICP"},
            {"iterations", icp.iterations},
            {"coarse_iterations", icp.coarse_iterations},
            {"converged", icp.converged},
            {"correspondences", icp.correspondences},
            {"fitness", icp.fitness},
            {"rmse_mm", icp.rmse_mm},
            {"target_normals", target_normals_estimated ? "estimated" : "from the file"}};
  if (global) j["global"] = {{"spacing", global->scale.spacing_mm}, {"voxel", global->global.voxel_mm}, {"seconds", global->seconds}};
  return j;
}

namespace {

// Where global registration puts the source, or the reason it puts it nowhere.
std::optional<Rigid3d> GlobalStart(const PointCloud& source, const PointCloud& target, AlignReport* r) {
  r->global = RegisterMultiway({target, source});
  const MultiwayResult& m = *r->global;
  if (!m.placed[0] || !m.placed[1]) {
    r->failure = Cat("global registration found no motion that fits: ", m.why_not[m.placed[0] ? 1 : 0]);
    return std::nullopt;
  }
  return m.model_from_scan[0].inverse() * m.model_from_scan[1];
}

std::string Failure(const IcpResult& icp, const AlignOptions& o) {
  if (!icp.ok()) return icp.failure;
  if (!icp.converged) return Cat("ICP did not converge in ", icp.iterations, " iterations");
  if (icp.fitness < o.min_fitness)
    return Cat("the fit pairs only ", std::lround(100 * icp.fitness), " % of the source (at least ",
               std::lround(100 * o.min_fitness), " % needed)");
  return "";
}

}  // namespace

AlignReport AlignFiles(const fs::path& source_file, const fs::path& target_file, const Rigid3d& init,
                       const AlignOptions& o, const fs::path& out) {
  o.Check();
  PointCloud source = ReadPointCloud(source_file);
  PointCloud target = ReadPointCloud(target_file);
  SHERD_CHECK_INPUT(!source.empty(), source_file.string(), ": no points");
  SHERD_CHECK_INPUT(!target.empty(), target_file.string(), ": no points");
  const KnnIndex index(target.positions);  // one tree for the normals and the pairing
  AlignReport r;
  r.source = source_file, r.target = target_file;
  r.target_normals_estimated = !target.HasNormals();
  if (r.target_normals_estimated) EstimateNormals(&target, index);
  IcpOptions icp = o.icp;
  Rigid3d start = init;
  if (o.global) {
    if (!source.HasNormals()) EstimateNormals(&source);
    const auto found = GlobalStart(source, target, &r);
    if (!found) return r;
    start = *found;
    icp.max_correspondence_mm = 3 * r.global->kernel_scale_mm;  // the data's scale, not the files' units
    icp.kernel_scale_mm = r.global->kernel_scale_mm;
  }
  r.icp = AlignPointToPlane(source, target, index, start, icp);
  r.failure = Failure(r.icp, o);
  if (r.ok()) WriteFileAtomically(out, r.ToJson().dump(2) + "\n");
  return r;
}

}  // namespace sherd
