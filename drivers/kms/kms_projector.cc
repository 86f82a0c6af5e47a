// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/kms/kms_projector.h"

#include <drm_fourcc.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <cerrno>
#include <sstream>
#include <cstring>
#include <filesystem>
#include <algorithm>

#include "common/base/error.h"

namespace sherd::kms {
namespace {

// A dumb buffer (CPU-filled, scanned out as is) with its framebuffer and mapping.
struct Fb {
  std::uint32_t handle = 0, pitch = 0, id = 0;
  std::uint64_t size = 0;
  std::uint8_t* map = nullptr;
};

struct Output {
  std::uint32_t connector = 0, crtc = 0;
  drmModeModeInfo mode{};
  std::string name;
};

std::string ConnectorName(const drmModeConnector* c) {
  const char* type = drmModeGetConnectorTypeName(c->connector_type);
  return Cat(type ? type : "Unknown", "-", c->connector_type_id);
}

// The first connected output with a mode (matching `want` when given) and a CRTC for it.
bool FindOutput(int fd, const KmsParams& p, Output* out, std::string* why) {
  drmModeRes* res = drmModeGetResources(fd);
  if (!res) {
    *why = Cat("not a KMS device (", std::strerror(errno), ")");
    return false;
  }
  bool found = false;
  for (int i = 0; i < res->count_connectors && !found; ++i) {
    drmModeConnector* c = drmModeGetConnector(fd, res->connectors[i]);
    if (!c) continue;
    const std::string name = ConnectorName(c);
    if (c->connection == DRM_MODE_CONNECTED && c->count_modes > 0 && (p.connector.empty() || p.connector == name)) {
      const drmModeModeInfo* mode = nullptr;
      for (int m = 0; m < c->count_modes; ++m) {
        const auto& mi = c->modes[m];
        const bool size_ok = p.width == 0 ? (mi.type & DRM_MODE_TYPE_PREFERRED) : (mi.hdisplay == p.width && mi.vdisplay == p.height);
        if (size_ok && (!mode || mi.vrefresh > mode->vrefresh)) mode = &mi;
      }
      if (!mode && p.width == 0) mode = &c->modes[0];
      if (!mode) *why = Cat(name, " has no ", p.width, "x", p.height, " mode");
      // The CRTC its encoder drives now, or the first one an encoder of it can drive.
      std::uint32_t crtc = 0;
      for (int e = 0; e < c->count_encoders && mode && !crtc; ++e) {
        drmModeEncoder* enc = drmModeGetEncoder(fd, c->encoders[e]);
        if (!enc) continue;
        if (enc->encoder_id == c->encoder_id && enc->crtc_id) crtc = enc->crtc_id;
        for (int k = 0; k < res->count_crtcs && !crtc; ++k)
          if (enc->possible_crtcs & (1u << k)) crtc = res->crtcs[k];
        drmModeFreeEncoder(enc);
      }
      if (mode && crtc) {
        *out = {c->connector_id, crtc, *mode, name};
        found = true;
      } else if (mode) {
        *why = Cat(name, ": no CRTC can drive it");
      }
    }
    drmModeFreeConnector(c);
  }
  drmModeFreeResources(res);
  if (!found && why->empty())
    *why = p.connector.empty() ? "no connected output" : Cat("output '", p.connector, "' is not connected");
  return found;
}

std::vector<std::string> Cards() {
  std::vector<std::string> cards;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/dri", ec))
    if (e.path().filename().string().rfind("card", 0) == 0) cards.push_back(e.path().string());
  std::sort(cards.begin(), cards.end());
  return cards;
}

class Projector final : public KmsProjector {
 public:
  explicit Projector(const KmsParams& p) {
    std::string why;
    for (const std::string& card : p.card.empty() ? Cards() : std::vector<std::string>{p.card}) {
      const int fd = ::open(card.c_str(), O_RDWR | O_CLOEXEC);
      if (fd < 0) {
        why = Cat(card, ": ", std::strerror(errno));
        continue;
      }
      if (FindOutput(fd, p, &out_, &why)) {
        fd_ = fd;
        card_ = card;
        break;
      }
      why = Cat(card, ": ", why);
      ::close(fd);
    }
    if (fd_ < 0)
      throw DeviceFault("projector kms", FaultKind::kDisconnected, why.empty() ? "no DRM card under /dev/dri" : why);
    // Without a display server we are the first opener and so the master; with one, the
    // mode set below fails with a message saying so.
    drmSetMaster(fd_);
    saved_ = drmModeGetCrtc(fd_, out_.crtc);
    std::uint64_t cap = 0;
    monotonic_ = drmGetCap(fd_, DRM_CAP_TIMESTAMP_MONOTONIC, &cap) == 0 && cap == 1;
    black_ = MakeFb();
  }

  ~Projector() override {
    for (Fb& f : fbs_) FreeFb(f);
    if (saved_) {  // give the console back as it was
      drmModeSetCrtc(fd_, saved_->crtc_id, saved_->buffer_id, saved_->x, saved_->y, &out_.connector, 1, &saved_->mode);
      drmModeFreeCrtc(saved_);
    }
    FreeFb(black_);
    drmDropMaster(fd_);
    ::close(fd_);
  }

  std::string Id() const override { return Cat("projector ", card_, " ", out_.name); }
  std::string Connector() const override { return out_.name; }
  ProjectorInfo Info() const override {
    return {out_.mode.hdisplay, out_.mode.vdisplay, double(out_.mode.vrefresh), false};
  }

  void Upload(const std::vector<cv::Mat>& patterns) override {
    for (Fb& f : fbs_) FreeFb(f);
    fbs_.clear();
    for (std::size_t k = 0; k < patterns.size(); ++k) {
      const cv::Mat& pat = patterns[k];
      if (pat.cols != out_.mode.hdisplay || pat.rows != out_.mode.vdisplay || pat.type() != CV_8U)
        throw DeviceFault(Id(), FaultKind::kNotConfigured,
                          Cat("pattern ", k, " is ", pat.cols, "x", pat.rows, ", the output ", out_.mode.hdisplay, "x",
                              out_.mode.vdisplay, " (8-bit grey expected)"));
      Fb f = MakeFb();
      for (int y = 0; y < pat.rows; ++y) {
        const std::uint8_t* src = pat.ptr<std::uint8_t>(y);
        auto* dst = reinterpret_cast<std::uint32_t*>(f.map + std::size_t(y) * f.pitch);
        for (int x = 0; x < pat.cols; ++x) dst[x] = 0x010101u * src[x];  // XRGB8888, grey
      }
      fbs_.push_back(f);
    }
  }
  int PatternCount() const override { return int(fbs_.size()); }

  void Show(int k) override {
    if (k >= int(fbs_.size())) throw DeviceFault(Id(), FaultKind::kNotConfigured, Cat("pattern ", k, " not uploaded"));
    const Fb& f = k < 0 ? black_ : fbs_[std::size_t(k)];
    if (!mode_set_) {
      if (drmModeSetCrtc(fd_, out_.crtc, f.id, 0, 0, &out_.connector, 1, &out_.mode) != 0)
        throw DeviceFault(Id(), errno == EACCES || errno == EPERM ? FaultKind::kNotConfigured : FaultKind::kIo,
                          Cat("mode set: ", std::strerror(errno),
                              errno == EACCES || errno == EPERM ? " (another program, a display server, holds the display)" : ""));
      mode_set_ = true;
    }
    // Flip and wait for its event: the kernel stamps the vblank at which the new buffer
    // started scanning out.
    if (drmModePageFlip(fd_, out_.crtc, f.id, DRM_MODE_PAGE_FLIP_EVENT, this) != 0)
      throw DeviceFault(Id(), errno == ENODEV ? FaultKind::kDisconnected : FaultKind::kIo,
                        Cat("page flip to pattern ", k, ": ", std::strerror(errno)));
    flipped_ = false;
    drmEventContext ev{};
    ev.version = 2;
    ev.page_flip_handler = &Projector::OnFlip;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (!flipped_) {
      const int left = int(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count());
      pollfd pfd{fd_, POLLIN, 0};
      const int r = left > 0 ? ::poll(&pfd, 1, left) : 0;
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) throw DeviceFault(Id(), FaultKind::kTimeout, Cat("pattern ", k, ": the page flip did not complete in 1 s"));
      if (drmHandleEvent(fd_, &ev) != 0) throw DeviceFault(Id(), FaultKind::kIo, Cat("DRM events: ", std::strerror(errno)));
    }
    if (!monotonic_) shown_at_ns_ = MonotonicNs();  // a clock we cannot compare: the moment we saw it
  }

  std::int64_t ShownAtNs() const override { return shown_at_ns_; }

  void StartSequence(const SequenceTiming&) override {
    throw DeviceFault(Id(), FaultKind::kNotConfigured,
                      "a display has no camera trigger: patterns are shown one at a time (Show)");
  }
  void Stop() override {
    if (mode_set_) Show(-1);
  }

  cv::Mat Scanout() const override {
    drmModeCrtc* crtc = drmModeGetCrtc(fd_, out_.crtc);
    if (!crtc) throw DeviceFault(Id(), FaultKind::kIo, Cat("reading the CRTC: ", std::strerror(errno)));
    const std::uint32_t fb_id = crtc->buffer_id;
    drmModeFreeCrtc(crtc);
    drmModeFB* fb = fb_id ? drmModeGetFB(fd_, fb_id) : nullptr;
    if (!fb) throw DeviceFault(Id(), FaultKind::kIo, "the output scans out no framebuffer");
    // Map the buffer the CRTC reads through the handle the kernel gives for it (not our own
    // mapping), so this shows what is really being scanned out.
    drm_mode_map_dumb map{};
    map.handle = fb->handle;
    const int w = int(fb->width), h = int(fb->height), pitch = int(fb->pitch);
    drmModeFreeFB(fb);
    if (drmIoctl(fd_, DRM_IOCTL_MODE_MAP_DUMB, &map) != 0)
      throw DeviceFault(Id(), FaultKind::kIo, Cat("mapping the scanout buffer: ", std::strerror(errno)));
    const std::size_t size = std::size_t(pitch) * std::size_t(h);
    void* m = mmap(nullptr, size, PROT_READ, MAP_SHARED, fd_, map.offset);
    if (m == MAP_FAILED) throw DeviceFault(Id(), FaultKind::kIo, Cat("mmap of the scanout: ", std::strerror(errno)));
    cv::Mat grey(h, w, CV_8U);
    for (int y = 0; y < h; ++y) {
      const auto* row = reinterpret_cast<const std::uint32_t*>(static_cast<const std::uint8_t*>(m) + std::size_t(y) * pitch);
      for (int x = 0; x < w; ++x) grey.at<std::uint8_t>(y, x) = std::uint8_t((row[x] >> 16) & 0xff);
    }
    munmap(m, size);
    drm_gem_close close{map.handle, 0};
    drmIoctl(fd_, DRM_IOCTL_GEM_CLOSE, &close);
    return grey;
  }

 private:
  static void OnFlip(int, unsigned, unsigned sec, unsigned usec, void* data) {
    auto* self = static_cast<Projector*>(data);
    self->shown_at_ns_ = std::int64_t(sec) * 1000000000 + std::int64_t(usec) * 1000;
    self->flipped_ = true;
  }

  Fb MakeFb() {
    Fb f;
    drm_mode_create_dumb create{};
    create.width = out_.mode.hdisplay;
    create.height = out_.mode.vdisplay;
    create.bpp = 32;
    if (drmIoctl(fd_, DRM_IOCTL_MODE_CREATE_DUMB, &create) != 0)
      throw DeviceFault(Id(), FaultKind::kIo, Cat("creating a buffer: ", std::strerror(errno)));
    f.handle = create.handle;
    f.pitch = create.pitch;
    f.size = create.size;
    if (drmModeAddFB(fd_, create.width, create.height, 24, 32, f.pitch, f.handle, &f.id) != 0) {
      FreeFb(f);
      throw DeviceFault(Id(), FaultKind::kIo, Cat("adding a framebuffer: ", std::strerror(errno)));
    }
    drm_mode_map_dumb map{};
    map.handle = f.handle;
    void* m = drmIoctl(fd_, DRM_IOCTL_MODE_MAP_DUMB, &map) == 0
                  ? mmap(nullptr, f.size, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, map.offset)
                  : MAP_FAILED;
    if (m == MAP_FAILED) {
      FreeFb(f);
      throw DeviceFault(Id(), FaultKind::kIo, Cat("mapping a buffer: ", std::strerror(errno)));
    }
    f.map = static_cast<std::uint8_t*>(m);
    std::memset(f.map, 0, f.size);
    return f;
  }

  void FreeFb(Fb& f) {
    if (f.map) munmap(f.map, f.size);
    if (f.id) drmModeRmFB(fd_, f.id);
    if (f.handle) {
      drm_mode_destroy_dumb d{f.handle};
      drmIoctl(fd_, DRM_IOCTL_MODE_DESTROY_DUMB, &d);
    }
    f = {};
  }

  int fd_ = -1;
  std::string card_;
  Output out_;
  drmModeCrtc* saved_ = nullptr;
  bool monotonic_ = false, mode_set_ = false, flipped_ = false;
  Fb black_;
  std::vector<Fb> fbs_;
  std::int64_t shown_at_ns_ = -1;
};

}  // namespace

KmsParams KmsParams::FromJson(const nlohmann::json& j) {
  KmsParams p;
  if (!j.is_object()) return p;
  p.card = j.value("card", p.card);
  p.connector = j.value("connector", p.connector);
  p.width = j.value("width", p.width);
  p.height = j.value("height", p.height);
  SHERD_CHECK_INPUT(p.width >= 0 && p.height >= 0 && (p.width == 0) == (p.height == 0),
                    "projector width and height: both 0 (the preferred mode) or both set");
  return p;
}

std::unique_ptr<KmsProjector> OpenProjector(const KmsParams& params) { return std::make_unique<Projector>(params); }

void RegisterBackend() {
  using T = BackendKey::Type;
  RegisterProjectorBackend(
      "kms",
      [](const nlohmann::json& p, BackendContext&) -> std::unique_ptr<sherd::Projector> {
        return OpenProjector(KmsParams::FromJson(BackendSection(p, "projector")));
      },
      {{{"card", T::kString}, {"connector", T::kString}, {"width", T::kInteger}, {"height", T::kInteger}},
       [](const nlohmann::json& s) { (void)KmsParams::FromJson(s); }});
}

std::vector<std::string> ListOutputs() {
  std::vector<std::string> out;
  for (const std::string& card : Cards()) {
    const int fd = ::open(card.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) continue;
    if (drmModeRes* res = drmModeGetResources(fd)) {
      for (int i = 0; i < res->count_connectors; ++i) {
        drmModeConnector* c = drmModeGetConnector(fd, res->connectors[i]);
        if (!c) continue;
        std::string line = Cat(card, " ", ConnectorName(c), c->connection == DRM_MODE_CONNECTED ? "" : " (not connected)");
        for (int m = 0; m < c->count_modes; ++m)
          if (c->modes[m].type & DRM_MODE_TYPE_PREFERRED)
            line += Cat(" ", c->modes[m].hdisplay, "x", c->modes[m].vdisplay, "@", c->modes[m].vrefresh, " preferred");
        out.push_back(line);
        drmModeFreeConnector(c);
      }
      drmModeFreeResources(res);
    }
    ::close(fd);
  }
  return out;
}

std::string Describe() {
  std::ostringstream out;
  const auto outputs = ListOutputs();
  out << "DRM outputs (kms projector):" << (outputs.empty() ? " none" : "") << '\n';
  for (const auto& o : outputs) out << "  " << o << '\n';
  return out.str();
}

}  // namespace sherd::kms
