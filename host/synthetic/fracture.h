// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd fracture MESH|builtin:NAME --pieces N --seed S --out DIR`: ground-truth fracture
// sets. The solid (a closed mesh) is sampled as a signed distance on a grid; N seeds spread
// through it grow cells by distance *through the solid* (so every piece is in one piece,
// even across a vessel's hollow), each distance perturbed by multi-scale noise so that the
// breaks are rough; each piece is the solid cut by its cell, meshed by Surface Nets. The
// two sides of a break are the zero set of one and the same function, so they match.
// Every piece is written under a random rigid pose, with truth.json (docs/formats.md):
//   {"format": "sherd-fracture/1", "units": "mm", "source", "pieces", "seed",
//    "fragments": [{"file", "name", "original_from_fragment": [16], "volume_mm3",
//                   "neighbours": [names]}],
//    "dropped": [names], "intruders": [{"file", "name", "source"}]}

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/transform.h"
#include "host/meshing/surface_nets.h"

namespace sherd {

struct FractureOptions {
  int pieces = 4;
  unsigned seed = 1;
  double voxel_mm = 0.5;         // grid step
  double roughness_mm = 1.5;     // amplitude of the breaks' noise
  double wavelength_mm = 12;     // its largest scale (four octaves below it)
  double pose_shift_mm = 200;    // the random poses' translations, up to this
  int drop = 0;                  // pieces left out of the set (missing), listed in truth.json
  int intruders = 0;             // pieces of another object added (builtin:sherd, or the amphora for it)
  // Scanner-like output instead of clean meshes: this many points spread over each piece,
  // of which those seen from `views` random directions are kept (partial coverage), moved
  // along the normal by Gaussian noise of `noise_mm`. 0 = write meshes.
  int points = 0;
  int views = 3;
  double noise_mm = 0.03;
  // Or scan each piece on the virtual rig (host/scan_pieces.h): its session goes under
  // scans/, its registered cloud is the fragment file, its clean mesh goes under truth/.
  bool scan = false;
  int scan_views = 0;   // 0: the rig's plan
  std::string scanner;  // the sherd-scan program (empty: FindScanner's choice)
  bool quiet = true;    // no progress bar
  void Check() const;
};

struct Fragment {
  TriangleMesh mesh;  // in the original's frame
  std::vector<int> neighbours;
  double volume_mm3 = 0;
};

// The solid's signed distance on a grid around it (negative inside), exact within two
// steps of the surface and clamped beyond.
VoxelField SignedDistanceField(const TriangleMesh& solid, double step);

// Glass breaks smooth (conchoidal faces, no grain) but its cracks meander: its built-ins
// break with the noise's largest scale long and its finest ones faint -- 2 mm at 24 mm,
// so 0.13 mm at 3 mm -- unless told otherwise. (Smoother still, the breaks of a vessel of
// revolution run nearly along planes, and a shard bounded by near-meridians fits any
// other such at a turn about the axis: no evidence of the break itself could say where.)
constexpr double kGlassRoughnessMm = 2.0;
constexpr double kGlassWavelengthMm = 24;
bool IsGlass(const std::string& source);  // builtin:wineglass and the other glasses
// A glass's grid step unless told otherwise: five steps across its wall (0.5 mm at most),
// so that a break's strip is flat between sharp edges rather than rounded like a lip.
double GlassVoxel(const std::string& source);

// Throws InputError if the mesh is not closed enough to tell inside from outside.
std::vector<Fragment> FractureMesh(const TriangleMesh& solid, const FractureOptions& options = {});

// Points on `mesh` as a scanner would see them (FractureOptions::points, views, noise_mm);
// `coverage` gets the fraction of the spread points kept.
PointCloud ScanLikeSample(const TriangleMesh& mesh, const FractureOptions& options, std::mt19937& rng,
                          double* coverage = nullptr);

// Moves a piece (and its normals) to a random pose, turned uniformly at random and shifted
// up to `shift` (uniform in the ball); returns original_from_fragment.
Rigid3d RandomPose(TriangleMesh* mesh, double shift, std::mt19937& rng);

// Writes fragment_NN.ply under random poses and truth.json; returns truth.json's content.
nlohmann::json WriteFractureSet(const std::string& source, const std::filesystem::path& out,
                                const FractureOptions& options = {});

}  // namespace sherd
