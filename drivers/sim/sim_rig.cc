// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/sim/sim_rig.h"

#include "common/sim/as_built.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <set>

namespace sherd::sim {
namespace {

using nlohmann::json;

void OnlyKeys(const json& j, const std::string& where, std::initializer_list<const char*> keys) {
  SHERD_CHECK_INPUT(j.is_object(), "sim rig config: '", where, "' must be an object");
  const std::set<std::string> allowed(keys.begin(), keys.end());
  for (const auto& [k, v] : j.items()) {
    if (allowed.count(k)) continue;
    std::string list;
    for (const auto* a : keys) list += Cat(" ", a);
    const std::string path = where.empty() ? k : where + "." + k;
    throw ConfigKeyError(path, Cat("sim rig config: unknown key '", path, "'; allowed:", list));
  }
}

template <typename T>
void Take(const json& j, const char* key, const std::string& where, T* out) {
  if (!j.contains(key)) return;
  try {
    *out = j.at(key).get<T>();
  } catch (const json::exception&) {
    const std::string path = where.empty() ? std::string(key) : where + "." + key;
    throw ConfigKeyError(path, Cat("sim rig config: '", path, "' has the wrong type (", j.at(key).type_name(), ")"));
  }
}


// The design is what the keys describe; an as-built seed then draws the truth from it.
// [sim.light]: every key a number, each named in the error of an unknown one.
void TakeLight(const json& j, LightTransport* l) {
  using L = LightTransport;
  static const std::pair<const char*, double L::*> keys[] = {
      {"interreflection", &L::interreflection},       {"subsurface_mm", &L::subsurface_mm},
      {"subsurface_share", &L::subsurface_share},     {"specular", &L::specular},
      {"shininess", &L::shininess},                   {"camera_aperture_mm", &L::camera_aperture_mm},
      {"camera_focus_mm", &L::camera_focus_mm},       {"projector_aperture_mm", &L::projector_aperture_mm},
      {"projector_focus_mm", &L::projector_focus_mm}};
  SHERD_CHECK_INPUT(j.is_object(), "sim rig config: 'light' must be an object");
  for (const auto& item : j.items()) {
    const std::string& k = item.key();  // a named key: Clang 14 cannot capture a structured binding
    const auto* it = std::find_if(std::begin(keys), std::end(keys), [&](const auto& e) { return k == e.first; });
    SHERD_CHECK_INPUT(it != std::end(keys), "sim rig config: unknown key 'light.", k,
                      "' (interreflection, subsurface_mm, subsurface_share, specular, shininess, camera_aperture_mm, "
                      "camera_focus_mm, projector_aperture_mm, projector_focus_mm)");
    Take(j, it->first, "light", &(l->*(it->second)));
  }
}

void TakeAsBuilt(const json& j, WorldConfig* c) {
  c->nominal = c->rig;
  std::uint64_t seed = 0;
  Take(j, "as_built_seed", "", &seed);
  if (j.contains("as_built_seed")) {
    c->as_built_seed = seed;
    const AsBuiltRig drawn = DrawAsBuilt(c->nominal, seed);
    c->rig = drawn.rig;
    c->steps_factor = drawn.steps_factor;
    c->direction = drawn.direction;
  }
  if (!j.contains("as_built")) return;
  const json& a = j["as_built"];
  OnlyKeys(a, "as_built", {"steps_factor", "direction"});
  Take(a, "steps_factor", "as_built", &c->steps_factor);
  Take(a, "direction", "as_built", &c->direction);
}

}  // namespace

void WorldConfig::Check() const {
  layout.Check();
  rig.Check();
  nominal.Check();
  SHERD_CHECK_INPUT(steps_per_turn > 0, "sim turntable: steps_per_turn must be positive");
  SHERD_CHECK_INPUT(steps_factor == 1 || steps_factor == 2 || steps_factor == 0.5,
                    "sim as_built.steps_factor must be 1, 2 or 0.5");
  SHERD_CHECK_INPUT(direction == 1 || direction == -1, "sim as_built.direction must be 1 or -1");
  SHERD_CHECK_INPUT(speed_deg_s > 0 && accel_deg_s2 > 0, "sim turntable: speed and acceleration must be positive");
  SHERD_CHECK_INPUT(settle_ms >= 0, "sim turntable: settle time must be >= 0");
}

WorldConfig WorldConfig::FromJson(const json& j) {
  WorldConfig c;
  if (j.is_null()) return c;
  OnlyKeys(j, "", {"object", "platter", "seed", "ambient", "layout", "camera", "projector", "turntable", "faults",
                   "as_built_seed", "as_built", "light"});
  Take(j, "object", "", &c.object);
  Take(j, "platter", "", &c.scene.platter);
  if (j.contains("layout")) {
    const json& l = j["layout"];
    OnlyKeys(l, "layout", {"standoff_mm", "triangulation_deg", "elevation_deg", "aim_height_mm"});
    Take(l, "standoff_mm", "layout", &c.layout.standoff_mm);
    Take(l, "triangulation_deg", "layout", &c.layout.triangulation_deg);
    Take(l, "elevation_deg", "layout", &c.layout.elevation_deg);
    Take(l, "aim_height_mm", "layout", &c.layout.aim_height_mm);
  }
  c.rig = VirtualRigModel::Default(c.layout);
  Take(j, "seed", "", &c.rig.seed);
  Take(j, "ambient", "", &c.rig.ambient);
  if (j.contains("camera")) {
    const json& k = j["camera"];
    OnlyKeys(k, "camera", {"read_noise_dn", "full_well_e", "bits", "gamma", "defocus_px", "supersampling",
                           "exposure", "distortion"});
    auto& s = c.rig.sensor;
    Take(k, "read_noise_dn", "camera", &s.read_noise_dn);
    Take(k, "full_well_e", "camera", &s.full_well_e);
    Take(k, "bits", "camera", &s.bits);
    Take(k, "gamma", "camera", &s.gamma);
    Take(k, "defocus_px", "camera", &s.defocus_px);
    Take(k, "supersampling", "camera", &s.supersampling);
    Take(k, "exposure", "camera", &s.exposure);
    Take(k, "distortion", "camera", &c.rig.camera.distortion);
  }
  if (j.contains("projector")) {
    const json& p = j["projector"];
    OnlyKeys(p, "projector", {"gain", "gamma", "black_level", "defocus_px", "falloff_mm", "distortion"});
    Take(p, "gain", "projector", &c.rig.projector.gain);
    Take(p, "gamma", "projector", &c.rig.projector.gamma);
    Take(p, "black_level", "projector", &c.rig.projector.black_level);
    Take(p, "defocus_px", "projector", &c.rig.projector.defocus_px);
    Take(p, "falloff_mm", "projector", &c.rig.projector.falloff_mm);
    Take(p, "distortion", "projector", &c.rig.projector.intrinsics.distortion);
  }
  if (j.contains("light")) TakeLight(j["light"], &c.rig.light);
  if (j.contains("turntable")) {
    const json& t = j["turntable"];
    OnlyKeys(t, "turntable", {"steps_per_turn", "speed_deg_s", "accel_deg_s2", "settle_ms", "dir_invert"});
    Take(t, "steps_per_turn", "turntable", &c.steps_per_turn);
    Take(t, "dir_invert", "turntable", &c.dir_invert);
    Take(t, "speed_deg_s", "turntable", &c.speed_deg_s);
    Take(t, "accel_deg_s2", "turntable", &c.accel_deg_s2);
    Take(t, "settle_ms", "turntable", &c.settle_ms);
  }
  if (j.contains("faults")) {
    const json& f = j["faults"];
    OnlyKeys(f, "faults", {"camera_timeout_at_frame", "camera_disconnect_at_frame", "corrupt_frame_at",
                           "turntable_stall_at_move", "home_not_found", "board_unseen"});
    Take(f, "camera_timeout_at_frame", "faults", &c.faults.camera_timeout_at_frame);
    Take(f, "camera_disconnect_at_frame", "faults", &c.faults.camera_disconnect_at_frame);
    Take(f, "corrupt_frame_at", "faults", &c.faults.corrupt_frame_at);
    Take(f, "turntable_stall_at_move", "faults", &c.faults.turntable_stall_at_move);
    Take(f, "home_not_found", "faults", &c.faults.home_not_found);
    Take(f, "board_unseen", "faults", &c.faults.board_unseen);
  }
  TakeAsBuilt(j, &c);
  c.Check();
  return c;
}

Calibration World::NominalCalibration() const {
  Calibration c = config_.nominal.TrueCalibration();
  c.steps_per_turn = config_.steps_per_turn;
  c.direction = +1;
  return c;
}

Calibration World::TrueCalibration() const {
  Calibration c = config_.rig.TrueCalibration();
  c.steps_per_turn = std::lround(config_.TrueStepsPerTurn());
  c.direction = config_.TrueDirection();
  return c;
}

World::World(WorldConfig config) : config_(std::move(config)) {
  config_.Check();
  CheckObjectSpec(config_.object);
  const auto& p = config_.rig.projector.intrinsics;
  black_ = PreparePattern(cv::Mat(p.height, p.width, CV_8U, cv::Scalar(0)), config_.rig.projector);
}

void World::SetAngle(double a) {
  std::lock_guard lock(mutex_);
  a = std::fmod(a, 2 * std::numbers::pi);
  if (a < 0) a += 2 * std::numbers::pi;
  angle_ = a;
}

double World::angle() const {
  std::lock_guard lock(mutex_);
  return angle_;
}

Rigid3d World::CameraFromObject() const {
  std::lock_guard lock(mutex_);
  return config_.rig.camera_from_turntable * RotZ(angle_);
}

void World::SetPatterns(const std::vector<cv::Mat>& patterns) {
  std::vector<cv::Mat> emitted;
  emitted.reserve(patterns.size());
  for (std::size_t i = 0; i < patterns.size(); ++i) {
    try {
      emitted.push_back(PreparePattern(patterns[i], config_.rig.projector));
    } catch (const InputError& e) {
      throw InputError(Cat("projector sim0: pattern ", i, ": ", e.what()));
    }
  }
  std::lock_guard lock(mutex_);
  emitted_ = std::move(emitted);
  shown_ = -1;
  sequence_ = false;
}

int World::PatternCount() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(emitted_.size());
}

void World::ShowPattern(int k) {
  std::lock_guard lock(mutex_);
  if (k < -1 || k >= static_cast<int>(emitted_.size()))
    throw DeviceFault("projector sim0", FaultKind::kNotConfigured,
                      Cat("pattern ", k, " does not exist (", emitted_.size(), " uploaded)"));
  shown_ = k;
  sequence_ = false;
}

void World::StartSequence() {
  std::lock_guard lock(mutex_);
  if (emitted_.empty()) throw DeviceFault("projector sim0", FaultKind::kNotConfigured, "no patterns uploaded");
  sequence_ = true;
  sequence_next_ = 0;
}

void World::StopSequence() {
  std::lock_guard lock(mutex_);
  sequence_ = false;
  shown_ = -1;
}

const ObjectScene& World::SceneLocked() const {
  if (!scene_) scene_.emplace(MakeObjectScene(config_.object, config_.scene));
  return *scene_;
}

const ObjectScene& World::scene() const {
  std::lock_guard lock(mutex_);
  return SceneLocked();
}

void World::SetBoardLocked(const BoardSpec& board, const Rigid3d& pose, bool held) {
  board.Check();
  if (config_.faults.board_unseen) return;  // held out of the camera's view
  if (!board_ || board_->spec.ToJson() != board.ToJson()) {
    const cv::Mat img = board.Print(48);
    auto print = std::make_shared<PrintedImage>();
    print->width = img.cols;
    print->height = img.rows;
    print->values.assign(img.datastart, img.dataend);
    board_ = Board{board, std::move(print)};
  }
  board_->pose = pose;
  board_->held = held;
  trace_.reset();
}

void World::HoldBoard(const BoardSpec& board, const Rigid3d& camera_from_board) {
  std::lock_guard lock(mutex_);
  SetBoardLocked(board, camera_from_board, true);
}

void World::LayBoard(const BoardSpec& board, const Rigid3d& object_from_board) {
  std::lock_guard lock(mutex_);
  SetBoardLocked(board, object_from_board, false);
}

void World::RemoveBoard() {
  std::lock_guard lock(mutex_);
  board_.reset();
  trace_.reset();
}

void World::SetRoomLight(double ambient) {
  std::lock_guard lock(mutex_);
  room_light_ = ambient;
}

// The empty platter and the board: a print on a white card (the board's white_albedo, ink 0.04).
Scene World::BoardSceneLocked() const {
  Scene scene;
  AddPlatter(config_.scene, &scene);
  const BoardSpec& b = board_->spec;
  const Rigid3d object_from_board =
      board_->held ? (config_.rig.camera_from_turntable * RotZ(angle_)).inverse() * board_->pose : board_->pose;
  Rigid3d board_from_rect = Rigid3d::Identity();
  board_from_rect.translation() = Eigen::Vector3d(b.width_mm() / 2, b.height_mm() / 2, 0);
  Material card;
  card.albedo = b.white_albedo;
  card.checker_albedo = 0.04;
  card.print = board_->print;
  card.label = SurfaceLabel::kBoard;
  scene.AddRectangle(object_from_board * board_from_rect, b.width_mm() / 2, b.height_mm() / 2, card);
  scene.Commit();
  return scene;
}

const ViewTrace& World::TraceLocked() {
  if (!trace_ || trace_angle_ != angle_) {
    const Rigid3d camera_from_object = config_.rig.camera_from_turntable * RotZ(angle_);
    if (board_) {
      // A print's edges are the signal: each pixel integrates them over its area (then one
      // sample per pixel carries that into every frame).
      VirtualRigModel rig = config_.rig;
      rig.sensor.supersampling = std::max(rig.sensor.supersampling, 3);
      trace_.emplace(CollapseSamples(TraceView(BoardSceneLocked(), rig, camera_from_object)));
    } else {
      trace_.emplace(TraceView(SceneLocked().scene, config_.rig, camera_from_object));
    }
    trace_angle_ = angle_;
    repeats_.assign(emitted_.size() + 1, 0);
  }
  return *trace_;
}

const ViewTrace& World::Trace() {
  std::lock_guard lock(mutex_);
  return TraceLocked();
}

namespace {

// A colour camera's view of the grey frame: per channel the signal times the surface's chroma
// (one bounce of a white projector's light reflects each channel by its own albedo), clipped
// at full scale; the noise, drawn once, is shared by the channels.
cv::Mat Colourise(const cv::Mat& grey, const cv::Mat& chroma) {
  cv::Mat g, out;
  grey.convertTo(g, CV_32F);
  std::vector<cv::Mat> channels(3);
  cv::split(chroma, channels);
  for (auto& c : channels) c = c.mul(g);
  cv::merge(channels, out);
  out.convertTo(out, grey.depth() == CV_16U ? CV_16UC3 : CV_8UC3);  // saturating
  return out;
}

}  // namespace

CameraFrame World::RenderNext(double fps, double exposure_us, double exposure_scale, bool colour) {
  std::lock_guard lock(mutex_);
  const long index = frames_++;
  const auto& f = config_.faults;
  if (f.camera_disconnect_at_frame >= 0 && index >= f.camera_disconnect_at_frame)
    throw DeviceFault("camera sim0", FaultKind::kDisconnected, Cat("device vanished at frame ", index));
  if (index == f.camera_timeout_at_frame)
    throw DeviceFault("camera sim0", FaultKind::kTimeout, Cat("no frame within the timeout (frame ", index, ")"));
  int pattern = shown_;
  if (sequence_) {
    pattern = sequence_next_ < static_cast<int>(emitted_.size()) ? sequence_next_++ : -1;
    if (sequence_next_ >= static_cast<int>(emitted_.size())) sequence_ = false;
  }
  const ViewTrace& trace = TraceLocked();
  if (repeats_.size() < emitted_.size() + 1) repeats_.resize(emitted_.size() + 1, 0);
  const int slot = pattern + 1;
  // Noise keyed by (angle, pattern, repeat): the same view captured again after a
  // resume gives the same images, and repeated captures of one pattern differ.
  const std::uint64_t view_key = static_cast<std::uint64_t>(std::llround(angle_ * 1e9));
  const std::uint64_t frame_key = (static_cast<std::uint64_t>(slot) << 32) | static_cast<std::uint64_t>(repeats_[slot]++);
  CameraFrame frame;
  const VirtualRigModel* model = &config_.rig;
  VirtualRigModel scaled;
  if (exposure_scale != 1 || room_light_ >= 0) {
    scaled = config_.rig;
    scaled.sensor.exposure *= exposure_scale;
    if (room_light_ >= 0) scaled.ambient = room_light_;
    model = &scaled;
  }
  frame.image = RenderFrame(trace, pattern >= 0 ? emitted_[pattern] : black_, *model, view_key, frame_key);
  if (colour) {
    frame.colour = Colourise(frame.image, trace.chroma);
    cv::cvtColor(frame.colour, frame.image, cv::COLOR_BGR2GRAY);
  }
  frame.sequence = static_cast<std::uint64_t>(index);
  frame.timestamp_ns = clock_ns_;
  frame.exposure_us = exposure_us;
  frame.pattern_index = pattern;
  clock_ns_ += static_cast<std::int64_t>(1e9 / fps);
  if (index == f.corrupt_frame_at)  // a frame cut short by the transport
    frame.image = frame.image.rowRange(0, frame.image.rows / 2).clone();
  return frame;
}

// ---- backends -------------------------------------------------------------------------

namespace {

class SimCamera : public Camera {
 public:
  explicit SimCamera(std::shared_ptr<World> w) : world_(std::move(w)) {}
  std::string Id() const override { return "sim0"; }
  std::vector<CameraMode> Modes() const override {
    const auto& c = world_->rig().camera;
    return {{c.width, c.height, world_->rig().sensor.bits == 8 ? "GREY" : "Y16 ", 120}};
  }
  void Configure(const CameraConfig& config) override {
    config.Check();
    const auto& c = world_->rig().camera;
    if ((config.width && config.width != c.width) || (config.height && config.height != c.height))
      throw DeviceFault("camera sim0", FaultKind::kNotConfigured,
                        Cat("size ", config.width, "x", config.height, " not supported; the sensor is ", c.width, "x", c.height));
    world_->scene();  // a mesh file that cannot be read is refused here, before any frame
    config_ = config;
  }
  void Start() override { started_ = true; }
  void Stop() override { started_ = false; }
  CameraFrame Capture(std::chrono::milliseconds) override {
    if (!started_) throw DeviceFault("camera sim0", FaultKind::kNotConfigured, "Capture() before Start()");
    CameraFrame f = world_->RenderNext(config_.fps, config_.exposure_us,
                                       config_.exposure_us / World::kReferenceExposureUs * config_.gain, config_.colour);
    const auto& c = world_->rig().camera;
    if (f.image.rows != c.height || f.image.cols != c.width)
      throw DeviceFault("camera sim0", FaultKind::kCorruptFrame,
                        Cat("frame ", f.sequence, " is ", f.image.cols, "x", f.image.rows, ", expected ", c.width, "x", c.height));
    return f;
  }

 private:
  std::shared_ptr<World> world_;
  CameraConfig config_;
  bool started_ = false;
};

class SimProjector : public Projector {
 public:
  explicit SimProjector(std::shared_ptr<World> w) : world_(std::move(w)) {}
  std::string Id() const override { return "sim0"; }
  ProjectorInfo Info() const override {
    const auto& p = world_->rig().projector.intrinsics;
    return {p.width, p.height, 120, true};
  }
  void Upload(const std::vector<cv::Mat>& patterns) override { world_->SetPatterns(patterns); }
  int PatternCount() const override { return world_->PatternCount(); }
  void Show(int k) override { world_->ShowPattern(k); }
  void StartSequence(const SequenceTiming& timing) override {
    SHERD_CHECK_INPUT(timing.exposure_us > 0 && timing.period_us >= timing.exposure_us,
                      "projector sim0: exposure must be positive and not exceed the period");
    world_->StartSequence();
  }
  void Stop() override { world_->StopSequence(); }

 private:
  std::shared_ptr<World> world_;
};

class SimTurntable : public Turntable {
 public:
  explicit SimTurntable(std::shared_ptr<World> w) : world_(std::move(w)) {}
  std::string Id() const override { return "sim0"; }
  void Home(std::chrono::milliseconds timeout) override {
    if (world_->config().faults.home_not_found) {
      world_->Advance(std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count());
      throw DeviceFault("turntable sim0", FaultKind::kHomeNotFound,
                        Cat("home switch not seen within ", timeout.count(), " ms"));
    }
    world_->SetAngle(0);
    steps_ = 0;
    homed_ = true;
  }
  void MoveTo(double target) override {
    if (!homed_) throw DeviceFault("turntable sim0", FaultKind::kNotConfigured, "MoveTo() before Home()");
    const auto& c = world_->config();
    const long move = world_->moves();
    world_->CountMove();
    const double turn = 2 * std::numbers::pi;
    const long target_steps = std::lround(std::fmod(std::fmod(target, turn) + turn, turn) / turn * c.steps_per_turn);
    long delta = target_steps - (steps_ % c.steps_per_turn + c.steps_per_turn) % c.steps_per_turn;
    if (delta > c.steps_per_turn / 2) delta -= c.steps_per_turn;
    if (delta < -c.steps_per_turn / 2) delta += c.steps_per_turn;
    // Trapezoidal profile time, for the simulated clock.
    const double dist = std::abs(delta) * 360.0 / c.steps_per_turn, v = c.speed_deg_s, a = c.accel_deg_s2;
    const double t = dist < v * v / a ? 2 * std::sqrt(dist / a) : dist / v + v / a;
    world_->Advance(static_cast<std::int64_t>((t + c.settle_ms / 1000) * 1e9));
    if (move == c.faults.turntable_stall_at_move) {
      homed_ = false;  // position is lost until homed again
      throw DeviceFault("turntable sim0", FaultKind::kStall,
                        Cat("platter did not reach ", target / std::numbers::pi * 180, " deg (move ", move, ")"));
    }
    steps_ += delta;
    // The angle from the step count modulo a turn of the motor as built, so a position
    // reached by either way round is the same number to the last bit.
    const double true_steps = c.TrueStepsPerTurn();
    double within = std::fmod(double(steps_ * c.TrueDirection()), true_steps);
    if (within < 0) within += true_steps;
    world_->SetAngle(within / true_steps * turn);
  }
  TurntableStatus Status() const override {
    TurntableStatus s;
    s.angle_rad = world_->angle();
    s.homed = homed_;
    s.steps = steps_;
    return s;
  }
  void Release() override { homed_ = false; }

 private:
  std::shared_ptr<World> world_;
  std::int64_t steps_ = 0;
  bool homed_ = false;
};

}  // namespace

std::shared_ptr<World> WorldOf(BackendContext& ctx, const nlohmann::json& params) {
  return ctx.Shared<World>("sim", [&] { return std::make_shared<World>(WorldConfig::FromJson(params)); });
}

void RegisterBackends() {
  RegisterCameraBackend("sim", [](const json& p, BackendContext& ctx) -> std::unique_ptr<Camera> {
    return std::make_unique<SimCamera>(WorldOf(ctx, p));
  });
  RegisterProjectorBackend("sim", [](const json& p, BackendContext& ctx) -> std::unique_ptr<Projector> {
    return std::make_unique<SimProjector>(WorldOf(ctx, p));
  });
  RegisterTurntableBackend("sim", [](const json& p, BackendContext& ctx) -> std::unique_ptr<Turntable> {
    return std::make_unique<SimTurntable>(WorldOf(ctx, p));
  });
}

}  // namespace sherd::sim
