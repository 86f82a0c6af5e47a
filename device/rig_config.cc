// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/rig_config.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <toml.hpp>

#include <tbb/info.h>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "drivers/sim/sim_rig.h"

namespace sherd {

using nlohmann::json;

namespace {

constexpr const char* kDefaultToml = R"(# Sherd rig configuration: the virtual rig (`sherd-scan ... --rig sim`).
# Copy this file, edit it and pass it as `--rig FILE.toml`. Lengths in mm, angles in degrees.
name = "virtual rig"
# calibration = "calibration.json"   # relative to this file; the virtual rig knows its own

[camera]
backend = "sim"        # sim | v4l2 | libcamera (CSI cameras behind an ISP)
# device = "/dev/video0"   # v4l2: the capture node (`sherd-scan devices` lists them)
# id = "..."               # libcamera: the camera's id (`sherd-scan devices`); empty: the first
# pixel_format = "GREY"    # v4l2: empty picks the best of Y16 GREY YUYV UYVY RGB3 BGR3 MJPG;
#                          # libcamera: R8 YUYV UYVY BGR888 RGB888 MJPEG NV12 NV21 YUV420
fps = 60
exposure_us = 16000    # per pattern; at most 1e6 / fps
gain = 1.0
# colour = false       # a colour camera: keep the white and black frames' colour, the points' hue

[projector]
backend = "sim"        # sim | kms (an HDMI projector on the board's display output) | dlpc350
# connector = "HDMI-A-1"   # kms: the output (`sherd-scan devices` lists them); card, width, height too
# usb_bus = 1              # dlpc350: which LightCrafter, when several are plugged in
# usb_address = 4          # (`sherd-scan devices` lists them); unset: the first found

[turntable]
backend = "sim"        # sim | gpio
# gpio_chip = "gpiochip0"   # gpio: the chip, and the lines of the stepper driver and the home switch
# step_line = 17
# dir_line = 27
# enable_line = 22          # -1 (the default): not wired
# home_line = 23
# microstep_lines = [5, 6, 7]   # MS1..MS3, set for `microstepping` on `driver` (a4988 | drv8825 | tmc2208)
# pulse_us = 0.0            # STEP high time; 0: half the step period
# home_tolerance_steps = 0  # how far from home the switch may be seen; 0: 1 % of a turn
steps_per_rev = 200    # full steps per motor turn
microstepping = 16
gear_ratio = 9.0       # motor turns per platter turn
speed_deg_s = 60.0
accel_deg_s2 = 120.0
settle_ms = 150.0
home_timeout_s = 120.0

[patterns]
sequence = "gray+phase"   # | complementary-gray+phase | gray | multi-frequency (docs/structured-light.md)
phase_steps = 16       # >= 4
phase_period_px = 8.0
gray_cell_log2 = 1
rows = false           # also code projector rows (epipolar check)
# periods_px = [1280.0, 160.0, 20.0, 8.0]   # multi-frequency: coarsest first; [20.25, 18.0, 16.0] unwraps by beats
# steps = [8, 8, 8, 14]                     # and the phase steps of each

[scan]
views = 24             # or step_deg = 15.0
start_deg = 0.0
retries = 2            # per view, for timeouts, dropped or corrupt frames and stalls

[processing]
crop_above_platter_mm = 1.0   # negative keeps the platter
threads = 0                   # cores the scan's processing may use; 0: all

# Outlier removal after each view, in order: statistical | radius | components | kmeans
# (docs/rig-config.md). Groups of fewer than min_size points not within radius_mm of the
# rest go: the scattered outliers and small floating clusters, not the sparse parts of the
# surface a statistical filter also takes.
[[denoise]]
method = "components"
radius_mm = 1.5
min_size = 50

# The virtual world: the object on the platter and the simulated optics and faults.
[sim]
object = "builtin:amphora"
)";

// TOML to JSON, noting the line of every dotted key path ("turntable.speed_deg_s",
// "denoise[1].k") for the messages.
json ToJson(const toml::value& v, const std::string& path, std::map<std::string, int>* lines) {
  const int line = int(v.location().line());
  if (line > 0) (*lines)[path] = line;
  switch (v.type()) {
    case toml::value_t::boolean: return v.as_boolean();
    case toml::value_t::integer: return v.as_integer();
    case toml::value_t::floating: return v.as_floating();
    case toml::value_t::string: return v.as_string().str;
    case toml::value_t::array: {
      json a = json::array();
      int i = 0;
      for (const auto& e : v.as_array()) a.push_back(ToJson(e, Cat(path, "[", i++, "]"), lines));
      return a;
    }
    case toml::value_t::table: {
      json t = json::object();
      for (const auto& [k, e] : v.as_table()) t[k] = ToJson(e, path.empty() ? k : path + "." + k, lines);
      return t;
    }
    default:
      throw ConfigKeyError(path, Cat(path, ": dates and times are not rig settings"));
  }
}

// One table of the configuration: typed reads that name the key, and a check that no
// key was left unread (a misspelt key is an error, not a silent default).
class Section {
 public:
  Section(const json& parent, std::string path) : path_(std::move(path)) {
    const json* j = &parent;
    if (!path_.empty()) {
      const auto leaf = path_.substr(path_.rfind('.') + 1);
      j = parent.contains(leaf) ? &parent.at(leaf) : &empty_;
    }
    if (!j->is_object()) throw ConfigKeyError(path_, Cat(path_, ": must be a table"));
    j_ = j;
  }
  const json& json_value() const { return *j_; }
  std::string Key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }

  template <typename T>
  void Get(const std::string& key, T* out) {
    seen_.insert(key);
    if (!j_->contains(key)) return;
    const json& v = j_->at(key);
    bool ok;
    if constexpr (std::is_same_v<T, bool>)
      ok = v.is_boolean();
    else if constexpr (std::is_integral_v<T>)
      ok = v.is_number_integer();
    else if constexpr (std::is_floating_point_v<T>)
      ok = v.is_number();
    else if constexpr (std::is_same_v<T, std::vector<int>>)
      ok = v.is_array() && std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number_integer(); });
    else if constexpr (std::is_same_v<T, std::vector<double>>)
      ok = v.is_array() && std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number(); });
    else
      ok = v.is_string();
    if (!ok) throw ConfigKeyError(Key(key), Cat(Key(key), ": expected ", Expected<T>(), ", got ", v.dump()));
    *out = v.get<T>();
  }
  void Skip(const std::string& key) { seen_.insert(key); }
  // A backend's key (drivers/devices.h), typed as its schema says, copied into `out`.
  void Get(const BackendKey& key, nlohmann::json* out) {
    if (!j_->contains(key.name)) return seen_.insert(key.name), void();
    using T = BackendKey::Type;
    auto copy = [&](auto value) {
      Get(key.name, &value);
      (*out)[key.name] = value;
    };
    switch (key.type) {
      case T::kInteger: return copy(0L);
      case T::kNumber: return copy(0.0);
      case T::kBool: return copy(false);
      case T::kString: return copy(std::string());
      case T::kIntegerList: return copy(std::vector<int>());
    }
  }
  void Done() const {
    for (const auto& [k, v] : j_->items()) {
      if (seen_.count(k)) continue;
      std::string list;
      for (const auto& s : seen_) list += " " + s;
      throw ConfigKeyError(Key(k), Cat(Key(k), ": unknown key; ", path_.empty() ? "top level" : "[" + path_ + "]",
                                       " takes:", list));
    }
  }
  // A semantic check of the whole table, blamed on `key` (or the table).
  template <typename F>
  void Check(const std::string& key, F&& f) const {
    try {
      f();
    } catch (const ConfigKeyError&) {
      throw;
    } catch (const InputError& e) {
      const std::string k = key.empty() ? path_ : Key(key);
      throw ConfigKeyError(k, Cat(k.empty() ? "" : k + ": ", e.what()));
    }
  }

 private:
  template <typename T>
  static const char* Expected() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    if constexpr (std::is_integral_v<T>) return "an integer";
    if constexpr (std::is_floating_point_v<T>) return "a number";
    if constexpr (std::is_same_v<T, std::vector<int>>) return "a list of integers";
    if constexpr (std::is_same_v<T, std::vector<double>>) return "a list of numbers";
    return "a string";
  }
  static inline const json empty_ = json::object();
  std::string path_;
  const json* j_ = nullptr;
  std::set<std::string> seen_;
};

bool Known(const std::vector<std::string>& list, const std::string& name) {
  return std::find(list.begin(), list.end(), name) != list.end();
}

}  // namespace

long TurntableSettings::StepsPerTurn() const { return std::lround(steps_per_rev * double(microstepping) * gear_ratio); }

void TurntableSettings::Check() const {
  SHERD_CHECK_INPUT(steps_per_rev > 0 && microstepping > 0 && gear_ratio > 0,
                    "steps_per_rev, microstepping and gear_ratio must be positive");
  SHERD_CHECK_INPUT(std::abs(steps_per_rev * double(microstepping) * gear_ratio - double(StepsPerTurn())) < 1e-6,
                    "steps_per_rev x microstepping x gear_ratio must be a whole number of steps per platter turn");
  SHERD_CHECK_INPUT(speed_deg_s > 0 && accel_deg_s2 > 0, "speed and acceleration must be positive");
  SHERD_CHECK_INPUT(settle_ms >= 0 && home_timeout_s > 0, "settle time must be >= 0 and the home timeout positive");
}

namespace {

// The keys of `all` that the backend `name` declared.
json KeysOf(const json& all, const std::map<std::string, BackendSchema>& schemas, const std::string& name) {
  json out = json::object();
  const auto it = schemas.find(name);
  if (it == schemas.end()) return out;
  for (const auto& k : it->second.keys)
    if (all.contains(k.name)) out[k.name] = all[k.name];
  return out;
}

}  // namespace

json RigConfig::BackendParams() const {
  json motion = {{"steps_per_turn", turntable.StepsPerTurn()},
                 {"microstepping", turntable.microstepping},
                 {"speed_deg_s", turntable.speed_deg_s},
                 {"accel_deg_s2", turntable.accel_deg_s2},
                 {"settle_ms", turntable.settle_ms}};
  if (!IsVirtual()) {
    json t = KeysOf(turntable_keys, TurntableSchemas(), turntable_backend);
    t.update(motion);
    return {{"camera", KeysOf(camera_keys, CameraSchemas(), camera_backend)},
            {"projector", KeysOf(projector_keys, ProjectorSchemas(), projector_backend)},
            {"turntable", t}};
  }
  json p = sim;
  json& t = p["turntable"];
  if (!t.is_object()) t = json::object();
  motion.erase("microstepping");
  t.update(motion);
  return p;
}

void RigConfig::Check() const {
  SHERD_CHECK_INPUT(Known(CameraBackends(), camera_backend), "camera backend '", camera_backend, "' is not built");
  SHERD_CHECK_INPUT(Known(ProjectorBackends(), projector_backend), "projector backend '", projector_backend,
                    "' is not built");
  SHERD_CHECK_INPUT(Known(TurntableBackends(), turntable_backend), "turntable backend '", turntable_backend,
                    "' is not built");
  SHERD_CHECK_INPUT(IsVirtual() == (projector_backend == "sim") && IsVirtual() == (turntable_backend == "sim"),
                    "the virtual rig's backends (sim) cannot be mixed with real ones");
  SHERD_CHECK_INPUT(IsVirtual() || !calibration.empty(), "a real rig needs a calibration file");
  camera.Check();
  turntable.Check();
  patterns.Check();
  SHERD_CHECK_INPUT(views >= 1 && views <= 3600, "views must be 1..3600");
  SHERD_CHECK_INPUT(retries >= 0 && retries <= 100, "retries must be 0..100");
  SHERD_CHECK_INPUT(threads >= 0 && threads <= 1024, "threads must be 0..1024");
  for (const auto& s : denoise) s.Check();
}

int RigConfig::Threads() const { return threads > 0 ? threads : tbb::info::default_concurrency(); }

namespace {

// Every key a built backend of the section's kind takes (so a rig file keeps its wiring
// when it is switched to the virtual rig for a test), typed by that backend.
void GetBackendKeys(Section& section, const std::map<std::string, BackendSchema>& schemas, json* out) {
  for (const auto& [name, schema] : schemas)
    for (const auto& key : schema.keys)
      if (!out->contains(key.name)) section.Get(key, out);
}

// Each real backend checks its section as it will get it, so a missing wire or a bad
// address is named with the file's line now, not when the scan opens the device.
void CheckBackendSections(const RigConfig& c, const Section& cam, const Section& proj, const Section& tt) {
  if (c.IsVirtual()) return;
  const json params = c.BackendParams();
  auto check = [&](const Section& section, const std::map<std::string, BackendSchema>& schemas,
                   const std::string& backend, const char* kind) {
    const auto it = schemas.find(backend);
    if (it == schemas.end() || !it->second.check) return;
    section.Check("", [&] {
      try {
        it->second.check(params[kind]);
      } catch (const json::exception& e) {  // a type the schema did not name
        throw InputError(e.what());
      }
    });
  };
  check(cam, CameraSchemas(), c.camera_backend, "camera");
  check(proj, ProjectorSchemas(), c.projector_backend, "projector");
  check(tt, TurntableSchemas(), c.turntable_backend, "turntable");
}

}  // namespace

RigConfig RigConfigFromJson(const json& j) {
  RigConfig c;
  c.source = j;
  Section top(j, "");
  top.Get("name", &c.name);
  std::string calibration;
  top.Get("calibration", &calibration);
  c.calibration = calibration;

  Section cam(j, "camera");
  cam.Get("backend", &c.camera_backend);
  cam.Get("fps", &c.camera.fps);
  cam.Get("exposure_us", &c.camera.exposure_us);
  cam.Get("gain", &c.camera.gain);
  cam.Get("colour", &c.camera.colour);
  cam.Get("width", &c.camera.width);
  cam.Get("height", &c.camera.height);
  GetBackendKeys(cam, CameraSchemas(), &c.camera_keys);
  cam.Done();
  cam.Check("", [&] {
    c.camera.Check();
    SHERD_CHECK_INPUT(c.camera.exposure_us <= 1e6 / c.camera.fps, "exposure_us ", c.camera.exposure_us,
                      " does not fit in a frame at ", c.camera.fps, " fps");
  });
  cam.Check("backend", [&] {
    SHERD_CHECK_INPUT(Known(CameraBackends(), c.camera_backend), "'", c.camera_backend, "' is not built");
  });

  Section proj(j, "projector");
  proj.Get("backend", &c.projector_backend);
  GetBackendKeys(proj, ProjectorSchemas(), &c.projector_keys);
  proj.Done();

  Section tt(j, "turntable");
  auto& t = c.turntable;
  tt.Get("backend", &c.turntable_backend);
  GetBackendKeys(tt, TurntableSchemas(), &c.turntable_keys);
  tt.Get("steps_per_rev", &t.steps_per_rev);
  tt.Get("microstepping", &t.microstepping);
  tt.Get("gear_ratio", &t.gear_ratio);
  tt.Get("speed_deg_s", &t.speed_deg_s);
  tt.Get("accel_deg_s2", &t.accel_deg_s2);
  tt.Get("settle_ms", &t.settle_ms);
  tt.Get("home_timeout_s", &t.home_timeout_s);
  tt.Done();
  tt.Check("", [&] { t.Check(); });

  Section pat(j, "patterns");
  std::string kind = SequenceOptions::KindName(c.patterns.kind);
  pat.Get("sequence", &kind);
  pat.Check("sequence", [&] { c.patterns.kind = SequenceOptions::KindFromName(kind); });
  pat.Get("phase_steps", &c.patterns.gray_phase.phase_steps);
  pat.Get("phase_period_px", &c.patterns.gray_phase.phase_period_px);
  pat.Get("gray_cell_log2", &c.patterns.gray_phase.gray_cell_log2);
  pat.Get("rows", &c.patterns.gray_phase.rows);
  pat.Get("periods_px", &c.patterns.periods_px);
  pat.Get("steps", &c.patterns.steps);
  pat.Done();
  pat.Check("", [&] { c.patterns.Check(); });

  Section scan(j, "scan");
  double step_deg = 0;
  scan.Get("views", &c.views);
  scan.Get("step_deg", &step_deg);
  scan.Get("start_deg", &c.start_deg);
  scan.Get("retries", &c.retries);
  scan.Done();
  if (scan.json_value().contains("step_deg")) {
    scan.Check("step_deg", [&] {
      SHERD_CHECK_INPUT(!scan.json_value().contains("views"), "give views or step_deg, not both");
      SHERD_CHECK_INPUT(step_deg > 0 && step_deg <= 360, "must be in (0, 360]");
      const double n = 360.0 / step_deg;
      SHERD_CHECK_INPUT(std::abs(n - std::round(n)) < 1e-6, step_deg, " does not divide the turn into whole views");
      c.views = int(std::lround(n));
    });
  }
  scan.Check("views", [&] { SHERD_CHECK_INPUT(c.views >= 1 && c.views <= 3600, "must be 1..3600"); });
  scan.Check("retries", [&] { SHERD_CHECK_INPUT(c.retries >= 0 && c.retries <= 100, "must be 0..100"); });

  Section proc(j, "processing");
  proc.Get("crop_above_platter_mm", &c.crop_above_platter_mm);
  proc.Get("threads", &c.threads);
  proc.Check("threads", [&] { SHERD_CHECK_INPUT(c.threads >= 0 && c.threads <= 1024, "must be 0..1024"); });
  proc.Done();

  top.Skip("denoise");
  if (j.contains("denoise")) {
    const json& d = j["denoise"];
    if (!d.is_array()) throw ConfigKeyError("denoise", "denoise: must be an array of tables ([[denoise]])");
    for (std::size_t i = 0; i < d.size(); ++i) c.denoise.push_back(DenoiseStepFromJson(d[i], Cat("denoise[", i, "]")));
  }

  top.Skip("sim");
  if (j.contains("sim")) {
    if (!j["sim"].is_object()) throw ConfigKeyError("sim", "sim: must be a table");
    c.sim = j["sim"];
    try {  // validated now, so a mistake is reported with its line rather than mid-scan
      (void)sim::WorldConfig::FromJson(c.BackendParams());
    } catch (const ConfigKeyError& e) {
      std::string what = e.what();
      const std::string prefix = "sim rig config: ";
      if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
      throw ConfigKeyError("sim." + e.key(), Cat("sim.", e.key(), ": ", what));
    } catch (const InputError& e) {
      throw ConfigKeyError("sim", Cat("sim: ", e.what()));
    }
  }
  top.Skip("camera");
  top.Skip("projector");
  top.Skip("turntable");
  top.Skip("patterns");
  top.Skip("scan");
  top.Skip("processing");
  top.Done();
  top.Check("", [&] { c.Check(); });
  CheckBackendSections(c, cam, proj, tt);
  return c;
}

const char* DefaultRigToml() { return kDefaultToml; }

RigConfig ParseRigToml(const std::string& text, const std::string& name) {
  toml::value v;
  try {
    std::istringstream in(text);
    v = toml::parse(in, name);
  } catch (const toml::exception& e) {
    throw InputError(Cat(name, ":", e.location().line(), ": not valid TOML: ", e.what()));
  }
  std::map<std::string, int> lines;
  try {
    const json j = ToJson(v, "", &lines);
    return RigConfigFromJson(j);
  } catch (const ConfigKeyError& e) {
    // The line of the key, else of the nearest enclosing table that has one.
    std::string key = e.key();
    while (!key.empty() && !lines.count(key)) {
      const auto cut = key.find_last_of(".[");
      key = cut == std::string::npos ? "" : key.substr(0, cut);
    }
    if (key.empty() || !lines.count(key)) throw InputError(Cat(name, ": ", e.what()));
    throw InputError(Cat(name, ":", lines[key], ": ", e.what()));
  }
}

RigConfig DefaultRigConfig() { return ParseRigToml(kDefaultToml, "the default rig (sim)"); }

RigConfig LoadRigConfig(const std::string& rig) {
  if (rig == "sim") return DefaultRigConfig();
  const std::filesystem::path file(rig);
  SHERD_CHECK_INPUT(std::filesystem::is_regular_file(file), "--rig ", rig,
                    ": neither 'sim' nor a rig configuration file (TOML)");
  const auto bytes = ReadFileBytes(file);
  RigConfig c = ParseRigToml(std::string(bytes.begin(), bytes.end()), file.string());
  c.file = file;
  if (!c.calibration.empty() && c.calibration.is_relative()) c.calibration = file.parent_path() / c.calibration;
  SHERD_CHECK_INPUT(c.calibration.empty() || std::filesystem::is_regular_file(c.calibration), file.string(),
                    ": calibration file ", c.calibration.string(), " does not exist");
  return c;
}

}  // namespace sherd
