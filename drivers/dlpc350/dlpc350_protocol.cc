// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/dlpc350/dlpc350_protocol.h"

#include <algorithm>

#include "common/base/error.h"

namespace sherd::dlpc350 {
namespace {

constexpr std::uint8_t kRead = 0x80, kReply = 0x40, kNack = 0x20;
constexpr std::size_t kHeader = 4;

void Header(Report* r, std::uint8_t flags, std::uint8_t seq, std::size_t length) {
  (*r)[0] = flags;
  (*r)[1] = seq;
  (*r)[2] = std::uint8_t(length & 0xff);
  (*r)[3] = std::uint8_t(length >> 8);
}

}  // namespace

const Command* FindCommand(std::uint16_t code) {
  static const Command* all[] = {&kDisplayMode,   &kPatternSource, &kTriggerMode,   &kStartStop,  &kExposurePeriod,
                                 &kPatternConfig, &kMailboxAddress, &kMailboxControl, &kMailboxData, &kValidate,
                                 &kTriggerOut1,   &kVersion};
  for (const Command* c : all)
    if (c->Code() == code) return c;
  return nullptr;
}

std::vector<Report> EncodeWrite(const Command& c, const std::vector<std::uint8_t>& data, std::uint8_t seq, bool want_ack) {
  // The command's two bytes count in the length; the data follows them.
  std::vector<std::uint8_t> body = {c.cmd3, c.cmd2};
  body.insert(body.end(), data.begin(), data.end());
  SHERD_CHECK_INPUT(body.size() <= 0xffff, c.name, ": ", data.size(), " bytes do not fit one message");
  std::vector<Report> out(1);
  out[0].fill(0);
  Header(&out[0], want_ack ? kReply : 0, seq, body.size());
  const std::size_t first = std::min(body.size(), kReport - kHeader);
  std::copy_n(body.begin(), first, out[0].begin() + kHeader);
  for (std::size_t at = first; at < body.size(); at += kReport) {
    Report r{};
    std::copy_n(body.begin() + long(at), std::min(kReport, body.size() - at), r.begin());
    out.push_back(r);
  }
  return out;
}

Report EncodeRead(const Command& c, std::uint8_t seq) {
  Report r{};
  Header(&r, kRead | kReply, seq, 2);
  r[4] = c.cmd3;
  r[5] = c.cmd2;
  return r;
}

Message DecodeRequest(const Report& r, std::size_t* remaining) {
  Message m;
  m.read = r[0] & kRead;
  m.reply_wanted = r[0] & kReply;
  m.sequence = r[1];
  const std::size_t length = std::size_t(r[2]) | std::size_t(r[3]) << 8;
  if (length < 2) throw Error(Cat("DLPC350 request of length ", length, ": no command"));
  m.command = std::uint16_t(r[5] << 8 | r[4]);
  const std::size_t here = std::min(length, kReport - kHeader);
  m.data.assign(r.begin() + kHeader + 2, r.begin() + long(kHeader + here));
  *remaining = length - here;
  return m;
}

void Continue(const Report& r, Message* m, std::size_t* remaining) {
  const std::size_t n = std::min(*remaining, kReport);
  m->data.insert(m->data.end(), r.begin(), r.begin() + long(n));
  *remaining -= n;
}

Report EncodeReply(std::uint8_t seq, bool nack, const std::vector<std::uint8_t>& data) {
  Report r{};
  Header(&r, nack ? kNack : 0, seq, data.size());
  std::copy_n(data.begin(), std::min(data.size(), kReport - kHeader), r.begin() + kHeader);
  return r;
}

Message DecodeReply(const Report& r) {
  Message m;
  m.nack = r[0] & kNack;
  m.sequence = r[1];
  const std::size_t length = std::min(std::size_t(r[2]) | std::size_t(r[3]) << 8, kReport - kHeader);
  m.data.assign(r.begin() + kHeader, r.begin() + long(kHeader + length));
  return m;
}

std::uint32_t LutWord(const LutEntry& e) {
  SHERD_CHECK_INPUT(e.trigger >= 0 && e.trigger <= 3, "LUT trigger ", e.trigger, " is not 0..3");
  SHERD_CHECK_INPUT(e.pattern >= 0 && e.pattern <= 24, "LUT pattern number ", e.pattern, " is not 0..24");
  SHERD_CHECK_INPUT(e.bit_depth >= 1 && e.bit_depth <= 8, "LUT bit depth ", e.bit_depth, " is not 1..8");
  SHERD_CHECK_INPUT(e.leds >= 0 && e.leds <= 7, "LUT LED selection ", e.leds, " is not 0..7");
  SHERD_CHECK_INPUT(!(e.insert_black && e.trigger_out_previous),
                    "a LUT entry cannot both insert black and share the previous trigger out");
  return std::uint32_t(e.trigger) | std::uint32_t(e.pattern) << 2 | std::uint32_t(e.bit_depth) << 8 |
         std::uint32_t(e.leds) << 12 | std::uint32_t(e.invert) << 16 | std::uint32_t(e.insert_black) << 17 |
         std::uint32_t(e.buffer_swap) << 18 | std::uint32_t(e.trigger_out_previous) << 19;
}

LutEntry FromLutWord(std::uint32_t w) {
  LutEntry e;
  e.trigger = int(w & 3);
  e.pattern = int(w >> 2 & 0x3f);
  e.bit_depth = int(w >> 8 & 0xf);
  e.leds = int(w >> 12 & 7);
  e.invert = w >> 16 & 1;
  e.insert_black = w >> 17 & 1;
  e.buffer_swap = w >> 18 & 1;
  e.trigger_out_previous = w >> 19 & 1;
  return e;
}

std::string ValidationProblems(std::uint8_t s) {
  static const char* bits[] = {"the exposure or frame period is invalid",
                               "a pattern number in the LUT is invalid",
                               "warning: a continued TRIG_OUT_1 or overlapping black sectors",
                               "warning: no post (black) vector before an externally triggered one",
                               "warning: frame period and exposure differ by less than 230 us"};
  std::string out;
  for (int b = 0; b < 5; ++b)
    if (s & (1u << b)) out += (out.empty() ? "" : "; ") + std::string(bits[b]);
  return out;
}

bool ValidationBusy(std::uint8_t s) { return s & 0x80; }

}  // namespace sherd::dlpc350
