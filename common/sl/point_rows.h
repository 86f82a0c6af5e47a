// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The triangulator's per-row arithmetic over whole rows of floats (structure of arrays),
// branch-free so it vectorises; the cloud is compacted from these rows afterwards. Not a
// public interface.

#include <cstdint>
#include <vector>

namespace sherd {

// One row's points, padded by a pixel at each end: pixel x is element x + 1. Zero, with
// k = 0, where the pixel is not kept (and in the pads).
struct PointRow {
  std::vector<float> x, y, z, k;
  explicit PointRow(int width) : x(width + 2), y(width + 2), z(width + 2), k(width + 2) {}
  void Clear();
};

// Kept pixels' points from their unit rays and depths; the rest zero.
void FillPointRow(int width, const float* ray_x, const float* ray_y, const float* ray_z, const float* depth,
                  const std::uint8_t* keep, PointRow* out);

// Each pixel's normal from its kept 4-neighbours (central differences, one-sided at an edge),
// facing the camera; a pixel without a neighbour on both axes faces along its ray.
void RowNormals(int width, const PointRow& up, const PointRow& mid, const PointRow& down, float* nx, float* ny,
                float* nz);

// An undistorted projector's columns as planes through its centre, for RowDepths.
struct ColumnPlanes {
  double cx = 0, fx = 1, cy = 0, fy = 1;
  double w[3] = {0, 0, 0};  // the camera's centre from the projector's, in the projector's axes (R^T o)
  bool rows = false;        // check each depth against the decoded row
  double tolerance_px = 2;
};

// Each pixel's depth along its ray (e: the ray in the projector's axes) where it meets the
// plane of its decoded column u, closed form; NaN where nothing was decoded, the ray misses
// or lies behind, or (with rows) the point projects off the decoded row v.
void RowDepths(int width, const ColumnPlanes& p, const float* ex, const float* ey, const float* ez, const float* u,
               const float* v, float* depth);

// Depth discontinuities cut along a row (Triangulator::Keep's rule): keep[x] = 1 where the
// pixel stays; returns how many do. `up` and `down` are the rows above and below (all NaN
// beyond the image). A jump is a depth step above max(floor_mm, slope_per_mm x depth).
int RowKeep(int width, const float* up, const float* mid, const float* down, float floor_mm, float slope_per_mm,
            std::uint8_t* keep);

// The radiometry's model (AlbedoFromContrast) with the inverse-square falloff as a product.
struct ShadingModel {
  float scale = 1;  // 1 / (white level x exposure ratio)
  float inv_ref2 = 1;  // 1 / reference distance squared
  float half_falloff = 1;
  float min_cos = 0.15f;
  float light[3] = {0, 0, 0};  // the projector's centre, camera frame
};

// Each pixel's grey 0..255: its contrast with Lambert's cosine and the falloff undone.
void RowGrey(int width, const ShadingModel& m, const PointRow& mid, const float* nx, const float* ny,
             const float* nz, const float* contrast, std::uint8_t* grey);

}  // namespace sherd
