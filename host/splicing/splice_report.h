// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// report.html for `sherd splice`: what was found, in numbers and pictures. The pictures
// are the project's own: fragments' sample points splatted into a depth buffer from
// several sides, shaded by their normals, one colour per fragment, plus the match graph
// as SVG.

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/transform.h"

namespace sherd {

struct SpliceResult;
struct GluingPlan;

// The colour fragment k has in assembled.ply and the report.
Rgb FragmentColour(int k);

// Orthographic splat render of clouds (with normals) placed by world_from_cloud, seen
// along `view_from_world`'s +z, fitted to a width x height picture (BGR, white ground).
cv::Mat RenderSplats(const std::vector<const PointCloud*>& clouds, const std::vector<Rigid3d>& world_from_cloud,
                     const std::vector<Rgb>& colours, const Rigid3d& view_from_world, int width, int height);

// Text made safe inside HTML (names of files, reasons).
std::string Escape(const std::string& s);

// A section a layer above splicing adds to the report (the completion from symmetry,
// host/drawing): it writes its pictures under out/report/ and returns its HTML.
using ReportSection = std::function<std::string(const SpliceResult& result, const std::filesystem::path& out)>;

// Writes out/report.html and its pictures under out/report/; `gluing` is the result's
// PlanGluing (host/splicing/gluing.h), the reassembly guide; `sections` follow the guide.
void WriteSpliceReport(const SpliceResult& result, const std::vector<GluingPlan>& gluing,
                       const std::filesystem::path& out, const std::vector<ReportSection>& sections = {});

}  // namespace sherd
