// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/as_built.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/base/error.h"

namespace sherd {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

TEST(AsBuilt, DrawsWithinTheTolerancesAndRepeatsItsSeed) {
  const VirtualRigModel nominal = VirtualRigModel::Default();
  const AsBuiltTolerances t;
  int wrong_steps = 0, reversed = 0;
  double largest_k1 = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const AsBuiltRig a = DrawAsBuilt(nominal, seed);
    for (const auto* pair : {&a.rig.camera, &a.rig.projector.intrinsics}) {
      const PinholeCamera& n = pair == &a.rig.camera ? nominal.camera : nominal.projector.intrinsics;
      EXPECT_LE(std::abs(pair->fx / n.fx - 1), t.focal_fraction);
      EXPECT_LE(std::abs(pair->cx - n.cx), t.principal_px);
      EXPECT_LE(std::abs(pair->cy - n.cy), t.principal_px);
      ASSERT_EQ(pair->distortion.size(), 5u);
      EXPECT_LE(std::abs(pair->distortion[0]), t.k1);
      largest_k1 = std::max(largest_k1, std::abs(pair->distortion[0]));
    }
    const Rigid3d dp = nominal.camera_from_projector.inverse() * a.rig.camera_from_projector;
    EXPECT_LE(RotationAngle(dp), t.projector_rotation_deg * kDeg + 1e-12);
    EXPECT_LE(dp.translation().cwiseAbs().maxCoeff(), t.projector_translation_mm);
    // The axis tilts by at most a degree; the platter's centre moves by at most 3 mm.
    const Rigid3d dt = nominal.camera_from_turntable.inverse() * a.rig.camera_from_turntable;
    EXPECT_LE(std::acos(std::min(1.0, dt.linear().col(2).z())), t.axis_tilt_deg * kDeg + 1e-9);
    EXPECT_LE(dt.translation().head<2>().cwiseAbs().maxCoeff(), t.axis_offset_mm);
    wrong_steps += a.steps_factor != 1;
    reversed += a.direction != 1;
    const AsBuiltRig again = DrawAsBuilt(nominal, seed);
    EXPECT_EQ(again.rig.camera.fx, a.rig.camera.fx);
    EXPECT_EQ(again.rig.camera_from_turntable.matrix(), a.rig.camera_from_turntable.matrix());
  }
  // The draws use the range, and the motor's faults come up about as often as stated.
  EXPECT_GT(largest_k1, 0.9 * t.k1);
  EXPECT_GT(wrong_steps, 10);
  EXPECT_LT(wrong_steps, 45);
  EXPECT_GT(reversed, 10);
  EXPECT_LT(reversed, 45);
  EXPECT_NE(DrawAsBuilt(nominal, 1).rig.camera.fx, DrawAsBuilt(nominal, 2).rig.camera.fx);
}

TEST(AsBuilt, RefusesNonsenseTolerances) {
  AsBuiltTolerances t;
  t.k1 = -0.1;
  EXPECT_THROW(DrawAsBuilt(VirtualRigModel::Default(), 1, t), InputError);
  t = {};
  t.reversed_chance = 2;
  EXPECT_THROW(DrawAsBuilt(VirtualRigModel::Default(), 1, t), InputError);
}

}  // namespace
}  // namespace sherd
