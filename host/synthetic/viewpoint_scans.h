// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Scans of an object from any viewpoint, as an arm-mounted or hand-held structured-light
// scanner takes them (not turntable steps): the virtual rig's camera and projector, fixed
// to each other, look at the object from a pose; the rig's whole pattern sequence is
// rendered with its optics and noise, decoded and triangulated. Each scan is in the
// scanner's own frame, the ground truth for registrations without a prior.

#include <cstdint>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/transform.h"
#include "common/sim/object_scene.h"
#include "common/sim/render.h"

namespace sherd {

// `n` viewpoints spread over the sphere around `target` (a Fibonacci lattice, from
// `min_elevation_deg` up), each at `standoff_mm` looking at it, with a random roll.
std::vector<Rigid3d> ViewpointsAround(const Eigen::Vector3d& target, int n, double standoff_mm, double min_elevation_deg,
                                      std::uint64_t seed);

// One view: the cloud in the camera's frame (normals, quality = phase SNR).
PointCloud ScanFromViewpoint(const ObjectScene& scene, const VirtualRigModel& rig, const Rigid3d& object_from_camera,
                             std::uint64_t view_key);

}  // namespace sherd
