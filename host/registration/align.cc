// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/align.h"

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/json_util.h"
#include "common/io/obj.h"
#include "common/sl/calibration.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

json AlignReport::ToJson() const {
  return {{"source", source.string()},
          {"target", target.string()},
          {"target_from_source", TransformToJson(icp.target_from_source)},
          {"method", "point-to-plane ICP"},
          {"iterations", icp.iterations},
          {"converged", icp.converged},
          {"correspondences", icp.correspondences},
          {"fitness", icp.fitness},
          {"rmse_mm", icp.rmse_mm},
          {"target_normals", target_normals_estimated ? "estimated" : "from the file"}};
}

AlignReport AlignFiles(const fs::path& source_file, const fs::path& target_file, const Rigid3d& init,
                       const IcpOptions& o, const fs::path& out) {
  const PointCloud source = ReadPointCloud(source_file);
  PointCloud target = ReadPointCloud(target_file);
  SHERD_CHECK_INPUT(!source.empty(), source_file.string(), ": no points");
  SHERD_CHECK_INPUT(!target.empty(), target_file.string(), ": no points");
  const KnnIndex index(target.positions);  // one tree for the normals and the pairing
  const bool estimated = !target.HasNormals();
  if (estimated) EstimateNormals(&target, index);
  const AlignReport r{source_file, target_file, AlignPointToPlane(source, target, index, init, o), estimated};
  if (!r.icp.ok()) throw Error(r.icp.failure);
  WriteFileAtomically(out, r.ToJson().dump(2) + "\n");
  return r;
}

}  // namespace sherd
