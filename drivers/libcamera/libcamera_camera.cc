// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/libcamera/libcamera_camera.h"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <algorithm>
#include <sstream>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>

#include "drivers/v4l2/pixel_format.h"

namespace sherd::libcam {
namespace {

namespace lc = libcamera;
using v4l2::Fourcc;

constexpr const char* kLogHint = " (LIBCAMERA_LOG_LEVELS=*:WARN shows libcamera's own log)";

// libcamera allows one CameraManager per process: every camera and listing shares it,
// and it stops when the last of them lets go.
std::shared_ptr<lc::CameraManager> Manager() {
  static std::mutex mutex;
  static std::weak_ptr<lc::CameraManager> shared;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto m = shared.lock()) return m;
  // libcamera logs its progress to stderr, which would bury a scan's own messages; what
  // went wrong reaches the user as a DeviceFault, and LIBCAMERA_LOG_LEVELS (see kLogHint)
  // brings libcamera's own log back.
  if (!std::getenv("LIBCAMERA_LOG_LEVELS") && !std::getenv("LIBCAMERA_LOG_FILE"))
    lc::logSetTarget(lc::LoggingTargetNone);
  auto m = std::shared_ptr<lc::CameraManager>(new lc::CameraManager, [](lc::CameraManager* cm) {
    cm->stop();
    delete cm;
  });
  if (const int r = m->start(); r != 0)
    throw DeviceFault("libcamera", FaultKind::kIo,
                      Cat("the camera manager did not start: ", std::strerror(-r), kLogHint));
  shared = m;
  return m;
}

// libcamera's formats (DRM fourccs) as the V4L2 fourccs pixel_format.h turns into grey.
// Planar Y'CbCr is read as its first plane, which is grey. 0: not convertible.
std::uint32_t V4l2Fourcc(const lc::PixelFormat& f) {
  if (f == lc::formats::R8) return Fourcc('G', 'R', 'E', 'Y');
  if (f == lc::formats::YUYV) return Fourcc('Y', 'U', 'Y', 'V');
  if (f == lc::formats::UYVY) return Fourcc('U', 'Y', 'V', 'Y');
  if (f == lc::formats::BGR888) return Fourcc('R', 'G', 'B', '3');  // bytes R, G, B
  if (f == lc::formats::RGB888) return Fourcc('B', 'G', 'R', '3');  // bytes B, G, R
  if (f == lc::formats::MJPEG) return Fourcc('M', 'J', 'P', 'G');
  if (f == lc::formats::NV12 || f == lc::formats::NV21 || f == lc::formats::YUV420) return Fourcc('G', 'R', 'E', 'Y');
  return 0;
}
bool Planar(const lc::PixelFormat& f) {
  return f == lc::formats::NV12 || f == lc::formats::NV21 || f == lc::formats::YUV420;
}
int Preference(const lc::PixelFormat& f) {
  const std::uint32_t fourcc = V4l2Fourcc(f);
  if (fourcc == 0) return 0;
  // A planar format's luma plane is as good as YUYV's luma, not as a native grey sensor.
  return Planar(f) ? v4l2::FormatPreference(Fourcc('Y', 'U', 'Y', 'V')) : v4l2::FormatPreference(fourcc);
}

std::vector<CameraMode> ModesOf(lc::Camera& camera) {
  std::vector<CameraMode> modes;
  const auto config = camera.generateConfiguration({lc::StreamRole::Viewfinder});
  if (!config || config->empty()) return modes;
  double max_fps = 0;
  const auto& infos = camera.controls();
  if (auto it = infos.find(&lc::controls::FrameDurationLimits); it != infos.end()) {
    const std::int64_t shortest_us = it->second.min().get<std::int64_t>();
    if (shortest_us > 0) max_fps = 1e6 / double(shortest_us);
  }
  const lc::StreamFormats& formats = config->at(0).formats();
  for (const lc::PixelFormat& f : formats.pixelformats()) {
    const std::uint32_t fourcc = V4l2Fourcc(f);
    if (fourcc == 0) continue;
    for (const lc::Size& s : formats.sizes(f))
      modes.push_back({int(s.width), int(s.height), Planar(f) ? f.toString() : v4l2::FourccName(fourcc), max_fps});
  }
  return modes;
}

std::vector<std::string> ControlNames(const lc::Camera& camera) {
  std::vector<std::string> names;
  for (const auto& [id, info] : camera.controls()) names.push_back(id->name());
  std::sort(names.begin(), names.end());
  return names;
}

class LibcameraCamera final : public Camera {
 public:
  explicit LibcameraCamera(LibcameraParams p) : p_(std::move(p)), manager_(Manager()) {
    const auto cameras = manager_->cameras();
    if (cameras.empty()) throw DeviceFault("libcamera", FaultKind::kDisconnected, "no cameras found");
    camera_ = p_.id.empty() ? cameras.front() : manager_->get(p_.id);
    if (!camera_) {
      std::string known;
      for (const auto& c : cameras) known += (known.empty() ? "" : ", "), known += c->id();
      throw DeviceFault("libcamera camera '" + p_.id + "'", FaultKind::kDisconnected, "not found; cameras: " + known);
    }
    if (camera_->acquire() != 0) {
      const std::string id = Id();
      camera_.reset();  // not ours to release
      throw DeviceFault(id, FaultKind::kIo, "busy: another program holds it");
    }
    camera_->disconnected.connect(this, &LibcameraCamera::OnDisconnected);
    camera_->requestCompleted.connect(this, &LibcameraCamera::OnRequestCompleted);
  }

  ~LibcameraCamera() override {
    if (!camera_) return;
    Release();
    camera_->requestCompleted.disconnect(this);
    camera_->disconnected.disconnect(this);
    camera_->release();
  }

  std::string Id() const override { return "libcamera camera " + (camera_ ? camera_->id() : p_.id); }
  std::vector<CameraMode> Modes() const override { return ModesOf(*camera_); }
  std::vector<std::string> Warnings() const override {
    std::vector<std::string> w = warnings_;
    if (dropped_ > 0)
      w.push_back(Cat(dropped_, " frames lost while streaming (gaps in the pipeline's sequence numbers)"));
    return w;
  }

  void Configure(const CameraConfig& c) override {
    c.Check();
    if (streaming_) throw DeviceFault(Id(), FaultKind::kNotConfigured, "Configure while streaming");
    warnings_.clear();
    colour_ = c.colour;
    config_ = camera_->generateConfiguration({lc::StreamRole::Viewfinder});
    if (!config_ || config_->empty()) throw DeviceFault(Id(), FaultKind::kNotConfigured, "no stream configuration");
    lc::StreamConfiguration& sc = config_->at(0);
    sc.pixelFormat = ChooseFormat(sc.formats());
    if (c.width > 0 && c.height > 0) sc.size = lc::Size(unsigned(c.width), unsigned(c.height));
    sc.bufferCount = unsigned(p_.buffers);
    const lc::PixelFormat asked_format = sc.pixelFormat;
    const lc::Size asked_size = sc.size;
    const auto status = config_->validate();
    if (status == lc::CameraConfiguration::Invalid)
      throw DeviceFault(Id(), FaultKind::kNotConfigured,
                        Cat("cannot stream ", asked_format.toString(), " at ", asked_size.toString(), kLogHint));
    if (sc.pixelFormat != asked_format || V4l2Fourcc(sc.pixelFormat) == 0)
      throw DeviceFault(
          Id(), FaultKind::kNotConfigured,
          Cat("asked for ", asked_format.toString(), ", the pipeline offers ", sc.pixelFormat.toString()));
    if (sc.size != asked_size)
      warnings_.push_back(Cat("size: asked for ", asked_size.toString(), ", got ", sc.size.toString()));
    if (const int r = camera_->configure(config_.get()); r != 0)
      throw DeviceFault(Id(), FaultKind::kIo, Cat("configure: ", std::strerror(-r), kLogHint));
    SetControls(c);
    configured_ = true;
  }

  void Start() override {
    if (!configured_) throw DeviceFault(Id(), FaultKind::kNotConfigured, "Start before Configure");
    if (gone_) throw DeviceFault(Id(), FaultKind::kDisconnected, "the camera went away; open it again");
    if (streaming_) return;
    lc::Stream* stream = config_->at(0).stream();
    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (allocator_->allocate(stream) < 2) throw DeviceFault(Id(), FaultKind::kIo, "fewer than 2 buffers allocated");
    for (const auto& buffer : allocator_->buffers(stream)) {
      for (const auto& plane : buffer->planes()) {
        const int fd = plane.fd.get();
        const std::size_t end = plane.offset + plane.length;
        if (maps_.count(fd) && maps_[fd].length >= end) continue;
        if (maps_.count(fd)) munmap(maps_[fd].data, maps_[fd].length);
        void* m = mmap(nullptr, end, PROT_READ, MAP_SHARED, fd, 0);
        if (m == MAP_FAILED) throw DeviceFault(Id(), FaultKind::kIo, Cat("mmap: ", std::strerror(errno)));
        maps_[fd] = {static_cast<std::uint8_t*>(m), end};
      }
      std::unique_ptr<lc::Request> request = camera_->createRequest();
      if (!request || request->addBuffer(stream, buffer.get()) != 0)
        throw DeviceFault(Id(), FaultKind::kIo, "cannot make a capture request");
      requests_.push_back(std::move(request));
    }
    if (const int r = camera_->start(&controls_); r != 0)
      throw DeviceFault(Id(), FaultKind::kIo, Cat("start: ", std::strerror(-r), kLogHint));
    streaming_ = true;
    have_sequence_ = false;
    for (auto& request : requests_)
      if (const int r = camera_->queueRequest(request.get()); r != 0)
        throw DeviceFault(Id(), FaultKind::kIo, Cat("queueRequest: ", std::strerror(-r), kLogHint));
  }

  void Stop() override { Release(); }

  CameraFrame Capture(std::chrono::milliseconds timeout) override {
    if (!streaming_) throw DeviceFault(Id(), FaultKind::kNotConfigured, "Capture before Start");
    lc::Request* request = nullptr;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_cv_.wait_for(lock, timeout, [&] { return gone_ || !done_.empty(); });
      if (gone_) throw DeviceFault(Id(), FaultKind::kDisconnected, "the camera went away; open it again");
      if (done_.empty()) throw DeviceFault(Id(), FaultKind::kTimeout, Cat("no frame within ", timeout.count(), " ms"));
      request = done_.front();
      done_.pop_front();
    }
    // The request goes back to the pipeline however this frame ends.
    struct Requeue {
      LibcameraCamera* self;
      lc::Request* request;
      ~Requeue() {
        request->reuse(lc::Request::ReuseBuffers);
        if (!self->gone_ && self->streaming_) self->camera_->queueRequest(request);
      }
    } requeue{this, request};
    if (request->status() == lc::Request::RequestCancelled)
      throw DeviceFault(Id(), FaultKind::kIo, "the pipeline cancelled the request");
    const lc::StreamConfiguration& sc = config_->at(0);
    const lc::FrameBuffer* buffer = request->findBuffer(sc.stream());
    const lc::FrameMetadata& meta = buffer->metadata();
    if (meta.status != lc::FrameMetadata::FrameSuccess)
      throw DeviceFault(Id(), FaultKind::kCorruptFrame,
                        Cat("frame ", meta.sequence, ": the pipeline flagged the buffer"));
    CameraFrame f;
    f.sequence = meta.sequence;
    f.timestamp_ns = std::int64_t(meta.timestamp);
    if (auto t = request->metadata().get(lc::controls::SensorTimestamp)) f.timestamp_ns = *t;
    f.exposure_us = exposure_us_;
    if (auto e = request->metadata().get(lc::controls::ExposureTime)) f.exposure_us = double(*e);
    if (have_sequence_ && meta.sequence != last_sequence_ + 1) dropped_ += meta.sequence - last_sequence_ - 1;
    last_sequence_ = meta.sequence, have_sequence_ = true;

    const lc::FrameBuffer::Plane& plane = buffer->planes()[0];
    v4l2::RawFrame raw;
    raw.data = maps_.at(plane.fd.get()).data + plane.offset;
    raw.bytes = meta.planes()[0].bytesused;
    raw.fourcc = V4l2Fourcc(sc.pixelFormat);
    raw.width = int(sc.size.width), raw.height = int(sc.size.height), raw.stride = int(sc.stride);
    if (Planar(sc.pixelFormat)) raw.bytes = std::min<std::size_t>(raw.bytes, std::size_t(raw.stride) * sc.size.height);
    raw.limited_range = sc.colorSpace && sc.colorSpace->range == lc::ColorSpace::Range::Limited &&
                        raw.fourcc != Fourcc('R', 'G', 'B', '3') && raw.fourcc != Fourcc('B', 'G', 'R', '3');
    try {
      f.image = v4l2::ToGrey(raw);
      if (colour_) f.colour = v4l2::ToColour(raw);
    } catch (const Error& e) {
      throw DeviceFault(Id(), FaultKind::kCorruptFrame, Cat("frame ", meta.sequence, ": ", e.what()));
    }
    return f;
  }

 private:
  struct Map {
    std::uint8_t* data = nullptr;
    std::size_t length = 0;
  };

  lc::PixelFormat ChooseFormat(const lc::StreamFormats& formats) const {
    const auto offered = formats.pixelformats();
    if (!p_.pixel_format.empty()) {
      const lc::PixelFormat want = lc::PixelFormat::fromString(p_.pixel_format);
      if (std::find(offered.begin(), offered.end(), want) == offered.end())
        throw DeviceFault(Id(), FaultKind::kNotConfigured, Cat("pixel format ", p_.pixel_format, " is not offered"));
      return want;
    }
    lc::PixelFormat best;
    for (const auto& f : offered)
      if (Preference(f) > Preference(best)) best = f;
    if (Preference(best) == 0) {
      std::string names;
      for (const auto& f : offered) names += (names.empty() ? "" : " "), names += f.toString();
      throw DeviceFault(Id(), FaultKind::kNotConfigured, "no format that can be turned into grey among: " + names);
    }
    return best;
  }

  void Missing(const std::string& what) {
    if (p_.strict_controls) throw DeviceFault(Id(), FaultKind::kNotConfigured, what);
    warnings_.push_back(what);
  }

  // Auto exposure and gain would change brightness between patterns and break the
  // decoding's thresholds, so they go off where the camera has them.
  void SetControls(const CameraConfig& c) {
    const lc::ControlInfoMap& infos = camera_->controls();
    controls_ = lc::ControlList(infos);
    const auto has = [&](const lc::ControlId& id) { return infos.find(&id) != infos.end(); };
    if (has(lc::controls::AeEnable)) controls_.set(lc::controls::AeEnable, false);
    exposure_us_ = c.exposure_us;
    if (has(lc::controls::ExposureTime)) {
      const auto& info = infos.find(&lc::controls::ExposureTime)->second;
      const std::int32_t lo = info.min().get<std::int32_t>(), hi = info.max().get<std::int32_t>();
      const std::int32_t us = std::clamp(std::int32_t(std::lround(c.exposure_us)), lo, std::max(lo, hi));
      controls_.set(lc::controls::ExposureTime, us);
      if (std::abs(us - c.exposure_us) > 1)
        warnings_.push_back(Cat("exposure: asked for ", c.exposure_us, " us, the camera allows ", us, " us"));
      exposure_us_ = us;
    } else {
      Missing(Cat("no exposure control (ExposureTime): exposure stays as the pipeline sets it, not ", c.exposure_us,
                  " us"));
    }
    if (has(lc::controls::AnalogueGain))
      controls_.set(lc::controls::AnalogueGain, float(c.gain));
    else if (c.gain != 1.0)
      Missing(Cat("no gain control (AnalogueGain): gain ", c.gain, " not applied"));
    if (has(lc::controls::FrameDurationLimits)) {
      const std::int64_t us = std::llround(1e6 / c.fps);
      controls_.set(lc::controls::FrameDurationLimits, lc::Span<const std::int64_t, 2>({us, us}));
    } else {
      warnings_.push_back(Cat("frame rate cannot be set (FrameDurationLimits); asked for ", c.fps, " fps"));
    }
  }

  void Release() {
    if (streaming_) {
      streaming_ = false;
      camera_->stop();  // completes what is in flight as cancelled
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.clear();
    }
    requests_.clear();
    for (auto& [fd, m] : maps_) munmap(m.data, m.length);
    maps_.clear();
    allocator_.reset();
  }

  // libcamera's threads call these.
  void OnRequestCompleted(lc::Request* request) {
    if (request->status() == lc::Request::RequestCancelled && !streaming_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    done_.push_back(request);
    done_cv_.notify_all();
  }
  void OnDisconnected() {
    std::lock_guard<std::mutex> lock(mutex_);
    gone_ = true;
    done_cv_.notify_all();
  }

  LibcameraParams p_;
  bool colour_ = false;
  std::shared_ptr<lc::CameraManager> manager_;
  std::shared_ptr<lc::Camera> camera_;
  std::unique_ptr<lc::CameraConfiguration> config_;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  std::map<int, Map> maps_;
  lc::ControlList controls_;
  bool configured_ = false;
  // Read on libcamera's threads too.
  std::atomic<bool> streaming_ = false;
  std::mutex mutex_;
  std::condition_variable done_cv_;
  std::deque<lc::Request*> done_;
  std::atomic<bool> gone_ = false;
  double exposure_us_ = 0;
  bool have_sequence_ = false;
  unsigned last_sequence_ = 0;
  std::uint64_t dropped_ = 0;
  std::vector<std::string> warnings_;
};

}  // namespace

LibcameraParams LibcameraParams::FromJson(const nlohmann::json& j) {
  LibcameraParams p;
  if (!j.is_object()) return p;
  p.id = j.value("id", p.id);
  p.pixel_format = j.value("pixel_format", p.pixel_format);
  p.buffers = j.value("buffers", p.buffers);
  p.strict_controls = j.value("strict_controls", p.strict_controls);
  p.Check();
  return p;
}

void LibcameraParams::Check() const {
  SHERD_CHECK_INPUT(buffers >= 2 && buffers <= 32, "camera buffers must be 2..32, not ", buffers);
  if (!pixel_format.empty())
    SHERD_CHECK_INPUT(Preference(lc::PixelFormat::fromString(pixel_format)) > 0, "pixel format '", pixel_format,
                      "' cannot be turned into grey (R8, YUYV, UYVY, BGR888, RGB888, MJPEG, NV12, NV21, YUV420)");
}

std::vector<CameraInfo> ListCameras() {
  std::vector<CameraInfo> out;
  const auto manager = Manager();
  for (const auto& camera : manager->cameras()) {
    CameraInfo info;
    info.id = camera->id();
    if (auto model = camera->properties().get(lc::properties::Model)) info.model = *model;
    info.modes = ModesOf(*camera);
    info.controls = ControlNames(*camera);
    out.push_back(std::move(info));
  }
  return out;
}

std::unique_ptr<Camera> OpenCamera(const LibcameraParams& params) {
  params.Check();
  return std::make_unique<LibcameraCamera>(params);
}

void RegisterBackend() {
  using T = BackendKey::Type;
  RegisterCameraBackend(
      "libcamera",
      [](const nlohmann::json& p, BackendContext&) -> std::unique_ptr<Camera> {
        return OpenCamera(LibcameraParams::FromJson(BackendSection(p, "camera")));
      },
      {{{"id", T::kString}, {"pixel_format", T::kString}, {"buffers", T::kInteger}, {"strict_controls", T::kBool}},
       [](const nlohmann::json& s) { (void)LibcameraParams::FromJson(s); }});
}

std::string Describe() {
  std::ostringstream out;
  try {
    const auto cams = ListCameras();
    out << "libcamera cameras:" << (cams.empty() ? " none" : "") << '\n';
    for (const auto& c : cams) {
      out << "  " << c.id << (c.model.empty() ? "" : ": " + c.model) << '\n';
      for (const auto& m : c.modes)
        out << "    " << m.pixel_format << ' ' << m.width << 'x' << m.height << " up to " << m.max_fps << " fps\n";
      out << "    controls:";
      for (const auto& n : c.controls) out << " [" << n << ']';
      out << '\n';
    }
  } catch (const DeviceFault& e) {
    out << "libcamera cameras: " << e.what() << '\n';
  }
  return out.str();
}

}  // namespace sherd::libcam
