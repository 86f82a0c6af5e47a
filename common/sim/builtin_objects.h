// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Procedural relics for the virtual rig, closed and outward-oriented triangle meshes in
// millimetres, standing on z = 0 and centred on the z axis.

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

struct AmphoraOptions {
  int segments = 720;      // around the axis
  int rows = 600;          // along the profile
  double wall_mm = 5.0;
  double relief_mm = 0.8;  // height of the raised decoration band
  bool handles = true;
  bool stamp = true;       // a potter's stamp on one side: the only feature that breaks the half-turn symmetry
};

// A two-handled vessel of revolution ~150 mm tall, ~100 mm across, with a raised
// decorated band, fluting, an incised groove, painted bands (vertex colours) and a wall
// of `wall_mm`: ~1.1 M triangles at the default resolution.
TriangleMesh MakeAmphora(const AmphoraOptions& options = {});

// A crease the generator puts on the amphora, as a polyline on its surface about 0.5 mm a
// step: the truth feature lines are scored against.
struct Crease {
  bool valley = true;  // concave (false: a convex edge, a ridge)
  std::vector<Eigen::Vector3d> points;
};

// The fluting's 32 valleys (where |sin 16 theta| is zero, over the flutes' full depth, z
// 24..42), the incised groove's bottom (z = 100) and the lip's outer and inner edges
// (ridges, z = 150).
std::vector<Crease> AmphoraCreases(const AmphoraOptions& options = {});

struct SherdOptions {
  std::uint64_t seed = 7;
  double size_mm = 70;       // across
  double thickness_mm = 8;
  double curvature_radius_mm = 90;  // of the vessel wall it came from
  double roughness_mm = 1.0;        // amplitude of the fracture face's roughness
  int rings = 90;                   // radial resolution of the faces
  int segments = 720;               // around the outline
};

// A thick curved pottery fragment: a piece of a spherical wall with incised lines on its
// outer face and a rough fracture face all round.
TriangleMesh MakeSherd(const SherdOptions& options = {});

struct StoneOptions {
  std::uint64_t seed = 3;
  double width_mm = 90, depth_mm = 70, height_mm = 110;
  int rows = 300;       // pole to pole
  int segments = 600;   // around
};

// A weathered stone carving: a lumpy ellipsoid whose surface carries seeded relief at
// several scales, from lobes to chisel marks. A solid with no symmetry at all, as statues,
// figurines and worked stones are (the amphora and the sherd are nearly symmetric, which
// no registration without a prior can undo).
TriangleMesh MakeStone(const StoneOptions& options = {});

struct BowlOptions {
  double radius_mm = 60;  // outer, at the rim
  double depth_mm = 45;
  double wall_mm = 4;
  int segments = 360, rows = 120;
};

// An open hemispherical bowl on a flat foot, plain and light: its inside lights itself, the
// case interreflection breaks structured light on.
TriangleMesh MakeBowl(const BowlOptions& options = {});

// Names accepted after "builtin:".
std::vector<std::string> BuiltinObjectNames();

// Signed volume (positive for a closed mesh whose triangles face outward).
double SignedVolume(const TriangleMesh& mesh);

}  // namespace sherd
