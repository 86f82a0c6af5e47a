// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The DLPC350's USB HID protocol (TI DLP LightCrafter 4500, VID 0451 PID 6401), as pure
// functions: 64-byte reports of a 4-byte header (flags, sequence, little-endian length),
// the 2-byte command (CMD3 then CMD2 on the wire) and its data; longer messages go on in
// further reports of raw data. Replies carry the same header, with a NACK flag for a
// command the controller refused.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sherd::dlpc350 {

constexpr std::uint16_t kVendor = 0x0451, kProduct = 0x6401;
constexpr std::size_t kReport = 64;
using Report = std::array<std::uint8_t, kReport>;

struct Command {
  std::uint8_t cmd2, cmd3;
  const char* name;
  std::uint16_t Code() const { return std::uint16_t(cmd2 << 8 | cmd3); }
};
// The commands a pattern sequence needs (DLPC350 programmer's guide, USB command table).
inline constexpr Command kDisplayMode{0x1A, 0x1B, "DISP_MODE"};          // 0 video, 1 pattern sequence
inline constexpr Command kPatternSource{0x1A, 0x22, "PAT_DISP_MODE"};    // 0 video port, 3 flash
inline constexpr Command kTriggerMode{0x1A, 0x23, "PAT_TRIG_MODE"};      // 0 VSYNC, 1 internal/external
inline constexpr Command kStartStop{0x1A, 0x24, "PAT_START_STOP"};       // 0 stop, 1 pause, 2 start
inline constexpr Command kExposurePeriod{0x1A, 0x29, "PAT_EXPO_PRD"};    // exposure us, period us (u32 each)
inline constexpr Command kPatternConfig{0x1A, 0x31, "PAT_CONFIG"};       // entries-1, repeat, trig-out2 pats-1, images-1
inline constexpr Command kMailboxAddress{0x1A, 0x32, "MBOX_ADDRESS"};
inline constexpr Command kMailboxControl{0x1A, 0x33, "MBOX_CONTROL"};    // 0 close, 1 pattern LUT, 2 image LUT
inline constexpr Command kMailboxData{0x1A, 0x34, "MBOX_DATA"};
inline constexpr Command kValidate{0x1A, 0x1A, "LUT_VALID"};
inline constexpr Command kTriggerOut1{0x1A, 0x1D, "TRIG_OUT1_CTL"};      // invert, rising delay, falling delay
inline constexpr Command kVersion{0x02, 0x05, "GET_VERSION"};
const Command* FindCommand(std::uint16_t code);  // nullptr when not one of the above

// A write (reply = an ACK or NACK asked for) or a read request, as the reports to send.
std::vector<Report> EncodeWrite(const Command& c, const std::vector<std::uint8_t>& data, std::uint8_t sequence,
                                bool want_ack = true);
Report EncodeRead(const Command& c, std::uint8_t sequence);

struct Message {
  bool read = false, reply_wanted = false, nack = false;
  std::uint8_t sequence = 0;
  std::uint16_t command = 0;  // requests only
  std::vector<std::uint8_t> data;
};
// The first report of a message; `length` says how many more bytes follow in continuation
// reports (append them with Continue). Throws Error on a malformed header.
Message DecodeRequest(const Report& r, std::size_t* remaining);
void Continue(const Report& r, Message* m, std::size_t* remaining);
Report EncodeReply(std::uint8_t sequence, bool nack, const std::vector<std::uint8_t>& data);
Message DecodeReply(const Report& r);

// One pattern LUT entry (24 bits, sent as 3 little-endian bytes).
struct LutEntry {
  int trigger = 0;        // 0 internal, 1 external rising, 2 external falling, 3 none (continue)
  int pattern = 0;        // bit-plane group within the 24-bit frame (0..24)
  int bit_depth = 8;      // 1..8
  int leds = 7;           // b0 red, b1 green, b2 blue
  bool invert = false, insert_black = true, buffer_swap = false, trigger_out_previous = false;
};
std::uint32_t LutWord(const LutEntry& e);  // throws InputError on out-of-range fields
LutEntry FromLutWord(std::uint32_t w);

// What the LUT_VALID status byte says is wrong (bits 0-1 errors, 2-4 warnings); empty
// when valid. ValidationFailed: an error bit is set.
std::string ValidationProblems(std::uint8_t status);
inline bool ValidationFailed(std::uint8_t status) { return status & 0x03; }
bool ValidationBusy(std::uint8_t status);

}  // namespace sherd::dlpc350
