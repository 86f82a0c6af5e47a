// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/v4l2/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <sstream>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "common/base/error.h"
#include "drivers/v4l2/pixel_format.h"

namespace sherd::v4l2 {
namespace {

int Xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ioctl(fd, request, arg);
  while (r == -1 && errno == EINTR);
  return r;
}

std::string CString(const __u8* s, std::size_t n) {
  return std::string(reinterpret_cast<const char*>(s), strnlen(reinterpret_cast<const char*>(s), n));
}

// An fd that closes itself; V4L2 nodes are opened non-blocking so a missing frame is a
// poll() timeout we control, never a hang inside the driver.
struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

FaultKind KindOf(int err) { return (err == ENODEV || err == ENXIO || err == EIO) ? FaultKind::kDisconnected : FaultKind::kIo; }

DeviceFault Fault(const std::string& dev, const char* call, int err) {
  return DeviceFault("camera " + dev, KindOf(err), Cat(call, ": ", std::strerror(err)));
}

double MaxFps(int fd, std::uint32_t fourcc, std::uint32_t w, std::uint32_t h) {
  v4l2_frmivalenum iv{};
  iv.pixel_format = fourcc;
  iv.width = w;
  iv.height = h;
  double best = 0;
  for (iv.index = 0; Xioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) == 0; ++iv.index) {
    // Stepwise and continuous ranges report their shortest interval in `stepwise.min`.
    const v4l2_fract f = iv.type == V4L2_FRMIVAL_TYPE_DISCRETE ? iv.discrete : iv.stepwise.min;
    if (f.numerator > 0) best = std::max(best, double(f.denominator) / f.numerator);
    if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
  }
  return best;
}

std::vector<CameraMode> EnumerateModes(int fd) {
  std::vector<CameraMode> modes;
  v4l2_fmtdesc fd_desc{};
  fd_desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (fd_desc.index = 0; Xioctl(fd, VIDIOC_ENUM_FMT, &fd_desc) == 0; ++fd_desc.index) {
    v4l2_frmsizeenum fs{};
    fs.pixel_format = fd_desc.pixelformat;
    for (fs.index = 0; Xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &fs) == 0; ++fs.index) {
      std::uint32_t w = fs.discrete.width, h = fs.discrete.height;
      if (fs.type != V4L2_FRMSIZE_TYPE_DISCRETE) w = fs.stepwise.max_width, h = fs.stepwise.max_height;
      modes.push_back({int(w), int(h), FourccName(fd_desc.pixelformat), MaxFps(fd, fd_desc.pixelformat, w, h)});
      if (fs.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;
    }
  }
  return modes;
}

std::vector<std::string> ControlNames(int fd) {
  std::vector<std::string> names;
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (Xioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && q.type != V4L2_CTRL_TYPE_CTRL_CLASS)
      names.push_back(CString(q.name, sizeof q.name));
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  return names;
}

DeviceInfo Query(int fd, const std::string& path) {
  v4l2_capability cap{};
  if (Xioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) throw Fault(path, "VIDIOC_QUERYCAP", errno);
  DeviceInfo info;
  info.path = path;
  info.driver = CString(cap.driver, sizeof cap.driver);
  info.card = CString(cap.card, sizeof cap.card);
  info.bus = CString(cap.bus_info, sizeof cap.bus_info);
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  info.capture = (caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING);
  if (info.capture) {
    info.modes = EnumerateModes(fd);
    info.controls = ControlNames(fd);
  }
  return info;
}

class V4l2Camera final : public Camera {
 public:
  explicit V4l2Camera(V4l2Params p) : p_(std::move(p)), fd_(::open(p_.device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC)) {
    if (fd_.fd < 0) throw DeviceFault("camera " + p_.device, errno == ENOENT ? FaultKind::kDisconnected : FaultKind::kIo,
                                      Cat("open: ", std::strerror(errno)));
    info_ = Query(fd_.fd, p_.device);
    if (!info_.capture)
      throw DeviceFault(Id(), FaultKind::kNotConfigured,
                        Cat("'", info_.card, "' (", info_.driver, ") is not a streaming video capture device"));
  }
  ~V4l2Camera() override { Release(); }

  std::string Id() const override { return "camera " + p_.device + " (" + info_.card + ")"; }
  std::vector<CameraMode> Modes() const override { return info_.modes; }
  std::vector<std::string> Warnings() const override {
    std::vector<std::string> w = warnings_;
    if (dropped_ > 0) w.push_back(Cat(dropped_, " frames lost while streaming (gaps in the driver's sequence numbers)"));
    return w;
  }

  void Configure(const CameraConfig& c) override {
    c.Check();
    if (streaming_) throw DeviceFault(Id(), FaultKind::kNotConfigured, "Configure while streaming");
    warnings_.clear();
    colour_ = c.colour;
    SetFormat(c);
    SetFrameRate(c.fps);
    SetExposure(c.exposure_us);
    SetGain(c.gain);
    configured_ = true;
  }

  void Start() override {
    if (!configured_) throw DeviceFault(Id(), FaultKind::kNotConfigured, "Start before Configure");
    if (gone_) throw DeviceFault(Id(), FaultKind::kDisconnected, "the device went away; open it again");
    if (streaming_) return;
    v4l2_requestbuffers req{};
    req.count = std::uint32_t(p_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (Xioctl(fd_.fd, VIDIOC_REQBUFS, &req) != 0) throw Fail("VIDIOC_REQBUFS");
    if (req.count < 2) throw DeviceFault(Id(), FaultKind::kIo, Cat("the driver gave ", req.count, " buffers; 2 needed"));
    for (std::uint32_t i = 0; i < req.count; ++i) {
      v4l2_buffer b = Buffer(i);
      if (Xioctl(fd_.fd, VIDIOC_QUERYBUF, &b) != 0) throw Fail("VIDIOC_QUERYBUF");
      void* m = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.fd, b.m.offset);
      if (m == MAP_FAILED) throw Fail("mmap");
      maps_.push_back({static_cast<std::uint8_t*>(m), b.length});
      if (Xioctl(fd_.fd, VIDIOC_QBUF, &b) != 0) throw Fail("VIDIOC_QBUF");
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(fd_.fd, VIDIOC_STREAMON, &type) != 0) throw Fail("VIDIOC_STREAMON");
    streaming_ = true;
    have_sequence_ = false;
  }

  void Stop() override { Release(); }

  CameraFrame Capture(std::chrono::milliseconds timeout) override {
    if (gone_) throw DeviceFault(Id(), FaultKind::kDisconnected, "the device went away; open it again");
    if (!streaming_) throw DeviceFault(Id(), FaultKind::kNotConfigured, "Capture before Start");
    pollfd pfd{fd_.fd, POLLIN, 0};
    int r;
    do r = ::poll(&pfd, 1, int(timeout.count()));
    while (r < 0 && errno == EINTR);
    if (r < 0) throw Fail("poll");
    if (r == 0) throw DeviceFault(Id(), FaultKind::kTimeout, Cat("no frame within ", timeout.count(), " ms"));
    v4l2_buffer b = Buffer(0);
    if (Xioctl(fd_.fd, VIDIOC_DQBUF, &b) != 0) throw Fail("VIDIOC_DQBUF");
    // The buffer goes back to the driver however this frame ends.
    struct Requeue {
      V4l2Camera* self;
      v4l2_buffer* b;
      ~Requeue() {
        if (!self->gone_ && Xioctl(self->fd_.fd, VIDIOC_QBUF, b) != 0 && errno == ENODEV) self->gone_ = true;
      }
    } requeue{this, &b};
    if (b.flags & V4L2_BUF_FLAG_ERROR)
      throw DeviceFault(Id(), FaultKind::kCorruptFrame, Cat("frame ", b.sequence, ": the driver flagged the buffer"));
    CameraFrame f;
    f.sequence = b.sequence;
    f.exposure_us = exposure_us_;
    f.timestamp_ns = std::int64_t(b.timestamp.tv_sec) * 1000000000 + std::int64_t(b.timestamp.tv_usec) * 1000;
    // Drivers stamp either the start of exposure or the end of the frame; we report the start.
    if ((b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_EOF)
      f.timestamp_ns -= std::llround(exposure_us_ * 1000);
    if (have_sequence_ && b.sequence != last_sequence_ + 1) dropped_ += b.sequence - last_sequence_ - 1;
    last_sequence_ = b.sequence;
    have_sequence_ = true;
    RawFrame raw{maps_.at(b.index).data, b.bytesused, fourcc_, width_, height_, stride_, limited_range_};
    try {
      f.image = ToGrey(raw);
      if (colour_) f.colour = ToColour(raw);
    } catch (const Error& e) {
      throw DeviceFault(Id(), FaultKind::kCorruptFrame, Cat("frame ", b.sequence, ": ", e.what()));
    }
    return f;
  }

 private:
  bool colour_ = false;
  struct Map {
    std::uint8_t* data;
    std::size_t length;
  };

  DeviceFault Fail(const char* call) {
    const int err = errno;
    if (KindOf(err) == FaultKind::kDisconnected) gone_ = true;
    return DeviceFault(Id(), KindOf(err), Cat(call, ": ", std::strerror(err)));
  }

  static v4l2_buffer Buffer(std::uint32_t i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    return b;
  }

  void Release() noexcept {
    if (streaming_ && !gone_) {
      int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      Xioctl(fd_.fd, VIDIOC_STREAMOFF, &type);
    }
    for (const Map& m : maps_) munmap(m.data, m.length);
    if (!maps_.empty() && !gone_) {
      v4l2_requestbuffers req{};
      req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      req.memory = V4L2_MEMORY_MMAP;
      Xioctl(fd_.fd, VIDIOC_REQBUFS, &req);
    }
    maps_.clear();
    streaming_ = false;
  }

  std::uint32_t ChooseFormat(const CameraConfig& c) const {
    if (!p_.pixel_format.empty()) {
      const std::uint32_t want = FourccFromName(p_.pixel_format);
      if (FormatPreference(want) == 0)
        throw DeviceFault(Id(), FaultKind::kNotConfigured, Cat("pixel format '", p_.pixel_format, "' cannot be converted to grey"));
      return want;
    }
    // The best format the camera offers at the configured size (any size when 0).
    std::uint32_t best = 0;
    for (const CameraMode& m : info_.modes) {
      const std::uint32_t f = FourccFromName(m.pixel_format);
      const bool fits = (c.width == 0 || m.width >= c.width) && (c.height == 0 || m.height >= c.height);
      if (fits && FormatPreference(f) > FormatPreference(best)) best = f;
    }
    if (best == 0) throw DeviceFault(Id(), FaultKind::kNotConfigured, "offers no pixel format that can be turned into grey");
    return best;
  }

  void SetFormat(const CameraConfig& c) {
    const std::uint32_t fourcc = ChooseFormat(c);
    int w = c.width, h = c.height;
    if (w == 0 || h == 0) {  // the largest size of that format: the sensor's native one
      for (const CameraMode& m : info_.modes)
        if (FourccFromName(m.pixel_format) == fourcc && m.width * m.height > w * h) w = m.width, h = m.height;
    }
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = std::uint32_t(w);
    fmt.fmt.pix.height = std::uint32_t(h);
    fmt.fmt.pix.pixelformat = fourcc;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (Xioctl(fd_.fd, VIDIOC_S_FMT, &fmt) != 0) throw Fail("VIDIOC_S_FMT");
    if (fmt.fmt.pix.pixelformat != fourcc)
      throw DeviceFault(Id(), FaultKind::kNotConfigured,
                        Cat("asked for ", FourccName(fourcc), ", the driver chose ", FourccName(fmt.fmt.pix.pixelformat)));
    if (fmt.fmt.pix.field != V4L2_FIELD_NONE && fmt.fmt.pix.field != V4L2_FIELD_ANY)
      throw DeviceFault(Id(), FaultKind::kNotConfigured, "the driver only gives interlaced frames");
    fourcc_ = fourcc;
    // Y'CbCr is limited range unless the driver says full (or JPEG, which is full by definition).
    limited_range_ = fmt.fmt.pix.quantization != V4L2_QUANTIZATION_FULL_RANGE && fmt.fmt.pix.colorspace != V4L2_COLORSPACE_JPEG;
    width_ = int(fmt.fmt.pix.width);
    height_ = int(fmt.fmt.pix.height);
    stride_ = int(fmt.fmt.pix.bytesperline);
    if (stride_ == 0) stride_ = width_ * (IsDeepFormat(fourcc) ? 2 : 1);
    if ((c.width && width_ != c.width) || (c.height && height_ != c.height))
      throw DeviceFault(Id(), FaultKind::kNotConfigured,
                        Cat("asked for ", c.width, "x", c.height, ", the driver gives ", width_, "x", height_,
                            "; the calibration would not fit"));
  }

  void SetFrameRate(double fps) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(fd_.fd, VIDIOC_G_PARM, &parm) != 0 || !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      warnings_.push_back(Cat("frame rate cannot be set; asked for ", fps, " fps"));
      return;
    }
    parm.parm.capture.timeperframe = {1000, std::uint32_t(std::lround(fps * 1000))};
    if (Xioctl(fd_.fd, VIDIOC_S_PARM, &parm) != 0) throw Fail("VIDIOC_S_PARM");
    const v4l2_fract got = parm.parm.capture.timeperframe;
    const double actual = got.numerator ? double(got.denominator) / got.numerator : 0;
    if (std::abs(actual - fps) > 0.01 * fps) warnings_.push_back(Cat("frame rate: asked for ", fps, " fps, got ", actual));
  }

  // Returns false when the camera has no such control (or it is read-only / inactive).
  bool SetControl(std::uint32_t id, std::int64_t value, std::int64_t* applied) {
    v4l2_queryctrl q{};
    q.id = id;
    if (Xioctl(fd_.fd, VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & (V4L2_CTRL_FLAG_DISABLED | V4L2_CTRL_FLAG_READ_ONLY)))
      return false;
    v4l2_control ctl{id, std::int32_t(std::clamp<std::int64_t>(value, q.minimum, q.maximum))};
    if (Xioctl(fd_.fd, VIDIOC_S_CTRL, &ctl) != 0) throw Fail("VIDIOC_S_CTRL");
    if (Xioctl(fd_.fd, VIDIOC_G_CTRL, &ctl) != 0) throw Fail("VIDIOC_G_CTRL");
    if (applied) *applied = ctl.value;
    return true;
  }

  void Missing(const std::string& what) {
    if (p_.strict_controls) throw DeviceFault(Id(), FaultKind::kNotConfigured, what);
    warnings_.push_back(what);
  }

  void SetExposure(double exposure_us) {
    // Auto exposure would change brightness between patterns and break the decoding's
    // thresholds, so it goes off first.
    SetControl(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, nullptr);
    std::int64_t got = 0;
    if (SetControl(V4L2_CID_EXPOSURE_ABSOLUTE, std::llround(exposure_us / 100), &got)) {  // 100 us units
      exposure_us_ = double(got) * 100;
      if (std::abs(exposure_us_ - exposure_us) > 100)
        warnings_.push_back(Cat("exposure: asked for ", exposure_us, " us, the camera allows ", exposure_us_, " us"));
      return;
    }
    exposure_us_ = exposure_us;
    Missing(Cat("no exposure control (V4L2_CID_EXPOSURE_ABSOLUTE): exposure stays as the driver sets it, not ",
                exposure_us, " us"));
  }

  void SetGain(double gain) {
    SetControl(V4L2_CID_AUTOGAIN, 0, nullptr);
    v4l2_queryctrl q{};
    q.id = V4L2_CID_GAIN;
    if (Xioctl(fd_.fd, VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
      if (gain != 1.0) Missing(Cat("no gain control (V4L2_CID_GAIN): gain ", gain, " not applied"));
      return;
    }
    // Gain units are the sensor's; the configured gain scales the driver's default (x1).
    const std::int64_t want = std::llround(double(std::max(q.default_value, 1)) * gain);
    std::int64_t got = 0;
    if (SetControl(V4L2_CID_GAIN, want, &got) && got != want)
      warnings_.push_back(Cat("gain: asked for ", want, " (x", gain, "), the camera allows ", got));
  }

  V4l2Params p_;
  Fd fd_;
  DeviceInfo info_;
  bool configured_ = false, streaming_ = false, gone_ = false;
  std::vector<Map> maps_;
  std::vector<std::string> warnings_;
  std::uint32_t fourcc_ = 0;
  int width_ = 0, height_ = 0, stride_ = 0;
  double exposure_us_ = 0;
  bool limited_range_ = false;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace

V4l2Params V4l2Params::FromJson(const nlohmann::json& j) {
  V4l2Params p;
  if (!j.is_object()) return p;
  p.device = j.value("device", p.device);
  p.pixel_format = j.value("pixel_format", p.pixel_format);
  p.buffers = j.value("buffers", p.buffers);
  p.strict_controls = j.value("strict_controls", p.strict_controls);
  p.Check();
  return p;
}

void V4l2Params::Check() const {
  SHERD_CHECK_INPUT(!device.empty(), "camera device must not be empty");
  SHERD_CHECK_INPUT(buffers >= 2 && buffers <= 32, "camera buffers must be 2..32, not ", buffers);
  if (!pixel_format.empty())
    SHERD_CHECK_INPUT(FormatPreference(FourccFromName(pixel_format)) > 0, "pixel format '", pixel_format,
                      "' cannot be turned into grey (GREY, Y16, YUYV, UYVY, RGB3, BGR3, MJPG)");
}

DeviceInfo Probe(const std::string& path) {
  Fd fd(::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
  if (fd.fd < 0) throw Fault(path, "open", errno);
  return Query(fd.fd, path);
}

std::vector<DeviceInfo> ListDevices(const std::string& dir) {
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind("video", 0) == 0) paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  std::vector<DeviceInfo> out;
  for (const std::string& p : paths) {
    try {
      out.push_back(Probe(p));
    } catch (const DeviceFault& e) {
      DeviceInfo bad;
      bad.path = p;
      bad.card = e.what();
      out.push_back(bad);
    }
  }
  return out;
}

std::unique_ptr<Camera> OpenCamera(const V4l2Params& params) {
  params.Check();
  return std::make_unique<V4l2Camera>(params);
}

void RegisterBackend() {
  using T = BackendKey::Type;
  RegisterCameraBackend(
      "v4l2",
      [](const nlohmann::json& p, BackendContext&) -> std::unique_ptr<Camera> {
        return OpenCamera(V4l2Params::FromJson(BackendSection(p, "camera")));
      },
      {{{"device", T::kString}, {"pixel_format", T::kString}, {"buffers", T::kInteger}, {"strict_controls", T::kBool}},
       [](const nlohmann::json& s) { (void)V4l2Params::FromJson(s); }});
}

std::string Describe() {
  std::ostringstream out;
  const auto cams = ListDevices();
  out << "V4L2 cameras:" << (cams.empty() ? " none under /dev" : "") << '\n';
  for (const auto& d : cams) {
    out << "  " << d.path << ": " << d.card;
    if (!d.driver.empty()) out << " (" << d.driver << ", " << d.bus << ")";
    if (!d.capture) {
      out << ", not a streaming capture node\n";
      continue;
    }
    out << '\n';
    for (const auto& m : d.modes)
      out << "    " << m.pixel_format << ' ' << m.width << 'x' << m.height << " up to " << m.max_fps << " fps\n";
    out << "    controls:";
    for (const auto& c : d.controls) out << " [" << c << ']';
    out << '\n';
  }
  return out.str();
}

}  // namespace sherd::v4l2
