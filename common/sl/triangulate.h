// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Triangulation of decoded projector coordinates into a partial cloud in the camera
// frame. Each camera pixel's ray is cut with the surface of points the projector maps
// to the decoded column: a plane for an undistorted projector (closed form), refined by
// Newton steps on the ray's depth when the projector has lens distortion, so the result
// is exact for the full model. Where rows were captured too they check the epipolar
// geometry. Normals come from the organised point map; depth discontinuities are cut so
// no "flying pixels" bridge a gap between surfaces.

#include <opencv2/core.hpp>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/sl/calibration.h"
#include "common/sl/decode.h"

namespace sherd {

struct TriangulateOptions {
  // A pixel is dropped when its depth differs from a 4-neighbour's by more than
  // max(jump_floor_mm, jump_slope x the pixel's footprint): surfaces steeper than
  // atan(jump_slope) to the view, and the mixed pixels along silhouettes, go.
  double jump_floor_mm = 0.5;
  double jump_slope = 6.0;
  double epipolar_tolerance_px = 2.0;  // with rows: |decoded row - predicted row|
  bool normals = true;
  // Each point's colour (with normals): its albedo, the decoded contrast undone of the
  // projector's shading by the calibration's radiometry (calibration.h), as grey 0..255.
  bool colours = true;
  // The capture's exposure time x gain over the radiometry's (a longer exposure is brighter).
  double exposure_ratio = 1;
  // Below this cosine of the light's incidence the shading is too uncertain to undo: the
  // point keeps the colour it would have at this angle.
  double min_incidence_cos = 0.15;
  void Check() const;
};

// The capture's exposure x gain against the calibration's radiometry.
double ExposureRatio(const Radiometry& radiometry, double exposure_us, double gain);

// The contrast a white surface gives at the radiometry's reference distance, head-on, for
// this exposure (255 x the ratio when the radiometry is not known: relative colours).
double WhiteLevel(const Radiometry& radiometry, double exposure_ratio);

// A point's albedo (0..1) from its contrast (8-bit levels), its distance to the projector
// and the cosine of the light's incidence: the radiometry's model inverted.
double AlbedoFromContrast(const Radiometry& radiometry, double exposure_ratio, double contrast, double distance_mm,
                          double cos_incidence);

struct PointRow;
struct ShadingModel;
struct CloudScratch;

struct PointMap {
  PointCloud cloud;  // the valid points (camera frame), row-major order, with normals, quality, colours
  cv::Mat index;     // CV_32S, each pixel's point in cloud, or -1
  cv::Mat depth, keep;  // scratch, kept so the next view reuses the memory
};

class Triangulator {
 public:
  // Precomputes every pixel's ray for camera `camera` of the calibration.
  Triangulator(const Calibration& calibration, int camera = 0);
  PointMap Triangulate(const DecodedView& decoded, const TriangulateOptions& options = {}) const;
  // The same into `out`, reusing its buffers (view after view on the device).
  void Triangulate(const DecodedView& decoded, const TriangulateOptions& options, PointMap* out) const;
  // Depth along the pixel's unit ray for projector column u; false if the ray misses.
  bool DepthForColumn(int x, int y, double u, double* t) const;
  const Radiometry& radiometry() const { return cal_.cameras[std::size_t(camera_)].radiometry; }

 private:
  void Depths(const DecodedView& decoded, const TriangulateOptions& options, PointMap* out) const;
  void DistortedDepths(const DecodedView& decoded, const TriangulateOptions& options, PointMap* out) const;
  std::vector<int> Keep(const TriangulateOptions& options, PointMap* out) const;
  void Cloud(const DecodedView& decoded, const TriangulateOptions& options, const std::vector<int>& row_start,
             PointMap* out) const;
  void FillRow(const PointMap& map, int y, PointRow* row) const;
  void CloudRow(const DecodedView& decoded, const TriangulateOptions& options, const ShadingModel& shading, int first,
                int y, CloudScratch* scratch, PointMap* out) const;
  Calibration cal_;
  int camera_;
  cv::Mat rays_[3];         // CV_32F: the unit rays' x, y and z (planes, so rows vectorise)
  cv::Mat projector_rays_[3];  // CV_32F planes: each ray in the projector's axes (R^T d)
  Eigen::Vector3d centre_in_projector_;  // R^T o: the camera-to-projector offset in the projector's axes
  Eigen::Vector3f projector_centre_;     // in the camera frame, for the light's shading
};

}  // namespace sherd
