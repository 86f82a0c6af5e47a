// SPDX-License-Identifier: GPL-3.0-or-later
// Reading a user's JSON: every failure an InputError naming the key.
#include "common/base/json_util.h"

#include <gtest/gtest.h>

namespace sherd {
namespace {

std::string ErrorOf(const nlohmann::json& j) {
  try {
    (void)JsonGet<int>(j, "width", "calibration.json: cameras[0]");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonGet, AWholeNumberOutOfRangeOrAFractionIsNamed) {
  EXPECT_EQ(JsonGet<int>({{"width", 1280}}, "width", "x"), 1280);
  EXPECT_EQ(JsonGet<double>({{"width", 1280}}, "width", "x"), 1280.0);
  // Found by the calibration fuzzer: a float the type cannot hold was converted with
  // undefined behaviour.
  EXPECT_EQ(ErrorOf({{"width", 1.3e114}}),
            "calibration.json: cameras[0].width: expected a whole number in the range of its use, got 1.3e+114");
  EXPECT_NE(ErrorOf({{"width", 12.5}}).find("expected a whole number"), std::string::npos);
  EXPECT_NE(ErrorOf({{"width", 4294967296LL}}).find("expected a whole number"), std::string::npos);
  EXPECT_EQ(ErrorOf({{"width", "wide"}}), "calibration.json: cameras[0].width: wrong type (string)");
  EXPECT_EQ(JsonGet<int>({{"width", 1280.0}}, "width", "x"), 1280);  // some writers give integers so
  EXPECT_EQ(ErrorOf(nlohmann::json::object()), "calibration.json: cameras[0]: missing key 'width'");
  EXPECT_THROW((void)JsonGet<unsigned>({{"n", -1}}, "n", "x"), InputError);
  EXPECT_EQ(JsonGetOr<int>({{"n", nullptr}}, "n", 7, "x"), 7);
}

}  // namespace
}  // namespace sherd
