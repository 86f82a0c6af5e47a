// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/triangulate.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/base/error.h"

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
  rays_ = cv::Mat(c.height, c.width, CV_32FC3, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  tbb::parallel_for(0, c.height, [&](int y) {
    for (int x = 0; x < c.width; ++x) {
      Eigen::Vector3d d;
      if (c.Unproject(Eigen::Vector2d(x, y), &d))
        rays_.at<cv::Vec3f>(y, x) = cv::Vec3f(float(d.x()), float(d.y()), float(d.z()));
    }
  });
  // Each ray turned into the projector's axes, so a column's plane meets it in two
  // multiplications and a division, and the row check needs no other image.
  const Eigen::Matrix3d to_projector = cal.cameras[camera].camera_from_projector.inverse().linear();
  projector_rays_ = cv::Mat(c.height, c.width, CV_32FC3);
  tbb::parallel_for(0, c.height, [&](int y) {
    for (int x = 0; x < c.width; ++x) {
      const cv::Vec3f r = rays_.at<cv::Vec3f>(y, x);
      const Eigen::Vector3d e = to_projector * Eigen::Vector3d(r[0], r[1], r[2]);
      projector_rays_.at<cv::Vec3f>(y, x) = cv::Vec3f(float(e.x()), float(e.y()), float(e.z()));
    }
  });
  centre_in_projector_ = to_projector * cal.cameras[camera].camera_from_projector.translation();
  projector_centre_ = cal.cameras[camera].camera_from_projector.translation().cast<float>();
}

double ExposureRatio(const Radiometry& r, double exposure_us, double gain) {
  return exposure_us * gain / (r.exposure_us * r.gain);
}

double AlbedoFromContrast(const Radiometry& r, double exposure_ratio, double contrast, double distance_mm,
                          double cos_incidence) {
  const double white = (r.Known() ? r.white_level : 255.0) * exposure_ratio;
  return contrast / (white * cos_incidence * std::pow(r.reference_mm / distance_mm, r.falloff));
}

bool Triangulator::DepthForColumn(int x, int y, double u, double* t_out) const {
  const cv::Vec3f e = projector_rays_.at<cv::Vec3f>(y, x);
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

Rgb Grey(double albedo) {
  const auto g = std::uint8_t(std::lround(std::clamp(albedo * 255, 0.0, 255.0)));
  return {g, g, g};
}

// Lambert's law undone: the light reaching p from the projector's centre at the angle the
// normal makes with it (the normal faces the camera, and the lit side faces the projector).
double PointAlbedo(const Radiometry& r, const TriangulateOptions& o, float contrast, const Eigen::Vector3f& p,
                   const Eigen::Vector3f& n, const Eigen::Vector3f& projector) {
  const Eigen::Vector3f to_light = projector - p;
  const float d = to_light.norm();
  const double cos_incidence = std::max(double(n.dot(to_light)) / d, o.min_incidence_cos);
  return AlbedoFromContrast(r, o.exposure_ratio, contrast, d, cos_incidence);
}

}  // namespace

void Triangulator::Triangulate(const DecodedView& dec, const TriangulateOptions& o, PointMap* out) const {
  o.Check();
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  SHERD_CHECK_INPUT(dec.width == c.width && dec.height == c.height, "decoded view is ", dec.width, "x", dec.height,
                    " but camera ", cal_.cameras[camera_].name, " is ", c.width, "x", c.height);
  Depths(dec, o, out);
  const std::vector<int> row_start = Keep(o, out);
  Cloud(dec, o, row_start, out);
}

// Each pixel's depth along its ray, NaN where nothing was decoded or the row check fails.
void Triangulator::Depths(const DecodedView& dec, const TriangulateOptions& o, PointMap* out) const {
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  PointMap& pm = *out;
  pm.depth.create(c.height, c.width, CV_32F);
  cv::Mat& depth = pm.depth;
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
        const cv::Vec3f e = projector_rays_.ptr<cv::Vec3f>(y)[x];
        Eigen::Vector2d px;
        if (!cal_.projector.Project(t * Eigen::Vector3d(e[0], e[1], e[2]) - centre_in_projector_, &px) ||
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
  const float nan = std::numeric_limits<float>::quiet_NaN();
  PointMap& pm = *out;
  const cv::Mat& depth = pm.depth;
  pm.keep.create(c.height, c.width, CV_8U);
  cv::Mat& keep = pm.keep;
  std::vector<int> row_start(c.height + 1, 0);
  const double footprint = 1.0 / c.fx;  // mm per mm of depth per pixel
  tbb::parallel_for(0, c.height, [&](int y) {
    const float* t_row = depth.ptr<float>(y);
    const float* up = y > 0 ? depth.ptr<float>(y - 1) : nullptr;
    const float* down = y + 1 < c.height ? depth.ptr<float>(y + 1) : nullptr;
    std::uint8_t* k = keep.ptr<std::uint8_t>(y);
    int kept = 0;
    for (int x = 0; x < c.width; ++x) {
      const float t = t_row[x];
      k[x] = 0;
      if (std::isnan(t)) continue;
      const double tau = std::max(o.jump_floor_mm, o.jump_slope * t * footprint);
      auto smooth = [&](float tn) { return !std::isnan(tn) && std::abs(tn - t) <= tau; };
      auto jump = [&](float tn) { return !std::isnan(tn) && std::abs(tn - t) > tau; };
      const float l = x > 0 ? t_row[x - 1] : nan, r = x + 1 < c.width ? t_row[x + 1] : nan;
      const float u = up ? up[x] : nan, d = down ? down[x] : nan;
      const bool ok = (smooth(l) || smooth(r) || smooth(u) || smooth(d)) && !(jump(l) && !smooth(r)) &&
                      !(jump(r) && !smooth(l)) && !(jump(u) && !smooth(d)) && !(jump(d) && !smooth(u));
      k[x] = ok;
      kept += ok;
    }
    row_start[y + 1] = kept;
  });
  for (int y = 0; y < c.height; ++y) row_start[y + 1] += row_start[y];
  return row_start;
}

// The cloud in row-major order, built in parallel from the row counts, with each point's
// normal from its kept neighbours and its colour in the same pass; `index` is the organised
// map (no image of the points besides: it was a sixth of a view's memory traffic).
void Triangulator::Cloud(const DecodedView& dec, const TriangulateOptions& o, const std::vector<int>& row_start,
                         PointMap* out) const {
  const PinholeCamera& c = cal_.cameras[camera_].intrinsics;
  PointMap& pm = *out;
  const cv::Mat& depth = pm.depth;
  const cv::Mat& keep = pm.keep;
  pm.index.create(c.height, c.width, CV_32S);
  const std::size_t count = std::size_t(row_start[c.height]);
  pm.cloud.positions.resize(count);
  pm.cloud.quality.resize(count);
  pm.cloud.normals.resize(o.normals ? count : 0);
  const bool colours = o.normals && o.colours;
  pm.cloud.colors.resize(colours ? count : 0);
  const Radiometry& rad = radiometry();
  tbb::parallel_for(0, c.height, [&](int y) {
    int i = row_start[y];
    const std::uint8_t* k = keep.ptr<std::uint8_t>(y);
    const std::uint8_t* k_up = y > 0 ? keep.ptr<std::uint8_t>(y - 1) : nullptr;
    const std::uint8_t* k_down = y + 1 < c.height ? keep.ptr<std::uint8_t>(y + 1) : nullptr;
    const float* t = depth.ptr<float>(y);
    const cv::Vec3f* r = rays_.ptr<cv::Vec3f>(y);
    const float* mod = dec.modulation.ptr<float>(y);
    const float* con = dec.contrast.empty() ? nullptr : dec.contrast.ptr<float>(y);
    int* idx = pm.index.ptr<int>(y);
    auto point = [&](int x, int yy) {
      const cv::Vec3f q = rays_.ptr<cv::Vec3f>(yy)[x] * depth.ptr<float>(yy)[x];
      return Eigen::Vector3f(q[0], q[1], q[2]);
    };
    for (int x = 0; x < c.width; ++x) {
      if (!k[x]) {
        idx[x] = -1;
        continue;
      }
      const cv::Vec3f q = r[x] * t[x];
      const Eigen::Vector3f p(q[0], q[1], q[2]);
      idx[x] = i;
      pm.cloud.positions[i] = p;
      pm.cloud.quality[i] = mod[x];
      if (o.normals) {
        const bool hl = x > 0 && k[x - 1], hr = x + 1 < c.width && k[x + 1];
        const bool hu = k_up && k_up[x], hd = k_down && k_down[x];
        if (!(hl || hr) || !(hu || hd)) {
          pm.cloud.normals[i] = -p.normalized();  // no neighbours: face the camera
        } else {
          const Eigen::Vector3f dx = (hr ? point(x + 1, y) : p) - (hl ? point(x - 1, y) : p);
          const Eigen::Vector3f dy = (hd ? point(x, y + 1) : p) - (hu ? point(x, y - 1) : p);
          Eigen::Vector3f n = dy.cross(dx);
          if (n.dot(p) > 0) n = -n;
          const float len = n.norm();
          pm.cloud.normals[i] = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f(-p.normalized());
        }
        if (colours) pm.cloud.colors[i] = Grey(PointAlbedo(rad, o, con ? con[x] : 0.f, p, pm.cloud.normals[i], projector_centre_));
      }
      ++i;
    }
  });
}

}  // namespace sherd
