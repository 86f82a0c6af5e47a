// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/board_steady.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "common/base/error.h"

namespace sherd {
namespace {

// A camera that plays frames: the board's print warped into the image at each frame's
// offset (none: no board in view).
class PlayingCamera : public Camera {
 public:
  explicit PlayingCamera(std::vector<std::optional<cv::Point2f>> offsets) : offsets_(std::move(offsets)) {}
  std::string Id() const override { return "playing"; }
  std::vector<CameraMode> Modes() const override { return {{800, 600, "GREY", 60}}; }
  void Configure(const CameraConfig&) override {}
  void Start() override {}
  void Stop() override {}
  CameraFrame Capture(std::chrono::milliseconds) override {
    if (next_ >= offsets_.size()) throw DeviceFault("camera playing", FaultKind::kTimeout, "no more frames");
    CameraFrame f;
    f.image = cv::Mat(600, 800, CV_8U, cv::Scalar(200));
    if (const auto& at = offsets_[next_]) {
      const cv::Mat print = BoardSpec{}.Print(40);  // 440 x 320
      cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, at->x, 0, 1, at->y);
      cv::warpAffine(print, f.image, m, f.image.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
    }
    f.sequence = next_++;
    return f;
  }
  std::size_t played() const { return next_; }

 private:
  std::vector<std::optional<cv::Point2f>> offsets_;
  std::size_t next_ = 0;
};

TEST(SteadyBoard, TakesThePoseOnceTheBoardIsStill) {
  const cv::Point2f a(100, 120);
  PlayingCamera cam({std::nullopt, std::nullopt, a, a + cv::Point2f(4, 0), a + cv::Point2f(8, 1), a + cv::Point2f(8, 1),
                     a + cv::Point2f(8, 1), a + cv::Point2f(8, 1)});
  std::vector<std::string> told;
  const SteadyBoard s = WaitForSteadyBoard(cam, BoardSpec{}, {}, {}, [&](const std::string& t) { told.push_back(t); });
  EXPECT_EQ(cam.played(), 7u);  // two blank, three moving (the third starts the run), two more still
  EXPECT_EQ(s.detection.ids.size(), std::size_t(BoardSpec{}.CornerCount()));
  ASSERT_EQ(told.size(), 2u);
  EXPECT_EQ(told[0], "show the board to the camera");
  EXPECT_EQ(told[1], "hold the board still");
}

TEST(SteadyBoard, APoseAlreadyTakenIsNotTakenAgain) {
  const cv::Point2f a(100, 120), b(300, 200);
  PlayingCamera first({a, a, a});
  const SteadyBoard taken = WaitForSteadyBoard(first, BoardSpec{}, {}, {}, nullptr);
  PlayingCamera cam({a, a, a, a, b, b, b});
  std::vector<std::string> told;
  WaitForSteadyBoard(cam, BoardSpec{}, {taken.detection}, {}, [&](const std::string& t) { told.push_back(t); });
  EXPECT_EQ(cam.played(), 7u);
  ASSERT_FALSE(told.empty());
  EXPECT_NE(told[0].find("move the board to a pose unlike those taken"), std::string::npos) << told[0];
}

TEST(SteadyBoard, ABoardNeverShownIsNamed) {
  PlayingCamera cam(std::vector<std::optional<cv::Point2f>>(5, std::nullopt));
  SteadyBoardOptions o;
  o.max_frames = 5;
  try {
    WaitForSteadyBoard(cam, BoardSpec{}, {}, o, nullptr);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("found in 0 of them"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sherd
