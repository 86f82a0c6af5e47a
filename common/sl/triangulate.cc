// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/triangulate.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/base/error.h"
#include "common/sl/point_rows.h"

namespace sherd {

void TriangulateOptions::Check() const {
  SHERD_CHECK_INPUT(jump_floor_mm > 0 && jump_slope > 0, "jump thresholds must be positive");
  SHERD_CHECK_INPUT(epipolar_tolerance_px > 0, "epipolar tolerance must be positive");
  SHERD_CHECK_INPUT(exposure_ratio > 0 && std::isfinite(exposure_ratio), "exposure ratio must be positive");
  SHERD_CHECK_INPUT(min_incidence_cos > 0 && min_incidence_cos <= 1, "min_incidence_cos must be in (0, 1]");
}

Triangulator::Triangulator(const Calibration& cal, int camera) : cal_(cal), camera_(camera) {
  cal.Check();
  SHERD_CHECK_INPUT(camera >= 0 && camera < int(cal.cameras.size()), "no camera ", camera, " in the calibration");
  const PinholeCamera& c = cal.cameras[camera].intrinsics;
  cv::Mat rays(c.height, c.width, CV_32FC3, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  tbb::parallel_for(0, c.height, [&](int y) {
    for (int x = 0; x < c.width; ++x) {
      Eigen::Vector3d d;
      if (c.Unproject(Eigen::Vector2d(x, y), &d))
        rays.at<cv::Vec3f>(y, x) = cv::Vec3f(float(d.x()), float(d.y()), float(d.z()));
    }
  });
  cv::split(rays, rays_);
  // Each ray turned into the projector's axes, so a column's plane meets it in two
  // multiplications and a division, and the row check needs no other image.
  const Eigen::Matrix3d to_projector = cal.cameras[camera].camera_from_projector.inverse().linear();
  cv::Mat projector_rays(c.height, c.width, CV_32FC3);
  tbb::parallel_for(0, c.height, [&](int y) {
    for (int x = 0; x < c.width; ++x) {
      const cv::Vec3f r = rays.at<cv::Vec3f>(y, x);
      const Eigen::Vector3d e = to_projector * Eigen::Vector3d(r[0], r[1], r[2]);
      projector_rays.at<cv::Vec3f>(y, x) = cv::Vec3f(float(e.x()), float(e.y()), float(e.z()));
    }
  });
  cv::split(projector_rays, projector_rays_);
  centre_in_projector_ = to_projector * cal.cameras[camera].camera_from_projector.translation();
  projector_centre_ = cal.cameras[camera].camera_from_projector.translation().cast<float>();
}

double ExposureRatio(const Radiometry& r, double exposure_us, double gain) {
  return exposure_us * gain / (r.exposure_us * r.gain);
}

double WhiteLevel(const Radiometry& r, double exposure_ratio) {
  return (r.Known() ? r.white_level : 255.0) * exposure_ratio;
}

double AlbedoFromContrast(const Radiometry& r, double exposure_ratio, double contrast, double distance_mm,
                          double cos_incidence) {
  const double white = WhiteLevel(r, exposure_ratio);
  return contrast / (white * cos_incidence * std::pow(r.reference_mm / distance_mm, r.falloff));
}

bool Triangulator::DepthForColumn(int x, int y, double u, double* t_out) const {
  const cv::Vec3f e(projector_rays_[0].at<float>(y, x), projector_rays_[1].at<float>(y, x),
                    projector_rays_[2].at<float>(y, x));
  if (std::isnan(e[0])) return false;
  const PinholeCamera& p = cal_.projector;
  // Closed form for the undistorted projector: the point t d of the ray, in the projector's
  // frame t e - w (e = R^T d, w = R^T o for camera_from_projector = [R | o]), lies on the
  // column's plane x_p = a z_p.
  const double a = (u - p.cx) / p.fx;
  const double den = e[0] - a * e[2];
  if (std::abs(den) < 1e-12) return false;
  double t = (centre_in_projector_.x() - a * centre_in_projector_.z()) / den;
  if (!(t > 0)) return false;
  if (p.HasDistortion()) {
    // Newton on t for u(t) = decoded u, with a central-difference derivative.
    const Eigen::Vector3d ed(e[0], e[1], e[2]);
    auto column = [&](double depth, double* col) {
      Eigen::Vector2d px;
      if (!p.Project(depth * ed - centre_in_projector_, &px)) return false;
      *col = px.x();
      return true;
    };
    for (int it = 0; it < 8; ++it) {
      double f0, fp, fm;
      const double h = 1e-3 * t;
      if (!column(t, &f0) || !column(t + h, &fp) || !column(t - h, &fm)) return false;
      const double slope = (fp - fm) / (2 * h);
      if (!(std::abs(slope) > 1e-12)) return false;
      const double step = (f0 - u) / slope;
      t -= step;
      if (!(t > 0)) return false;
      if (std::abs(step) < 1e-9) break;
    }
  }
  *t_out = t;
  return true;
}

PointMap Triangulator::Triangulate(const DecodedView& dec, const TriangulateOptions& o) const {
  PointMap pm;
  Triangulate(dec, o, &pm);
  return pm;
}

namespace {

ShadingModel Shading(const Radiometry& r, const TriangulateOptions& o, const Eigen::Vector3f& projector_centre) {
  ShadingModel m;
  m.scale = float(1 / WhiteLevel(r, o.exposure_ratio));
  m.inv_ref2 = float(1 / (r.reference_mm * r.reference_mm));
  m.half_falloff = float(r.falloff / 2);
  m.min_cos = float(o.min_incidence_cos);
  for (int i = 0; i < 3; ++i) m.light[i] = projector_centre[i];
  return m;
}

}  // namespace

// One thread's rows: the point rows above, at and below the one being built (filled by
// Cloud), its normals and greys.
struct CloudScratch {
  PointRow up, mid, down;
  std::vector<float> nx, ny, nz, zeros;
  std::vector<std::uint8_t> grey;
  explicit CloudScratch(int w) : up(w), mid(w), down(w), nx(w), ny(w), nz(w), zeros(w, 0.f), grey(w) {}
};

void Triangulator::Triangulate(const DecodedView& dec, const TriangulateOptions& o, PointMap* out) const {
  o.Check();
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  SHERD_CHECK_INPUT(dec.width == c.width && dec.height == c.height, "decoded view is ", dec.width, "x", dec.height,
                    " but camera ", cal_.cameras[camera_].name, " is ", c.width, "x", c.height);
  Depths(dec, o, out);
  const std::vector<int> row_start = Keep(o, out);
  Cloud(dec, o, row_start, out);
}

// Each pixel's depth along its ray, NaN where nothing was decoded or the row check fails:
// for an undistorted projector in closed form over whole rows, else pixel by pixel.
void Triangulator::Depths(const DecodedView& dec, const TriangulateOptions& o, PointMap* out) const {
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  PointMap& pm = *out;
  pm.depth.create(c.height, c.width, CV_32F);
  if (cal_.projector.HasDistortion()) return DistortedDepths(dec, o, out);
  const PinholeCamera& p = cal_.projector;
  ColumnPlanes planes{p.cx, p.fx, p.cy, p.fy, {}, dec.rows, o.epipolar_tolerance_px};
  for (int i = 0; i < 3; ++i) planes.w[i] = centre_in_projector_[i];
  tbb::parallel_for(tbb::blocked_range<int>(0, c.height, 8), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y < range.end(); ++y)
      RowDepths(c.width, planes, projector_rays_[0].ptr<float>(y), projector_rays_[1].ptr<float>(y),
                projector_rays_[2].ptr<float>(y), dec.u.ptr<float>(y), dec.v.ptr<float>(y), pm.depth.ptr<float>(y));
  });
}

void Triangulator::DistortedDepths(const DecodedView& dec, const TriangulateOptions& o, PointMap* out) const {
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat& depth = out->depth;
  const bool rows = dec.rows;
  tbb::parallel_for(0, c.height, [&](int y) {
    const float* u = dec.u.ptr<float>(y);
    const float* v = dec.v.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < c.width; ++x) {
      z[x] = nan;
      if (std::isnan(u[x])) continue;
      double t;
      if (!DepthForColumn(x, y, u[x], &t)) continue;
      if (rows) {
        // The point in the projector's frame is t e - w (DepthForColumn).
        if (std::isnan(v[x])) continue;
        const Eigen::Vector3d e(projector_rays_[0].ptr<float>(y)[x], projector_rays_[1].ptr<float>(y)[x],
                                projector_rays_[2].ptr<float>(y)[x]);
        Eigen::Vector2d px;
        if (!cal_.projector.Project(t * e - centre_in_projector_, &px) ||
            std::abs(px.y() - v[x]) > o.epipolar_tolerance_px)
          continue;
      }
      z[x] = float(t);
    }
  });
}

// Cut depth discontinuities. A pixel with a jump to a neighbour stays only if the
// neighbour on its other side continues its surface: the last pixels of a front and a
// back surface stay, a mixed pixel between them (a jump on both sides) goes, and so
// does a pixel with no smooth neighbour at all. Returns where each row's points start.
std::vector<int> Triangulator::Keep(const TriangulateOptions& o, PointMap* out) const {
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  PointMap& pm = *out;
  const cv::Mat& depth = pm.depth;
  pm.keep.create(c.height, c.width, CV_8U);
  std::vector<int> row_start(c.height + 1, 0);
  const std::vector<float> none(std::size_t(c.width), std::numeric_limits<float>::quiet_NaN());
  const float slope = float(o.jump_slope / c.fx);  // the footprint: mm per mm of depth per pixel
  tbb::parallel_for(tbb::blocked_range<int>(0, c.height, 8), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y < range.end(); ++y) {
      const float* up = y > 0 ? depth.ptr<float>(y - 1) : none.data();
      const float* down = y + 1 < c.height ? depth.ptr<float>(y + 1) : none.data();
      row_start[y + 1] = RowKeep(c.width, up, depth.ptr<float>(y), down, float(o.jump_floor_mm), slope,
                                 pm.keep.ptr<std::uint8_t>(y));
    }
  });
  for (int y = 0; y < c.height; ++y) row_start[y + 1] += row_start[y];
  return row_start;
}

// The cloud in row-major order, built in parallel from the row counts: each row's points,
// normals and colours over the whole row (vectorised), then the kept ones compacted into
// the cloud; `index` is the organised map (no image of the points besides: it was a sixth
// of a view's memory traffic).
void Triangulator::Cloud(const DecodedView& dec, const TriangulateOptions& o, const std::vector<int>& row_start,
                         PointMap* out) const {
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  PointMap& pm = *out;
  pm.index.create(c.height, c.width, CV_32S);
  const std::size_t count = std::size_t(row_start[c.height]);
  pm.cloud.positions.resize(count);
  pm.cloud.quality.resize(count);
  pm.cloud.normals.resize(o.normals ? count : 0);
  pm.cloud.colors.resize(o.normals && o.colours ? count : 0);
  const ShadingModel shading = Shading(radiometry(), o, projector_centre_);
  tbb::parallel_for(tbb::blocked_range<int>(0, c.height, 8), [&](const tbb::blocked_range<int>& range) {
    // Each row's points are made once and move up the window: above, at, below the row built.
    CloudScratch s(c.width);
    FillRow(pm, range.begin() - 1, &s.up);
    FillRow(pm, range.begin(), &s.mid);
    for (int y = range.begin(); y < range.end(); ++y) {
      FillRow(pm, y + 1, &s.down);
      CloudRow(dec, o, shading, row_start[y], y, &s, out);
      std::swap(s.up, s.mid);
      std::swap(s.mid, s.down);
    }
  });
}

void Triangulator::FillRow(const PointMap& pm, int y, PointRow* row) const {
  if (y < 0 || y >= pm.depth.rows) return row->Clear();
  FillPointRow(pm.depth.cols, rays_[0].ptr<float>(y), rays_[1].ptr<float>(y), rays_[2].ptr<float>(y),
               pm.depth.ptr<float>(y), pm.keep.ptr<std::uint8_t>(y), row);
}

void Triangulator::CloudRow(const DecodedView& dec, const TriangulateOptions& o, const ShadingModel& shading, int first,
                            int y, CloudScratch* s, PointMap* out) const {
  PointMap& pm = *out;
  const int W = pm.depth.cols;
  const bool colours = o.normals && o.colours;
  if (o.normals) {
    RowNormals(W, s->up, s->mid, s->down, s->nx.data(), s->ny.data(), s->nz.data());
  }
  if (colours) {
    const float* con = dec.contrast.empty() ? s->zeros.data() : dec.contrast.ptr<float>(y);
    RowGrey(W, shading, s->mid, s->nx.data(), s->ny.data(), s->nz.data(), con, s->grey.data());
  }
  const std::uint8_t* k = pm.keep.ptr<std::uint8_t>(y);
  const float* mod = dec.modulation.ptr<float>(y);
  int* idx = pm.index.ptr<int>(y);
  int i = first;
  for (int x = 0; x < W; ++x) {
    if (!k[x]) {
      idx[x] = -1;
      continue;
    }
    idx[x] = i;
    pm.cloud.positions[i] = {s->mid.x[x + 1], s->mid.y[x + 1], s->mid.z[x + 1]};
    pm.cloud.quality[i] = mod[x];
    if (o.normals) pm.cloud.normals[i] = {s->nx[x], s->ny[x], s->nz[x]};
    if (colours) pm.cloud.colors[i] = {s->grey[x], s->grey[x], s->grey[x]};
    ++i;
  }
}

}  // namespace sherd
