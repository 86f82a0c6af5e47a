// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The virtual rig as built rather than as designed: a hidden true state drawn from a seed
// within the tolerances of manufacture and assembly (docs/virtual-rig.md, "As built").
// The design (what `--rig sim` shows, and what a scan uses until the rig is calibrated)
// stays the nominal model; only the ground truth of a session holds the drawn state.

#include <cstdint>

#include "common/sim/render.h"

namespace sherd {

// Half-widths of the uniform draws.
struct AsBuiltTolerances {
  double focal_fraction = 0.02;     // fx, fy of camera and projector: +-2 %
  double aspect_fraction = 0.001;   // fy / fx - 1
  double principal_px = 15;         // cx, cy
  double k1 = 0.15, k2 = 0.05;      // radial terms of OpenCV's model
  double tangential = 0.002;        // p1, p2 (a lens centred to ~0.1 mm)
  double projector_rotation_deg = 1;      // camera_from_projector
  double projector_translation_mm = 3;    // per axis
  double axis_tilt_deg = 1;               // the turntable's axis against its design
  double axis_offset_mm = 3;              // per horizontal axis; +-1 mm in height
  // The motor: with these chances the driver's microstepping is set one notch off (a factor
  // of 2 either way) or the motor is wired to turn the other way.
  double wrong_microstepping_chance = 0.125;
  double reversed_chance = 0.125;
  void Check() const;
};

struct AsBuiltRig {
  VirtualRigModel rig;        // the true optics and poses
  double steps_factor = 1;    // true steps per turn / the configured ones
  int direction = +1;         // true sign of the platter's turn for positive steps
};

// The same seed gives the same rig; seed 0 is not special (any value draws).
AsBuiltRig DrawAsBuilt(const VirtualRigModel& nominal, std::uint64_t seed, const AsBuiltTolerances& tolerances = {});

}  // namespace sherd
