// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Where an operator puts a calibration board on the virtual rig: held before the camera in
// poses spread over the image, tilted up to 45 degrees each way and kept above the platter;
// or laid face up on the platter, centred on its axis.

#include <cstdint>
#include <vector>

#include "common/calib/board.h"
#include "common/sim/render.h"

namespace sherd {

struct HeldPoseOptions {
  int count = 15;
  // Board centre from the camera. Near the bottom of the image the platter is in the way at
  // the working distance: there the board must be held nearer.
  double min_distance_mm = 250, max_distance_mm = 470;
  double max_tilt_deg = 45;
  double min_visible = 0.6;            // share of the inner corners inside the image
  double min_projector_visible = 0.3;  // and inside the projector's, when in_projector
  bool in_projector = true;
  std::uint64_t seed = 1;
};

// camera_from_board per pose; the first is square on, the rest aim at the cells of a 3 x 3
// grid over the image in turn. Throws InputError if the rig leaves no room for the board.
std::vector<Rigid3d> HeldBoardPoses(const VirtualRigModel& rig, const BoardSpec& board, const HeldPoseOptions& o = {});

// object_from_board for the board laid face up on the platter, centred on the axis.
Rigid3d PlatterBoardPose(const BoardSpec& board);

}  // namespace sherd
