// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Exposure normalised across registered views, so seams do not show in the fused colours.
// A view's colours may all be off by one factor (the camera's auto exposure, a lamp that
// warmed up, a calibration's white level that no longer holds): for every pair of views
// that overlap, the median log ratio of their colours at the same surface points; then one
// log gain per view by least squares over the pairs, their mean held at 0 so the colours'
// overall level (the calibration's) stays.

#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

struct ExposureOptions {
  double max_distance_mm = 0.5;   // a pair's points are the same surface point within this
  double min_normal_cos = 0.9;    // and face the same way (not the two faces of a thin wall)
  int samples = 3000;             // points of each view tried against the others
  int min_pairs = 100;            // point pairs for a view pair to count
  double min_level = 8, max_level = 250;  // grey levels outside: too dark to measure, or clipped
  void Check() const;
};

struct ExposureResult {
  std::vector<double> gain;  // per view: what its colours were multiplied by
  int view_pairs = 0;        // overlapping view pairs that measured a ratio
  double residual = 0;       // RMS of the pairs' log ratios after the gains (0: consistent)
};

// `views` in one frame, with normals and colours (views without colours are left as they are).
ExposureResult NormaliseExposure(std::vector<PointCloud>* views, const ExposureOptions& options = {});

}  // namespace sherd
