// SPDX-License-Identifier: GPL-3.0-or-later
// The DLPC350 backend against a USB device: a HID gadget on the kernel's dummy_hcd with
// the LightCrafter's IDs, answered by a responder thread of this test that checks each
// command and replies as the controller does (ACK, NACK, validation status). libusb sees a
// real USB device on a real bus. Runs inside the test kernel (tests/kernel/run.sh).
#include "drivers/builtin_backends.h"
#include "drivers/dlpc350/dlpc350_projector.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "common/base/error.h"

namespace sherd::dlpc350 {
namespace {

namespace fs = std::filesystem;
const fs::path kGadgets = "/sys/kernel/config/usb_gadget";

void Put(const fs::path& p, const std::string& v) {
  std::ofstream f(p, std::ios::binary);
  f << v;
}

// A vendor-defined HID interface with 64-byte input and output reports and no report IDs.
const std::string kReportDescriptor = std::string("\x06\x00\xff\x09\x01\xa1\x01\x15\x00\x26\xff\x00\x75\x08\x95\x40"
                                                  "\x09\x01\x81\x02\x09\x01\x91\x02\xc0",
                                                  25);

// Whether the host side has enumerated a 0451:6401 device (sysfs, as libusb finds it).
bool HostSeesTheUnit() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/sys/bus/usb/devices", ec)) {
    std::ifstream v(e.path() / "idVendor"), p(e.path() / "idProduct");
    std::string vendor, product;
    if (v >> vendor && p >> product && vendor == "0451" && product == "6401") return true;
  }
  return false;
}

// Polls `done` every 50 ms for up to `seconds`: a loaded machine enumerates slowly.
template <typename F>
bool WaitFor(F done, double seconds) {
  for (int i = 0; i < int(seconds * 20); ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return done();
}

class Gadget {
 public:
  Gadget() {
    if (!fs::exists(kGadgets) || !fs::exists("/sys/class/udc")) return;
    std::string udc;
    for (const auto& e : fs::directory_iterator("/sys/class/udc")) udc = e.path().filename();
    if (udc.empty()) return;
    dir_ = kGadgets / "dlpc350";
    fs::create_directory(dir_);
    Put(dir_ / "idVendor", "0x0451");
    Put(dir_ / "idProduct", "0x6401");
    fs::create_directories(dir_ / "strings/0x409");
    Put(dir_ / "strings/0x409/product", "DLPC350");
    fs::create_directories(dir_ / "functions/hid.usb0");
    Put(dir_ / "functions/hid.usb0/protocol", "0");
    Put(dir_ / "functions/hid.usb0/subclass", "0");
    Put(dir_ / "functions/hid.usb0/report_length", "64");
    Put(dir_ / "functions/hid.usb0/report_desc", kReportDescriptor);
    fs::create_directories(dir_ / "configs/c.1");
    fs::create_symlink(dir_ / "functions/hid.usb0", dir_ / "configs/c.1/hid.usb0");
    Put(dir_ / "UDC", udc);
    // The gadget's node, then the host side's enumeration (its configuration and the HID
    // interface a moment later), however long a loaded machine takes.
    ok_ = WaitFor([] { return fs::exists("/dev/hidg0"); }, 10);
    enumerated_ = ok_ && WaitFor(HostSeesTheUnit, 10);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  ~Gadget() {
    if (dir_.empty()) return;
    std::error_code ec;
    Put(dir_ / "UDC", "\n");
    WaitFor([] { return !HostSeesTheUnit(); }, 5);  // gone before the next case binds another
    fs::remove(dir_ / "configs/c.1/hid.usb0", ec);
    fs::remove(dir_ / "configs/c.1", ec);
    fs::remove(dir_ / "functions/hid.usb0", ec);
    fs::remove(dir_ / "strings/0x409", ec);
    fs::remove(dir_, ec);
  }
  bool ok() const { return ok_; }
  bool enumerated() const { return enumerated_; }

 private:
  fs::path dir_;
  bool ok_ = false, enumerated_ = false;
};

// The controller's side: ACKs writes it accepts, NACKs the command it is told to refuse,
// answers LUT_VALID reads with `validation` (busy once first, as the real one is).
class Responder {
 public:
  explicit Responder(std::uint16_t refuse = 0, std::uint8_t validation = 0) : refuse_(refuse), validation_(validation) {
    fd_ = ::open("/dev/hidg0", O_RDWR);
    thread_ = std::thread([this] { Run(); });
  }
  ~Responder() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  std::vector<Message> Log() {
    std::lock_guard lock(m_);
    return log_;
  }

 private:
  void Run() {
    std::size_t more = 0;
    Message msg;
    bool busy_once = true;
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      Report r{};
      if (::read(fd_, r.data(), r.size()) != ssize_t(r.size())) continue;
      if (more > 0) {
        Continue(r, &msg, &more);
      } else {
        msg = DecodeRequest(r, &more);
      }
      if (more > 0) continue;
      {
        std::lock_guard lock(m_);
        log_.push_back(msg);
      }
      if (!msg.reply_wanted) continue;
      std::vector<std::uint8_t> data;
      bool nack = msg.command == refuse_ || !FindCommand(msg.command);
      if (msg.read && msg.command == kValidate.Code()) {
        data = {std::uint8_t(busy_once ? 0x80 : validation_)};
        busy_once = false;
      }
      const Report reply = EncodeReply(msg.sequence, nack, data);
      if (::write(fd_, reply.data(), reply.size()) != ssize_t(reply.size())) ADD_FAILURE() << "reply not written";
    }
  }

  std::uint16_t refuse_;
  std::uint8_t validation_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::mutex m_;
  std::vector<Message> log_;
  std::thread thread_;
};

#define REQUIRE_GADGET(g)                                                                                    \
  Gadget g;                                                                                                  \
  if (!g.ok()) GTEST_SKIP() << "no USB gadget (dummy_hcd, libcomposite, usb_f_hid); runs in tests/kernel/run.sh"; \
  ASSERT_TRUE(g.enumerated()) << "the host side did not enumerate the gadget 0451:6401 within 10 s"

std::vector<cv::Mat> Patterns(int n) { return std::vector<cv::Mat>(std::size_t(n), cv::Mat(1140, 912, CV_8U, cv::Scalar(0))); }

SequenceTiming Timing() {
  SequenceTiming t;
  t.exposure_us = 8000;
  t.period_us = 8333;
  return t;
}

TEST(Dlpc350Projector, StartsASequenceInTheGuidesOrder) {
  REQUIRE_GADGET(gadget);
  Responder controller;
  auto proj = OpenProjector({});
  EXPECT_TRUE(proj->Info().hardware_trigger);
  EXPECT_NE(DescribeHardware().find("DLPC350 units (USB 0451:6401):\n  bus "), std::string::npos) << DescribeHardware();
  proj->Upload(Patterns(7));
  proj->StartSequence(Timing());
  const auto log = controller.Log();
  std::vector<std::string> names;
  for (const Message& m : log) names.push_back(std::string(FindCommand(m.command)->name) + (m.read ? "?" : ""));
  const std::vector<std::string> expected = {"PAT_START_STOP", "DISP_MODE",    "PAT_DISP_MODE", "PAT_TRIG_MODE",
                                             "PAT_EXPO_PRD",   "TRIG_OUT1_CTL", "PAT_CONFIG",    "MBOX_CONTROL",
                                             "MBOX_ADDRESS",   "MBOX_DATA",     "MBOX_CONTROL",  "LUT_VALID",
                                             "LUT_VALID?",     "LUT_VALID?",    "PAT_START_STOP"};
  EXPECT_EQ(names, expected);
  ASSERT_EQ(log.size(), expected.size());
  EXPECT_EQ(log[1].data, std::vector<std::uint8_t>{1});  // pattern mode
  EXPECT_EQ(log[4].data, (std::vector<std::uint8_t>{0x40, 0x1f, 0, 0, 0x8d, 0x20, 0, 0}));  // 8000 us, 8333 us
  EXPECT_EQ(log[6].data, (std::vector<std::uint8_t>{6, 0, 6, 2}));  // 7 entries, once, 3 frames
  ASSERT_EQ(log[9].data.size(), 21u);  // 7 LUT words of 3 bytes, across two reports
  for (int k = 0; k < 7; ++k) {
    const std::uint32_t w = log[9].data[3 * k] | log[9].data[3 * k + 1] << 8 | log[9].data[3 * k + 2] << 16;
    const LutEntry e = FromLutWord(w);
    EXPECT_EQ(e.pattern, k % 3);
    EXPECT_EQ(e.bit_depth, 8);
    EXPECT_EQ(e.buffer_swap, k % 3 == 0);
  }
  EXPECT_EQ(log.back().data, std::vector<std::uint8_t>{2});  // start
  proj->Stop();
}

TEST(Dlpc350Projector, ANackNamesTheCommand) {
  REQUIRE_GADGET(gadget);
  Responder controller(kExposurePeriod.Code());
  auto proj = OpenProjector({});
  proj->Upload(Patterns(3));
  try {
    proj->StartSequence(Timing());
    FAIL() << "a refused command went unnoticed";
  } catch (const DeviceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::kNotConfigured);
    EXPECT_NE(std::string(e.what()).find("PAT_EXPO_PRD (0x1A29): the controller refused it (NACK)"), std::string::npos)
        << e.what();
  }
}

TEST(Dlpc350Projector, AnInvalidLutIsRefusedBeforeStarting) {
  REQUIRE_GADGET(gadget);
  Responder controller(0, 0x02);
  auto proj = OpenProjector({});
  proj->Upload(Patterns(3));
  try {
    proj->StartSequence(Timing());
    FAIL() << "started with an invalid LUT";
  } catch (const DeviceFault& e) {
    EXPECT_NE(std::string(e.what()).find("the pattern LUT is invalid: a pattern number in the LUT is invalid"),
              std::string::npos)
        << e.what();
  }
  const auto log = controller.Log();
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.back().command, kStartStop.Code()) << "no start after a failed validation";
}

TEST(Dlpc350Projector, TimingTheControllerCannotDoIsRefusedHere) {
  REQUIRE_GADGET(gadget);
  Responder controller;
  auto proj = OpenProjector({});
  proj->Upload(Patterns(3));
  SequenceTiming t = Timing();
  t.period_us = 8100;  // exposure neither equal nor 230 us shorter
  EXPECT_THROW(proj->StartSequence(t), DeviceFault);
  EXPECT_TRUE(controller.Log().empty()) << "nothing sent for a timing that cannot work";
}

TEST(Dlpc350Projector, TheUnitIsChosenByBusAndAddress) {
  REQUIRE_GADGET(gadget);
  Responder controller;
  const std::vector<std::string> units = ListUnits();
  ASSERT_EQ(units.size(), 1u);
  int bus = 0, address = 0;
  ASSERT_EQ(std::sscanf(units[0].c_str(), "bus %d address %d", &bus, &address), 2) << units[0];
  {
    // As the rig file's projector.usb_bus and usb_address reach the backend.
    auto proj = OpenProjector(Dlpc350Params::FromJson({{"usb_bus", bus}, {"usb_address", address}}));
    EXPECT_EQ(proj->Id(), Cat("projector DLPC350 (USB bus ", bus, " address ", address, ")"));
  }
  try {
    OpenProjector(Dlpc350Params::FromJson({{"usb_bus", bus}, {"usb_address", address + 1}}));
    FAIL() << "opened a unit at an address where there is none";
  } catch (const DeviceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::kDisconnected);
    EXPECT_NE(std::string(e.what()).find(Cat("no USB device 0451:6401 on bus ", bus, " at address ", address + 1)),
              std::string::npos)
        << e.what();
  }
}

TEST(Dlpc350Projector, AbsentIsADisconnect) {
  // No gadget: nothing with the LightCrafter's IDs on any bus.
  try {
    OpenProjector({});
    FAIL();
  } catch (const DeviceFault& e) {
    EXPECT_EQ(e.kind(), FaultKind::kDisconnected);
    EXPECT_NE(std::string(e.what()).find("no USB device 0451:6401"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sherd::dlpc350
