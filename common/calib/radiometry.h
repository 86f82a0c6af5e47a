// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The colours' radiometry (calibration.h, Radiometry) from the board views the projector was
// calibrated from: at each held pose the decoded white - black over the board's white paper,
// whose reflectance the board states, at a distance and an incidence the pose and the
// projector's calibration give. Lambert's law with the projector's falloff,
//   log(contrast / (albedo cos theta)) = log white_level + falloff log(reference / d),
// is fitted by least squares over every pose's paper. Tilted poses spread d by a third, which
// measures the falloff; a set too flat to tell keeps 2, the physics of a projector.

#include <string>
#include <vector>

#include "common/calib/board.h"
#include "common/geometry/transform.h"
#include "common/sl/calibration.h"
#include "common/sl/camera.h"

namespace sherd {

struct RadiometryView {
  std::string name;
  Rigid3d camera_from_board = Rigid3d::Identity();
  cv::Mat contrast;  // CV_32F white - black, 8-bit grey levels (DecodedView::contrast)
};

struct RadiometryResult {
  Radiometry radiometry;
  double rms_log = 0;  // residual of the fit: 0.01 is 1 % of a colour
  long samples = 0;
  int views = 0;
  double distance_ratio = 0;  // farthest paper over nearest
  std::vector<std::string> warnings;
};

// `exposure_us` and `gain`: the camera's when the views were captured. Throws InputError
// when the views hold too little paper to measure.
RadiometryResult CalibrateRadiometry(const BoardSpec& board, const std::vector<RadiometryView>& views,
                                     const PinholeCamera& camera, const Rigid3d& camera_from_projector,
                                     double exposure_us, double gain);

}  // namespace sherd
