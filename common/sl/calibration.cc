// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/calibration.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/base/error.h"
#include "common/base/json_util.h"
#include "common/base/file_util.h"

namespace sherd {
namespace {

using nlohmann::json;

template <typename T>
T Get(const json& j, const char* k, const std::string& where) {
  return JsonGet<T>(j, k, where);
}

PinholeCamera GetIntrinsics(const json& j, const std::string& where) {
  PinholeCamera c;
  c.width = Get<int>(j, "width", where);
  c.height = Get<int>(j, "height", where);
  const auto K = Get<std::vector<double>>(j, "K", where);
  SHERD_CHECK_INPUT(K.size() == 9, where, ".K: needs 9 numbers, not ", K.size());
  SHERD_CHECK_INPUT(K[1] == 0 && K[3] == 0 && K[6] == 0 && K[7] == 0 && K[8] == 1, where,
                    ".K: expected [fx 0 cx 0 fy cy 0 0 1] (skew is not supported)");
  c.fx = K[0];
  c.cx = K[2];
  c.fy = K[4];
  c.cy = K[5];
  if (j.contains("distortion")) c.distortion = Get<std::vector<double>>(j, "distortion", where);
  try {
    c.Check();
  } catch (const InputError& e) {
    throw InputError(Cat(where, ": ", e.what()));
  }
  return c;
}

json PutIntrinsics(const PinholeCamera& c) {
  return {{"width", c.width}, {"height", c.height},
          {"K", {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0}},
          {"distortion", c.distortion}};
}

Radiometry GetRadiometry(const json& j, const std::string& where) {
  Radiometry r;
  SHERD_CHECK_INPUT(j.is_object(), where, ": 'radiometry' must be an object");
  r.white_level = Get<double>(j, "white_level", where);
  r.reference_mm = j.value("reference_mm", r.reference_mm);
  r.falloff = j.value("falloff", r.falloff);
  r.exposure_us = j.value("exposure_us", r.exposure_us);
  r.gain = j.value("gain", r.gain);
  try {
    r.Check();
  } catch (const InputError& e) {
    throw InputError(Cat(where, ": ", e.what()));
  }
  return r;
}

json PutRadiometry(const Radiometry& r) {
  return {{"white_level", r.white_level}, {"reference_mm", r.reference_mm}, {"falloff", r.falloff},
          {"exposure_us", r.exposure_us}, {"gain", r.gain}};
}

}  // namespace

void Radiometry::Check() const {
  SHERD_CHECK_INPUT(std::isfinite(white_level) && white_level >= 0, "radiometry: white_level must be >= 0");
  SHERD_CHECK_INPUT(std::isfinite(reference_mm) && reference_mm > 0, "radiometry: reference_mm must be positive");
  SHERD_CHECK_INPUT(std::isfinite(falloff) && falloff >= 0 && falloff <= 4, "radiometry: falloff must be in [0, 4]");
  SHERD_CHECK_INPUT(std::isfinite(exposure_us) && exposure_us > 0 && std::isfinite(gain) && gain > 0,
                    "radiometry: exposure_us and gain must be positive");
}

void Calibration::Check() const {
  SHERD_CHECK_INPUT(!cameras.empty(), "calibration has no cameras");
  for (const auto& c : cameras) c.intrinsics.Check(), c.radiometry.Check();
  projector.Check();
  SHERD_CHECK_INPUT(steps_per_turn > 0, "turntable steps_per_turn must be positive");
  SHERD_CHECK_INPUT(direction == 1 || direction == -1, "turntable direction must be +1 or -1");
}

Calibration ParseCalibration(const std::string& text, const std::string& name) {
  json j = ParseJsonText(text, name);  // not const: operator[] on a missing key gives null
  const std::string format = Get<std::string>(j, "format", name);
  SHERD_CHECK_INPUT(format == "sherd-calibration/1", name, ": format is '", format,
                    "', expected 'sherd-calibration/1'");
  if (j.contains("units"))
    SHERD_CHECK_INPUT(j["units"] == "mm", name, ": units must be \"mm\"");
  Calibration cal;
  const json& cams = j["cameras"];
  SHERD_CHECK_INPUT(cams.is_array() && !cams.empty(), name, ": 'cameras' must be a non-empty array");
  const json& proj = j["projector"];
  const json& tt = j["turntable"];
  cal.projector = GetIntrinsics(proj, name + ": projector");
  const auto cfp = Get<json>(proj, "camera_from_projector", name + ": projector");
  const auto cft = Get<json>(tt, "camera_from_turntable", name + ": turntable");
  SHERD_CHECK_INPUT(cfp.is_array() && cfp.size() == cams.size(), name,
                    ": projector.camera_from_projector needs one transform per camera");
  SHERD_CHECK_INPUT(cft.is_array() && cft.size() == cams.size(), name,
                    ": turntable.camera_from_turntable needs one transform per camera");
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const std::string where = Cat(name, ": cameras[", i, "]");
    CameraCalibration c;
    c.name = cams[i].value("name", Cat("cam", i));
    c.intrinsics = GetIntrinsics(cams[i], where);
    c.reprojection_rms_px = cams[i].value("reprojection_rms_px", 0.0);
    if (cams[i].contains("radiometry")) c.radiometry = GetRadiometry(cams[i]["radiometry"], where + ".radiometry");
    c.camera_from_projector = TransformFromJson(cfp[i], Cat(name, ": projector.camera_from_projector[", i, "]"));
    c.camera_from_turntable = TransformFromJson(cft[i], Cat(name, ": turntable.camera_from_turntable[", i, "]"));
    cal.cameras.push_back(c);
  }
  cal.steps_per_turn = Get<long>(tt, "steps_per_turn", name + ": turntable");
  cal.direction = Get<int>(tt, "direction", name + ": turntable");
  if (j.contains("record")) cal.record = j["record"];
  try {
    cal.Check();
  } catch (const InputError& e) {
    throw InputError(Cat(name, ": ", e.what()));
  }
  return cal;
}

Calibration ReadCalibration(const std::filesystem::path& path) {
  const auto bytes = ReadFileBytes(path);
  return ParseCalibration(std::string(bytes.begin(), bytes.end()), path.string());
}

std::string SerializeCalibration(const Calibration& cal) {
  cal.Check();
  json cams = json::array(), cfp = json::array(), cft = json::array();
  for (const auto& c : cal.cameras) {
    json jc = PutIntrinsics(c.intrinsics);
    jc["name"] = c.name;
    jc["reprojection_rms_px"] = c.reprojection_rms_px;
    if (c.radiometry.Known()) jc["radiometry"] = PutRadiometry(c.radiometry);
    cams.push_back(jc);
    cfp.push_back(TransformToJson(c.camera_from_projector));
    cft.push_back(TransformToJson(c.camera_from_turntable));
  }
  json proj = PutIntrinsics(cal.projector);
  proj["camera_from_projector"] = cfp;
  json j = {{"format", "sherd-calibration/1"}, {"units", "mm"}, {"cameras", cams}, {"projector", proj},
            {"turntable", {{"camera_from_turntable", cft}, {"steps_per_turn", cal.steps_per_turn},
                           {"direction", cal.direction}}}};
  if (!cal.record.is_null()) j["record"] = cal.record;
  return j.dump(2) + "\n";
}

void WriteCalibration(const std::filesystem::path& path, const Calibration& cal) {
  WriteFileAtomically(path, SerializeCalibration(cal));
}

PinholeCamera ImportOpenCvIntrinsics(const std::filesystem::path& path) {
  cv::FileStorage fs;
  try {
    fs.open(path.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(Cat(path.string(), ": not an OpenCV FileStorage file: ", e.msg));
  }
  SHERD_CHECK_INPUT(fs.isOpened(), path.string(), ": cannot open as an OpenCV FileStorage file");
  cv::Mat K, D;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  SHERD_CHECK_INPUT(K.rows == 3 && K.cols == 3, path.string(), ": camera_matrix must be 3x3");
  K.convertTo(K, CV_64F);
  PinholeCamera c;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  if (!D.empty()) {
    D.convertTo(D, CV_64F);
    D = D.reshape(1, 1);
    c.distortion.assign(D.ptr<double>(), D.ptr<double>() + D.cols);
  }
  int w = 0, h = 0;
  fs["image_width"] >> w;
  fs["image_height"] >> h;
  c.width = w;
  c.height = h;
  try {
    c.Check();
  } catch (const InputError& e) {
    throw InputError(Cat(path.string(), ": ", e.what()));
  }
  return c;
}

}  // namespace sherd
