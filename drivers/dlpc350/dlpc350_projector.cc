// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/dlpc350/dlpc350_projector.h"

#include <libusb.h>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/base/error.h"

namespace sherd::dlpc350 {
namespace {

std::string Hex(std::uint16_t code) {
  std::ostringstream s;
  s << "0x" << std::hex << std::uppercase << std::setw(4) << std::setfill('0') << code;
  return s.str();
}

// A LightCrafter 4500's controller, by its USB IDs.
bool IsUnit(libusb_device* dev) {
  libusb_device_descriptor d{};
  return libusb_get_device_descriptor(dev, &d) == 0 && d.idVendor == kVendor && d.idProduct == kProduct;
}

FaultKind KindOf(int libusb_error) {
  if (libusb_error == LIBUSB_ERROR_NO_DEVICE) return FaultKind::kDisconnected;
  return libusb_error == LIBUSB_ERROR_TIMEOUT ? FaultKind::kTimeout : FaultKind::kIo;
}

std::vector<std::uint8_t> U32(std::uint32_t a, std::uint32_t b) {
  std::vector<std::uint8_t> v;
  for (std::uint32_t x : {a, b})
    for (int i = 0; i < 4; ++i) v.push_back(std::uint8_t(x >> (8 * i)));
  return v;
}

class Projector final : public Dlpc350Projector {
 public:
  explicit Projector(const Dlpc350Params& p) : p_(p) {
    if (int r = libusb_init(&ctx_); r != 0) throw Fault(FaultKind::kIo, Cat("libusb: ", libusb_error_name(r)));
    try {
      Open();
    } catch (...) {
      if (handle_) libusb_close(handle_);
      libusb_exit(ctx_);
      throw;
    }
  }
  ~Projector() override {
    libusb_release_interface(handle_, interface_);
    libusb_close(handle_);
    libusb_exit(ctx_);
  }

  std::string Id() const override { return Cat("projector DLPC350 (USB bus ", bus_, " address ", address_, ")"); }
  ProjectorInfo Info() const override { return {912, 1140, 120, true}; }  // the DMD; 8-bit patterns at up to 120 Hz

  void Upload(const std::vector<cv::Mat>& patterns) override {
    if (patterns.empty() || patterns.size() > 128)
      throw Fault(FaultKind::kNotConfigured, Cat(patterns.size(), " patterns: the LUT takes 1 to 128"));
    // Three 8-bit patterns per 24-bit video frame (bit planes G, R, B in the controller's
    // numbering 0, 1, 2); a new frame (buffer swap) every third pattern.
    lut_.clear();
    for (std::size_t k = 0; k < patterns.size(); ++k) {
      LutEntry e;
      e.trigger = k == 0 ? 0 : 3;
      e.pattern = int(k % 3);
      e.bit_depth = 8;
      e.leds = 7;
      e.insert_black = true;
      e.buffer_swap = k % 3 == 0;
      lut_.push_back(e);
    }
  }
  int PatternCount() const override { return int(lut_.size()); }
  std::vector<LutEntry> Lut() const override { return lut_; }

  void Show(int) override {
    throw Fault(FaultKind::kNotConfigured, "shows patterns only as a triggered sequence (StartSequence)");
  }

  void StartSequence(const SequenceTiming& t) override {
    if (lut_.empty()) throw Fault(FaultKind::kNotConfigured, "StartSequence before Upload");
    const auto exposure = std::uint32_t(std::lround(t.exposure_us)), period = std::uint32_t(std::lround(t.period_us));
    if (exposure != period && exposure + 230 > period)
      throw Fault(FaultKind::kNotConfigured, Cat("exposure ", exposure, " us and period ", period,
                                                 " us: equal, or the exposure at least 230 us shorter"));
    Write(kStartStop, {0});
    Write(kDisplayMode, {1});
    Write(kPatternSource, {0});
    Write(kTriggerMode, {1});
    Write(kExposurePeriod, U32(exposure, period));
    Write(kTriggerOut1, {0, 0xBB, 0xBB});  // active high, no edge delays (0xBB is 0 us)
    const auto n = std::uint8_t(lut_.size() - 1);
    const auto frames = std::uint8_t((lut_.size() + 2) / 3 - 1);
    Write(kPatternConfig, {n, 0, n, frames});
    Write(kMailboxControl, {1});
    Write(kMailboxAddress, {0});
    std::vector<std::uint8_t> words;
    for (const LutEntry& e : lut_) {
      const std::uint32_t w = LutWord(e);
      words.insert(words.end(), {std::uint8_t(w), std::uint8_t(w >> 8), std::uint8_t(w >> 16)});
    }
    Write(kMailboxData, words);
    Write(kMailboxControl, {0});
    Write(kValidate, {0});
    std::uint8_t status = 0x80;
    for (int i = 0; i < 100 && ValidationBusy(status); ++i) {
      const auto r = Read(kValidate);
      status = r.empty() ? 0x80 : r[0];
    }
    if (ValidationBusy(status)) throw Fault(FaultKind::kTimeout, "LUT validation did not finish");
    if (ValidationFailed(status))
      throw Fault(FaultKind::kNotConfigured, Cat("the pattern LUT is invalid: ", ValidationProblems(status)));
    Write(kStartStop, {2});
  }

  void Stop() override { Write(kStartStop, {0}); }

 private:
  DeviceFault Fault(FaultKind k, const std::string& what) const { return DeviceFault(Id(), k, what); }

  void Open() {
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx_, &list);
    libusb_device* found = nullptr;
    for (ssize_t i = 0; i < n && !found; ++i) {
      if (!IsUnit(list[i])) continue;
      const int b = libusb_get_bus_number(list[i]), a = libusb_get_device_address(list[i]);
      if ((p_.bus < 0 || p_.bus == b) && (p_.address < 0 || p_.address == a)) found = list[i], bus_ = b, address_ = a;
    }
    if (found) {
      if (int r = libusb_open(found, &handle_); r != 0) {
        libusb_free_device_list(list, 1);
        throw Fault(r == LIBUSB_ERROR_ACCESS ? FaultKind::kNotConfigured : FaultKind::kIo,
                    Cat("open: ", libusb_error_name(r), r == LIBUSB_ERROR_ACCESS ? " (no permission: a udev rule for 0451:6401?)" : ""));
      }
      FindEndpoints(found);
    }
    libusb_free_device_list(list, 1);
    if (!found)
      throw DeviceFault("projector DLPC350", FaultKind::kDisconnected,
                        Cat("no USB device 0451:6401", p_.bus >= 0 ? Cat(" on bus ", p_.bus) : "",
                            p_.address >= 0 ? Cat(" at address ", p_.address) : "", " (is it powered and plugged in?)"));
    libusb_set_auto_detach_kernel_driver(handle_, 1);  // the kernel's usbhid takes it otherwise
    if (int r = libusb_claim_interface(handle_, interface_); r != 0)
      throw Fault(FaultKind::kIo, Cat("claiming interface ", interface_, ": ", libusb_error_name(r)));
    // A report left from before we opened it would pass for the first reply: drop them.
    for (int i = 0; i < 16; ++i) {
      Report r{};
      int done = 0;
      if (libusb_interrupt_transfer(handle_, in_, r.data(), int(r.size()), &done, 50) != 0) break;
    }
  }

  void FindEndpoints(libusb_device* dev) {
    libusb_config_descriptor* cfg = nullptr;
    if (libusb_get_active_config_descriptor(dev, &cfg) != 0) return;
    for (int i = 0; i < cfg->bNumInterfaces; ++i)
      for (int a = 0; a < cfg->interface[i].num_altsetting; ++a) {
        const libusb_interface_descriptor& alt = cfg->interface[i].altsetting[a];
        for (int e = 0; e < alt.bNumEndpoints; ++e) {
          const libusb_endpoint_descriptor& ep = alt.endpoint[e];
          if ((ep.bmAttributes & 3) != LIBUSB_TRANSFER_TYPE_INTERRUPT) continue;
          interface_ = alt.bInterfaceNumber;
          (ep.bEndpointAddress & LIBUSB_ENDPOINT_IN ? in_ : out_) = ep.bEndpointAddress;
        }
      }
    libusb_free_config_descriptor(cfg);
  }

  void Send(const Report& r, const Command& c) {
    int done = 0;
    Report copy = r;
    const int e = libusb_interrupt_transfer(handle_, out_, copy.data(), int(copy.size()), &done, p_.timeout_ms);
    if (e != 0 || done != int(copy.size()))
      throw Fault(KindOf(e), Cat(c.name, " (", Hex(c.Code()), "): sending: ", libusb_error_name(e)));
  }

  // The reply to message `seq`; replies to earlier messages (one that timed out and
  // answered late) are skipped, a few at most.
  Message Receive(const Command& c, std::uint8_t seq) {
    for (int stale = 0;; ++stale) {
      Report r{};
      int done = 0;
      const int e = libusb_interrupt_transfer(handle_, in_, r.data(), int(r.size()), &done, p_.timeout_ms);
      if (e != 0)
        throw Fault(KindOf(e), Cat(c.name, " (", Hex(c.Code()), "): no reply: ", libusb_error_name(e)));
      Message m = DecodeReply(r);
      if (m.sequence != seq) {
        if (stale < 4) continue;
        throw Fault(FaultKind::kIo, Cat(c.name, " (", Hex(c.Code()), "): reply to message ", int(m.sequence), ", not ", int(seq)));
      }
      if (m.nack) throw Fault(FaultKind::kNotConfigured, Cat(c.name, " (", Hex(c.Code()), "): the controller refused it (NACK)"));
      return m;
    }
  }

  void Write(const Command& c, const std::vector<std::uint8_t>& data) {
    const std::uint8_t seq = seq_++;
    for (const Report& r : EncodeWrite(c, data, seq)) Send(r, c);
    Receive(c, seq);
  }

  std::vector<std::uint8_t> Read(const Command& c) {
    const std::uint8_t seq = seq_++;
    Send(EncodeRead(c, seq), c);
    return Receive(c, seq).data;
  }

  Dlpc350Params p_;
  libusb_context* ctx_ = nullptr;
  libusb_device_handle* handle_ = nullptr;
  int bus_ = -1, address_ = -1, interface_ = 0;
  unsigned char in_ = 0x81, out_ = 0x01;
  std::uint8_t seq_ = 0;
  std::vector<LutEntry> lut_;
};

}  // namespace

Dlpc350Params Dlpc350Params::FromJson(const nlohmann::json& j) {
  Dlpc350Params p;
  if (!j.is_object()) return p;
  p.bus = j.value("usb_bus", p.bus);
  p.address = j.value("usb_address", p.address);
  p.timeout_ms = j.value("timeout_ms", p.timeout_ms);
  SHERD_CHECK_INPUT(p.timeout_ms > 0, "projector timeout_ms must be positive");
  for (const int v : {p.bus, p.address})
    SHERD_CHECK_INPUT(v >= -1 && v <= 255, v, " is not a USB bus or address (1..255; -1: the first found)");
  return p;
}

std::unique_ptr<Dlpc350Projector> OpenProjector(const Dlpc350Params& params) { return std::make_unique<Projector>(params); }

void RegisterBackend() {
  using T = BackendKey::Type;
  RegisterProjectorBackend(
      "dlpc350",
      [](const nlohmann::json& p, BackendContext&) -> std::unique_ptr<sherd::Projector> {
        return OpenProjector(Dlpc350Params::FromJson(BackendSection(p, "projector")));
      },
      {{{"usb_bus", T::kInteger}, {"usb_address", T::kInteger}, {"timeout_ms", T::kInteger}},
       [](const nlohmann::json& s) { (void)Dlpc350Params::FromJson(s); }});
}

std::vector<std::string> ListUnits() {
  std::vector<std::string> out;
  libusb_context* ctx = nullptr;
  if (libusb_init(&ctx) != 0) return out;
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  for (ssize_t i = 0; i < n; ++i) {
    if (IsUnit(list[i]))
      out.push_back(Cat("bus ", int(libusb_get_bus_number(list[i])), " address ", int(libusb_get_device_address(list[i]))));
  }
  if (n >= 0) libusb_free_device_list(list, 1);
  libusb_exit(ctx);
  return out;
}

std::string Describe() {
  std::ostringstream out;
  const auto units = ListUnits();
  out << "DLPC350 units (USB 0451:6401):" << (units.empty() ? " none" : "") << '\n';
  for (const auto& u : units) out << "  " << u << '\n';
  return out.str();
}

}  // namespace sherd::dlpc350
