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

json AlignFiles(const fs::path& source_file, const fs::path& target_file, const Rigid3d& init, const IcpOptions& o,
                const fs::path& out) {
  const PointCloud source = ReadPointCloud(source_file);
  PointCloud target = ReadPointCloud(target_file);
  SHERD_CHECK_INPUT(!source.empty(), source_file.string(), ": no points");
  SHERD_CHECK_INPUT(!target.empty(), target_file.string(), ": no points");
  const KnnIndex index(target.positions);  // one tree for the normals and the pairing
  const bool estimated = !target.HasNormals();
  if (estimated) EstimateNormals(&target, index);
  const IcpResult r = AlignPointToPlane(source, target, index, init, o);
  if (!r.ok()) throw Error(r.failure);
  const json result = {{"source", source_file.string()},
                       {"target", target_file.string()},
                       {"target_from_source", TransformToJson(r.target_from_source)},
                       {"method", "point-to-plane ICP"},
                       {"iterations", r.iterations},
                       {"converged", r.converged},
                       {"correspondences", r.correspondences},
                       {"fitness", r.fitness},
                       {"rmse_mm", r.rmse_mm},
                       {"target_normals", estimated ? "estimated" : "from the file"}};
  WriteFileAtomically(out, result.dump(2) + "\n");
  return result;
}

}  // namespace sherd
