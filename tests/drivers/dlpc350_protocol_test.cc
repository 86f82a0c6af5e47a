// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/dlpc350/dlpc350_protocol.h"

#include <gtest/gtest.h>

#include "common/base/error.h"

namespace sherd::dlpc350 {
namespace {

TEST(Dlpc350Protocol, AWriteIsHeaderCommandAndData) {
  const auto r = EncodeWrite(kExposurePeriod, {1, 2, 3, 4, 5, 6, 7, 8}, 9);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0][0], 0x40);  // write, reply wanted
  EXPECT_EQ(r[0][1], 9);
  EXPECT_EQ(r[0][2], 10);  // 2 command bytes + 8 data
  EXPECT_EQ(r[0][3], 0);
  EXPECT_EQ(r[0][4], 0x29);  // CMD3 first
  EXPECT_EQ(r[0][5], 0x1A);
  EXPECT_EQ(r[0][6], 1);
  EXPECT_EQ(r[0][13], 8);
  std::size_t more = 99;
  const Message m = DecodeRequest(r[0], &more);
  EXPECT_EQ(more, 0u);
  EXPECT_FALSE(m.read);
  EXPECT_TRUE(m.reply_wanted);
  EXPECT_EQ(m.command, 0x1A29);
  EXPECT_EQ(m.data, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_STREQ(FindCommand(m.command)->name, "PAT_EXPO_PRD");
}

TEST(Dlpc350Protocol, LongMessagesGoOnInRawReports) {
  std::vector<std::uint8_t> lut(3 * 40);
  for (std::size_t i = 0; i < lut.size(); ++i) lut[i] = std::uint8_t(i);
  const auto r = EncodeWrite(kMailboxData, lut, 1);
  ASSERT_EQ(r.size(), 2u);  // 4 + 2 + 58 in the first, 62 in the second
  std::size_t more = 0;
  Message m = DecodeRequest(r[0], &more);
  EXPECT_EQ(more, 62u);  // 122 bytes of body, 60 in the first report
  Continue(r[1], &m, &more);
  EXPECT_EQ(more, 0u);
  EXPECT_EQ(m.data, lut);
}

TEST(Dlpc350Protocol, RepliesAndReads) {
  const Report read = EncodeRead(kValidate, 4);
  EXPECT_EQ(read[0], 0xC0);
  EXPECT_EQ(read[2], 2);
  std::size_t more = 0;
  EXPECT_TRUE(DecodeRequest(read, &more).read);
  const Message ok = DecodeReply(EncodeReply(4, false, {0x00}));
  EXPECT_FALSE(ok.nack);
  EXPECT_EQ(ok.sequence, 4);
  EXPECT_EQ(ok.data, std::vector<std::uint8_t>{0});
  EXPECT_TRUE(DecodeReply(EncodeReply(5, true, {})).nack);
}

TEST(Dlpc350Protocol, LutWordsFollowTheGuidesLayout) {
  LutEntry e;
  e.trigger = 1;
  e.pattern = 2;
  e.bit_depth = 8;
  e.leds = 7;
  e.insert_black = true;
  e.buffer_swap = true;
  const std::uint32_t w = LutWord(e);
  EXPECT_EQ(w, 1u | 2u << 2 | 8u << 8 | 7u << 12 | 1u << 17 | 1u << 18);
  const LutEntry back = FromLutWord(w);
  EXPECT_EQ(back.pattern, 2);
  EXPECT_TRUE(back.buffer_swap);
  EXPECT_FALSE(back.invert);
  e.pattern = 30;
  EXPECT_THROW(LutWord(e), InputError);
  e.pattern = 0;
  e.trigger_out_previous = true;  // cannot share a trigger out with a black fill
  EXPECT_THROW(LutWord(e), InputError);
}

TEST(Dlpc350Protocol, ValidationStatusSaysWhatIsWrong) {
  EXPECT_EQ(ValidationProblems(0), "");
  EXPECT_FALSE(ValidationFailed(0x10));
  EXPECT_TRUE(ValidationFailed(0x01));
  EXPECT_NE(ValidationProblems(0x03).find("exposure or frame period is invalid; a pattern number"), std::string::npos);
  EXPECT_TRUE(ValidationBusy(0x80));
}

}  // namespace
}  // namespace sherd::dlpc350
