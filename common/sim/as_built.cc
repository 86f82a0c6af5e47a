// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/as_built.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "common/base/error.h"

namespace sherd {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed ^ 0x5eed'a5b0'17ULL) {}
  double Within(double half) { return std::uniform_real_distribution<double>(-half, half)(rng_); }
  bool Chance(double p) { return std::uniform_real_distribution<double>(0, 1)(rng_) < p; }
  // A direction uniform on the sphere.
  Eigen::Vector3d Direction() {
    std::normal_distribution<double> n;
    Eigen::Vector3d d(n(rng_), n(rng_), n(rng_));
    return d.norm() > 1e-9 ? d.normalized() : Eigen::Vector3d::UnitX();
  }

 private:
  std::mt19937_64 rng_;
};

void PerturbLens(PinholeCamera* c, Draw& d, const AsBuiltTolerances& t) {
  const double f = 1 + d.Within(t.focal_fraction);
  c->fx *= f;
  c->fy *= f * (1 + d.Within(t.aspect_fraction));
  c->cx += d.Within(t.principal_px);
  c->cy += d.Within(t.principal_px);
  // Drawn on top of whatever the design has (usually none).
  if (c->distortion.size() < 5) c->distortion.resize(5, 0.0);
  const double drawn[4] = {d.Within(t.k1), d.Within(t.k2), d.Within(t.tangential), d.Within(t.tangential)};
  for (int i = 0; i < 4; ++i) c->distortion[i] += drawn[i];
}

// A rotation of at most `max_deg` about a random axis, and a translation of at most
// `mm` per axis (`z_mm` along z).
Rigid3d SmallMotion(Draw& d, const Eigen::Vector3d& axis, double max_deg, double mm, double z_mm) {
  Rigid3d m = Rigid3d::Identity();
  m.linear() = Eigen::AngleAxisd(std::abs(d.Within(max_deg)) * kDeg, axis).toRotationMatrix();
  m.translation() = Eigen::Vector3d(d.Within(mm), d.Within(mm), d.Within(z_mm));
  return m;
}

}  // namespace

void AsBuiltTolerances::Check() const {
  for (double v : {focal_fraction, aspect_fraction, principal_px, k1, k2, tangential, projector_rotation_deg,
                   projector_translation_mm, axis_tilt_deg, axis_offset_mm})
    SHERD_CHECK_INPUT(v >= 0 && std::isfinite(v), "as-built tolerances must be finite and >= 0");
  SHERD_CHECK_INPUT(focal_fraction < 0.5 && k1 < 1 && axis_tilt_deg < 30, "as-built tolerances are implausibly wide");
  for (double p : {wrong_microstepping_chance, reversed_chance})
    SHERD_CHECK_INPUT(p >= 0 && p <= 1, "as-built chances must be in [0, 1]");
}

AsBuiltRig DrawAsBuilt(const VirtualRigModel& nominal, std::uint64_t seed, const AsBuiltTolerances& t) {
  t.Check();
  Draw d(seed);
  AsBuiltRig out;
  out.rig = nominal;
  PerturbLens(&out.rig.camera, d, t);
  PerturbLens(&out.rig.projector.intrinsics, d, t);
  const double p = t.projector_translation_mm;
  out.rig.camera_from_projector = nominal.camera_from_projector *
                                  SmallMotion(d, d.Direction(), t.projector_rotation_deg, p, p);
  // The axis tilts about a horizontal line of the turntable frame, and sits off its design.
  const double azimuth = d.Within(std::numbers::pi);
  const Eigen::Vector3d tilt_axis(std::cos(azimuth), std::sin(azimuth), 0);
  out.rig.camera_from_turntable = nominal.camera_from_turntable *
                                  SmallMotion(d, tilt_axis, t.axis_tilt_deg, t.axis_offset_mm, 1.0);
  if (d.Chance(t.wrong_microstepping_chance)) out.steps_factor = d.Chance(0.5) ? 2.0 : 0.5;
  if (d.Chance(t.reversed_chance)) out.direction = -1;
  // The rendering noise must not repeat the nominal rig's.
  out.rig.seed = nominal.seed ^ (seed * 0x9e37'79b9'7f4a'7c15ULL + 1);
  return out;
}

}  // namespace sherd
