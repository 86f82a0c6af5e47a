// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Fragment analysis for splicing: a fragment file (mesh or point cloud, with or without
// normals) becomes an evenly spaced sample with outward normals, principal curvatures at
// several scales (paper 000's multi-scale "visual curvature"), and a segmentation into
// intact surface and fracture faces, with the feature lines where they meet.
//
// How (docs/splicing.md): at each point a quadric is fitted over neighbours that face the
// same way, at each scale; its second fundamental form gives k1, k2, its residual over the
// radius the roughness. Faces grow over the neighbour graph where normals turn little and
// stop at creases (high surface variation); a face large or wide enough and smooth enough
// (median roughness under a cut) is intact, every other point fracture (after Huang et
// al., SIGGRAPH 2006: a break's faces are bounded by sharp creases). A narrow face is a break
// strip unless it is smooth even between its creases (a lip); so, on a small fragment, is
// any small face (its walls hardly wider than its breaks). A majority vote over
// neighbours then cleans the labels up.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"

namespace sherd {

struct AnalysisOptions {
  double spacing_mm = 1.0;               // the sample's point spacing
  // Curvature, roughness and the segmentation into faces; without them, the sample and its
  // normals and rims only, every point intact, for a segmentation of another kind to label
  // (Relabel: a thin shell's, host/thin_shell.h).
  bool shape = true;
  std::vector<double> scales = {3, 6};   // neighbourhood radii, in spacings
  double max_turn_deg = 12;              // faces grow to neighbours whose normals turn less than this
  // A face is rough (fracture) when its median roughness -- the quadric fit's RMS residual
  // over the neighbourhood's radius, a pure number -- is above this; 0: split the
  // fragment's roughness by k-means instead.
  double rough_cut = 0.05;
  double crease_variation = 0.02;         // points above this surface variation stop a face's growth
  int min_region_points = 150;           // regions this large, and
  double min_region_share = 0.1;         // this share of the fragment, and smooth, are intact surface;
  double min_width_share = 0.5;          // so are smaller faces as wide as this share of the widest
  // A narrower face is taken for the strip a break leaves across a wall, unless it is smooth
  // along its length: a vessel's lip or a moulded rim. Smoothness: the median RMS residual
  // (mm) of quadrics fitted over the face's own points within strip_radius spacings. A face
  // is smooth when that is under smooth_strip_cut times the radius, or under
  // noise_floor_factor times the fragment's noise floor: the same residual on its widest
  // face, within 3 spacings (where a quadric fits any intact surface, so what is left is
  // the scan's noise). Over 10 spacings, relative to the radius, a break strip gives 0.0078
  // and more, the built-in amphora's lip 0.0013 on a mesh and 0.0036 with 0.03 mm of noise,
  // where the noise floor sets the cut at 0.0047-0.0066.
  double strip_radius = 10;
  double smooth_strip_cut = 0.004;
  double noise_floor_factor = 1.5;
  // A small fragment's walls are hardly wider than its breaks: a face narrower than
  // small_face_width spacings and of fewer than small_face_points points must be smooth
  // along its length too, even if as wide as the widest (but for the widest intact face,
  // the noise floor's). The built-in sherd (8 mm thick) in ten pieces: break faces give
  // 0.06-0.2 mm over 10 spacings, its walls 0.0004-0.0075 mm; the amphora's intact faces
  // that are less smooth than a quadric at that scale (0.13 mm at the neck) are all wider
  // or larger.
  int small_face_width = 16;
  int small_face_points = 1000;
  int smoothing_passes = 2;              // majority votes over the labels
  // A fragment whose fracture share comes out outside these bounds is not segmented (all of
  // it may take part in matching): the histogram had no second mode.
  double min_fracture_share = 0.02, max_fracture_share = 0.95;
  void Check() const;
};

struct AnalysedFragment {
  std::string name;                   // the file's stem
  std::filesystem::path file;
  TriangleMesh mesh;                  // as read, in the file's frame (empty for a point cloud)
  PointCloud input;                   // every input point (or vertex), in the file's frame
  PointCloud sample;                  // evenly spaced, outward unit normals
  std::vector<float> k1, k2;          // principal curvatures (1/mm) at the first scale, k1 >= k2
  std::vector<float> roughness;       // surface variation averaged over the scales
  std::vector<std::uint8_t> fracture; // 1 = on a fracture face
  std::vector<std::uint8_t> feature_line;  // fracture points next to intact surface
  std::vector<std::uint8_t> rim;           // 1 = on the edge of a hole in the data (an unscanned patch)
  int fracture_faces = 0;             // connected fracture regions
  double threshold = 0;               // Otsu's cut on roughness
  bool segmented = true;              // false: no split found, `fracture` is all ones
  double spacing_mm = 0;
  // The fracture points' spread about their neighbours' tangent planes (robust sigma): the
  // data's own noise, roughness and resolution at this spacing, which a true contact leaves.
  double noise_mm = 0;
  double area_mm2 = 0;                // sample points x spacing^2
  double fracture_area_mm2 = 0;
};

// Reads a fragment file (PLY or OBJ; a mesh, or a cloud with or without normals).
// Throws InputError naming the file when it cannot be read or holds too few points.
AnalysedFragment ReadFragment(const std::filesystem::path& file);

// Samples, orients, measures curvature and segments `f` in place.
void AnalyseFragment(AnalysedFragment* f, const AnalysisOptions& options = {});

// New fracture labels for an analysed fragment's sample (a segmentation of another kind,
// host/thin_shell.h), and what follows from them: feature lines, faces, areas, noise.
void Relabel(AnalysedFragment* f, std::vector<std::uint8_t> label);

// How many points AnalyseFragment's sample of `f` would hold at `spacing_mm` (the same
// sample, without the analysis).
std::size_t SampleSize(const AnalysedFragment& f, double spacing_mm);

// Points evenly spread over a mesh's surface, about `spacing_mm` apart, with the
// triangles' (outward) normals. Deterministic.
PointCloud SampleSurface(const TriangleMesh& mesh, double spacing_mm);

// Which points of an evenly spaced sample with normals lie on the edge of a hole in it --
// where a scan saw nothing -- rather than inside its surface: seen from the point, in its
// tangent plane, its `neighbours` nearest leave a gap wider than `gap_deg` (after PCL's
// boundary estimation). Across a crease the other face's points fill the directions, so
// only open edges are found; a closed mesh's sample has none.
std::vector<std::uint8_t> FindRims(const PointCloud& sample, const KnnIndex& index, int neighbours = 16,
                                   double gap_deg = 135);

// A spacing that gives about `points_per_fragment` sample points per fragment on average.
double AutoSpacing(const std::vector<AnalysedFragment>& fragments, int points_per_fragment);

}  // namespace sherd
