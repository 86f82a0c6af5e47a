// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Calibration boards: a ChArUco board (a chessboard with ArUco markers in its white squares,
// OpenCV's aruco module) or a plain checkerboard. The board frame is OpenCV's: origin at the
// outer corner of the first square, x along the squares' columns, y along their rows, z into
// the board, so that a camera facing the printed side sees x right and y down.

#include <Eigen/Core>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace sherd {

enum class BoardKind { kCharuco, kCheckerboard };

struct BoardSpec {
  BoardKind kind = BoardKind::kCharuco;
  // The default fills about two thirds of the virtual rig's 284 x 228 mm field at 400 mm.
  int squares_x = 11, squares_y = 8;   // squares along x and y
  double square_mm = 16;
  double marker_mm = 12;               // ChArUco only
  std::string dictionary = "5X5_100";  // ChArUco only: OpenCV's DICT_<name>
  double thickness_mm = 3;             // printed face above what the board lies on
  // The paper's diffuse reflectance, which the colours' white level is measured against: a
  // matte white print is 0.8-0.9; a measured value (or a grey card's) makes colours absolute.
  double white_albedo = 0.85;

  void Check() const;  // throws InputError
  double width_mm() const { return squares_x * square_mm; }
  double height_mm() const { return squares_y * square_mm; }
  // Inner corners, id = ix + iy * (squares_x - 1), at ((ix + 1) s, (iy + 1) s, 0).
  int CornerCount() const { return (squares_x - 1) * (squares_y - 1); }
  Eigen::Vector3d Corner(int id) const;
  // The printed face as an image of `px_per_square` pixels per square, row 0 at y = 0,
  // column 0 at x = 0, white 255 and black 0.
  cv::Mat Print(int px_per_square) const;

  static BoardSpec FromJson(const nlohmann::json& j, const std::string& where);
  nlohmann::json ToJson() const;
};

// Corners found in one image: ids into BoardSpec::Corner and sub-pixel positions.
struct BoardDetection {
  std::vector<int> ids;
  std::vector<cv::Point2f> pixels;
  int markers = 0;        // ChArUco markers decoded
  std::string problem;    // why nothing usable was found; empty when corners were
  bool ok() const { return problem.empty(); }
  std::map<int, cv::Point2f> ById() const;
};

// The distance in pixels from corner i of `d` to its nearest found neighbour on the board's
// grid (`by_id` is d.ById()): the local size of a square in the image. 0 when no neighbour
// was found.
double NeighbourSpacingPx(const BoardSpec& board, const BoardDetection& d, std::size_t i,
                          const std::map<int, cv::Point2f>& by_id);

// A camera frame or an image file as the 8-bit grey the detector reads: colour by its green
// channel, a 16-bit image scaled from its `bits` significant bits. Throws InputError for other
// depths.
cv::Mat BoardGrey(const cv::Mat& image, int bits = 16);

// Finds the board in an 8-bit grey image. `min_corners` fewer corners is a problem, named.
BoardDetection DetectBoard(const BoardSpec& board, const cv::Mat& grey, int min_corners = 12);

}  // namespace sherd
