// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/point_rows.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/base/vector_clones.h"

namespace sherd {

void PointRow::Clear() {
  std::fill(x.begin(), x.end(), 0.f);
  std::fill(y.begin(), y.end(), 0.f);
  std::fill(z.begin(), z.end(), 0.f);
  std::fill(k.begin(), k.end(), 0.f);
}

SHERD_VECTOR_CLONES void FillPointRow(int width, const float* __restrict ray_x, const float* __restrict ray_y,
                                      const float* __restrict ray_z, const float* __restrict depth,
                                      const std::uint8_t* __restrict keep, PointRow* out) {
  float* __restrict px = out->x.data() + 1;
  float* __restrict py = out->y.data() + 1;
  float* __restrict pz = out->z.data() + 1;
  float* __restrict pk = out->k.data() + 1;
  for (int x = 0; x < width; ++x) {
    const bool kept = keep[x] != 0;
    const float t = kept ? depth[x] : 0.f;  // a dropped pixel's depth may be NaN
    px[x] = ray_x[x] * t;
    py[x] = ray_y[x] * t;
    pz[x] = ray_z[x] * t;
    pk[x] = kept ? 1.f : 0.f;
  }
  for (std::vector<float>* v : {&out->x, &out->y, &out->z, &out->k}) v->front() = v->back() = 0.f;
}

SHERD_VECTOR_CLONES void RowNormals(int width, const PointRow& up, const PointRow& mid, const PointRow& down,
                                    float* __restrict nx, float* __restrict ny, float* __restrict nz) {
  const float* __restrict mx = mid.x.data() + 1;
  const float* __restrict my = mid.y.data() + 1;
  const float* __restrict mz = mid.z.data() + 1;
  const float* __restrict mk = mid.k.data() + 1;
  const float *__restrict ux = up.x.data() + 1, *__restrict uy = up.y.data() + 1, *__restrict uz = up.z.data() + 1;
  const float *__restrict dx_ = down.x.data() + 1, *__restrict dy_ = down.y.data() + 1,
              *__restrict dz_ = down.z.data() + 1;
  const float* __restrict uk = up.k.data() + 1;
  const float* __restrict dk = down.k.data() + 1;
  for (int x = 0; x < width; ++x) {
    const float px = mx[x], py = my[x], pz = mz[x];
    // A neighbour's point where it is kept, else the pixel's own, as a blend with weights
    // 0 or 1 (exact, and branch-free so it vectorises; a dropped pixel's point is zero).
    const float kl = mk[x - 1], kr = mk[x + 1], ku = uk[x], kd = dk[x];
    auto pick = [](float k, float neighbour, float own) { return k * neighbour + (1.f - k) * own; };
    const float ax = pick(kr, mx[x + 1], px) - pick(kl, mx[x - 1], px);
    const float ay = pick(kr, my[x + 1], py) - pick(kl, my[x - 1], py);
    const float az = pick(kr, mz[x + 1], pz) - pick(kl, mz[x - 1], pz);
    const float bx = pick(kd, dx_[x], px) - pick(ku, ux[x], px);
    const float by = pick(kd, dy_[x], py) - pick(ku, uy[x], py);
    const float bz = pick(kd, dz_[x], pz) - pick(ku, uz[x], pz);
    float cx = by * az - bz * ay, cy = bz * ax - bx * az, cz = bx * ay - by * ax;  // down x right
    const float flip = cx * px + cy * py + cz * pz > 0 ? -1.f : 1.f;
    const float len2 = cx * cx + cy * cy + cz * cz, p2 = px * px + py * py + pz * pz;
    // A neighbour on both axes, and the two differences not parallel.
    const bool ok = std::min(kl + kr, 1.f) * std::min(ku + kd, 1.f) * len2 > 0;
    const float n_scale = flip / std::sqrt(len2), p_scale = -1.f / std::sqrt(p2);
    nx[x] = ok ? cx * n_scale : px * p_scale;
    ny[x] = ok ? cy * n_scale : py * p_scale;
    nz[x] = ok ? cz * n_scale : pz * p_scale;
  }
}

SHERD_VECTOR_CLONES void RowDepths(int width, const ColumnPlanes& p, const float* __restrict ex,
                                   const float* __restrict ey, const float* __restrict ez, const float* __restrict u,
                                   const float* __restrict v, float* __restrict depth) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int x = 0; x < width; ++x) {
    // The point t e - w in the projector's frame lies on the column's plane x_p = a z_p.
    const double a = (double(u[x]) - p.cx) / p.fx;
    const double den = double(ex[x]) - a * ez[x];
    const double t = (p.w[0] - a * p.w[2]) / den;
    bool ok = std::abs(den) >= 1e-12 && t > 0;  // false for NaN too
    if (p.rows) {
      const double zp = t * ez[x] - p.w[2], row = p.fy * (t * ey[x] - p.w[1]) / zp + p.cy;
      ok = ok && zp > 0 && std::abs(row - double(v[x])) <= p.tolerance_px;
    }
    depth[x] = ok ? float(t) : nan;
  }
}

namespace {

// The rule for one pixel given its four neighbours' depths (NaN: none); false for a NaN t.
inline bool Kept(float t, float l, float r, float u, float d, float floor_mm, float slope_per_mm) {
  const float tau = std::max(floor_mm, slope_per_mm * t);
  // Comparisons with NaN are false: a missing neighbour is neither smooth nor a jump.
  const bool sl = std::abs(l - t) <= tau, sr = std::abs(r - t) <= tau;
  const bool su = std::abs(u - t) <= tau, sd = std::abs(d - t) <= tau;
  const bool jl = std::abs(l - t) > tau, jr = std::abs(r - t) > tau;
  const bool ju = std::abs(u - t) > tau, jd = std::abs(d - t) > tau;
  return (sl | sr | su | sd) & !(jl & !sr) & !(jr & !sl) & !(ju & !sd) & !(jd & !su);
}

}  // namespace

SHERD_VECTOR_CLONES int RowKeep(int width, const float* __restrict up, const float* __restrict mid,
                                const float* __restrict down, float floor_mm, float slope_per_mm,
                                std::uint8_t* __restrict keep) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (width == 1) return keep[0] = Kept(mid[0], nan, nan, up[0], down[0], floor_mm, slope_per_mm);
  keep[0] = Kept(mid[0], nan, mid[1], up[0], down[0], floor_mm, slope_per_mm);
  keep[width - 1] = Kept(mid[width - 1], mid[width - 2], nan, up[width - 1], down[width - 1], floor_mm, slope_per_mm);
  int kept = keep[0] + keep[width - 1];
  for (int x = 1; x + 1 < width; ++x) {
    const bool k = Kept(mid[x], mid[x - 1], mid[x + 1], up[x], down[x], floor_mm, slope_per_mm);
    keep[x] = k;
    kept += k;
  }
  return kept;
}

namespace {

enum class Falloff { kNone, kInverseSquare, kPower };

// One loop per falloff law, so the common ones need no pow and vectorise.
template <Falloff kLaw>
inline void GreyLoop(int width, const ShadingModel& m, const PointRow& mid, const float* __restrict nx,
                     const float* __restrict ny, const float* __restrict nz, const float* __restrict contrast,
                     std::uint8_t* __restrict grey) {
  const float* __restrict px = mid.x.data() + 1;
  const float* __restrict py = mid.y.data() + 1;
  const float* __restrict pz = mid.z.data() + 1;
  for (int x = 0; x < width; ++x) {
    const float lx = m.light[0] - px[x], ly = m.light[1] - py[x], lz = m.light[2] - pz[x];
    const float d2 = lx * lx + ly * ly + lz * lz, d = std::sqrt(d2);
    const float ratio = d2 * m.inv_ref2;  // (distance / reference)^2
    float falloff = 1.f;
    if constexpr (kLaw == Falloff::kInverseSquare) falloff = ratio;
    if constexpr (kLaw == Falloff::kPower) falloff = std::pow(ratio, m.half_falloff);
    // Lambert's law undone; below min_cos the shading is too uncertain to undo.
    const float lit = std::max(nx[x] * lx + ny[x] * ly + nz[x] * lz, m.min_cos * d);
    const float albedo = contrast[x] * m.scale * falloff * d / lit;
    grey[x] = std::uint8_t(std::clamp(albedo * 255.f, 0.f, 255.f) + 0.5f);
  }
}

}  // namespace

SHERD_VECTOR_CLONES void RowGrey(int width, const ShadingModel& m, const PointRow& mid, const float* nx,
                                 const float* ny, const float* nz, const float* contrast, std::uint8_t* grey) {
  if (m.half_falloff == 0) GreyLoop<Falloff::kNone>(width, m, mid, nx, ny, nz, contrast, grey);
  else if (m.half_falloff == 1) GreyLoop<Falloff::kInverseSquare>(width, m, mid, nx, ny, nz, contrast, grey);
  else GreyLoop<Falloff::kPower>(width, m, mid, nx, ny, nz, contrast, grey);
}

}  // namespace sherd
