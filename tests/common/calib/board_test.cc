// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/calib/board.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"

namespace sherd {
namespace {

// The print itself, seen square on: every corner is where the board's frame puts it.
void ExpectPrintReadsBack(const BoardSpec& b) {
  const int px = 40, margin = 40;
  cv::Mat img(b.squares_y * px + 2 * margin, b.squares_x * px + 2 * margin, CV_8U, cv::Scalar(255));
  b.Print(px).copyTo(img(cv::Rect(margin, margin, b.squares_x * px, b.squares_y * px)));
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);  // a print is not aliased
  const BoardDetection d = DetectBoard(b, img);
  ASSERT_TRUE(d.ok()) << d.problem;
  EXPECT_EQ(int(d.ids.size()), b.CornerCount());
  for (std::size_t i = 0; i < d.ids.size(); ++i) {
    // A pixel's centre is at its integer coordinate, so the edge between pixels k-1 and k is at k - 0.5.
    const Eigen::Vector3d c = b.Corner(d.ids[i]) / b.square_mm * px;
    EXPECT_NEAR(d.pixels[i].x, margin + c.x() - 0.5, 0.1) << "corner " << d.ids[i];
    EXPECT_NEAR(d.pixels[i].y, margin + c.y() - 0.5, 0.1) << "corner " << d.ids[i];
  }
}

TEST(Board, CharucoPrintReadsBackInTheBoardFrame) { ExpectPrintReadsBack(BoardSpec{}); }

TEST(Board, OddCharucoPrintReadsBack) {
  BoardSpec b;
  b.squares_x = 7;
  b.squares_y = 5;
  ExpectPrintReadsBack(b);
}

TEST(Board, CheckerboardPrintReadsBack) {
  BoardSpec b;
  b.kind = BoardKind::kCheckerboard;
  b.squares_x = 10;
  b.squares_y = 7;
  ExpectPrintReadsBack(b);
}

TEST(Board, NoBoardIsAProblemNamed) {
  const cv::Mat grey(400, 600, CV_8U, cv::Scalar(128));
  const BoardDetection d = DetectBoard(BoardSpec{}, grey);
  EXPECT_FALSE(d.ok());
  EXPECT_NE(d.problem.find("markers found"), std::string::npos) << d.problem;
}

TEST(Board, SpecRoundTripsAndRefusesTheImpossible) {
  BoardSpec b;
  b.squares_x = 8;
  b.marker_mm = 14;
  const BoardSpec back = BoardSpec::FromJson(b.ToJson(), "board");
  EXPECT_EQ(back.ToJson(), b.ToJson());
  nlohmann::json big = b.ToJson();
  big["squares_x"] = 30;
  big["squares_y"] = 30;
  big["dictionary"] = "4X4_50";
  EXPECT_THROW(BoardSpec::FromJson(big, "board"), InputError);  // 450 markers from a dictionary of 50
  nlohmann::json wide = b.ToJson();
  wide["marker_mm"] = 25;
  EXPECT_THROW(BoardSpec::FromJson(wide, "board"), InputError);
}

}  // namespace
}  // namespace sherd
