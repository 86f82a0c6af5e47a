// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/calib/board.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"
#include "common/base/json_util.h"

namespace sherd {
namespace {

const std::map<std::string, int>& Dictionaries() {
  using namespace cv::aruco;
  static const std::map<std::string, int> d = {
      {"4X4_50", DICT_4X4_50},     {"4X4_100", DICT_4X4_100},   {"4X4_250", DICT_4X4_250},
      {"5X5_50", DICT_5X5_50},     {"5X5_100", DICT_5X5_100},   {"5X5_250", DICT_5X5_250},
      {"6X6_50", DICT_6X6_50},     {"6X6_100", DICT_6X6_100},   {"6X6_250", DICT_6X6_250},
      {"7X7_50", DICT_7X7_50},     {"7X7_100", DICT_7X7_100},   {"7X7_250", DICT_7X7_250},
      {"ARUCO_ORIGINAL", DICT_ARUCO_ORIGINAL}};
  return d;
}

cv::Ptr<cv::aruco::Dictionary> Dictionary(const BoardSpec& b) {
  return cv::aruco::getPredefinedDictionary(Dictionaries().at(b.dictionary));
}

cv::Ptr<cv::aruco::CharucoBoard> Charuco(const BoardSpec& b) {
  return cv::aruco::CharucoBoard::create(b.squares_x, b.squares_y, float(b.square_mm), float(b.marker_mm),
                                         Dictionary(b));
}

// OpenCV numbers ChArUco corners row by row from its own origin, as BoardSpec does; the
// corner's position tells which of ours it is, whatever OpenCV's y convention.
int OurId(const BoardSpec& b, const cv::Point3f& p) {
  const int ix = int(std::lround(p.x / b.square_mm)) - 1, iy = int(std::lround(p.y / b.square_mm)) - 1;
  return ix + iy * (b.squares_x - 1);
}

// The saddle of each corner to a hundredth of a pixel. OpenCV's ChArUco interpolation stops
// half a pixel from it (its marker corners are found on the pixel grid, and its refinement
// ends at 0.1 px); the window is kept clear of the markers. Corners whose window the image's
// border cuts, and corners whose saddle is not where OpenCV put them, are dropped.
void RefineCorners(const BoardSpec& b, const cv::Mat& grey, BoardDetection* d) {
  if (d->pixels.size() < 2) return;
  const std::map<int, cv::Point2f> at = d->ById();
  std::vector<int> kept_ids;
  std::vector<cv::Point2f> kept;
  for (std::size_t i = 0; i < d->ids.size(); ++i) {
    const double square_px = NeighbourSpacingPx(b, *d, i, at);
    if (square_px == 0) continue;  // a corner with no neighbour found is not trusted
    // Markers begin (square - marker) / 2 from the corner: the window stays short of them.
    const double clear = b.kind == BoardKind::kCharuco ? (b.square_mm - b.marker_mm) / (2 * b.square_mm) : 0.3;
    const int half = std::clamp(int(square_px * clear) - 1, 2, 12);
    std::vector<cv::Point2f> one{d->pixels[i]};
    const cv::Rect inside(half + 2, half + 2, grey.cols - 2 * half - 4, grey.rows - 2 * half - 4);
    if (!inside.contains(cv::Point(int(one[0].x), int(one[0].y)))) continue;  // its window is cut: dropped
    cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-4));
    // OpenCV's estimate is within a pixel or so; a saddle much further is another one.
    if (cv::norm(one[0] - d->pixels[i]) > 2.0) continue;
    kept_ids.push_back(d->ids[i]);
    kept.push_back(one[0]);
  }
  d->ids = std::move(kept_ids);
  d->pixels = std::move(kept);
}

BoardDetection DetectCharuco(const BoardSpec& b, const cv::Mat& grey, int min_corners) {
  BoardDetection out;
  const auto board = Charuco(b);
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  auto params = cv::aruco::DetectorParameters::create();
  cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids, params, rejected);
  out.markers = int(marker_ids.size());
  if (marker_ids.size() < 2) {
    out.problem = Cat("only ", marker_ids.size(), " of the board's markers found (board not in view, or blurred)");
    return out;
  }
  // Markers misread as unseen ones are taken back where the board's layout puts them.
  cv::aruco::refineDetectedMarkers(grey, board, marker_corners, marker_ids, rejected);
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids, cv::noArray(),
                                       cv::noArray(), 2);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    out.ids.push_back(OurId(b, board->chessboardCorners[std::size_t(ids[i])]));
    out.pixels.push_back(corners[i]);
  }
  RefineCorners(b, grey, &out);
  if (int(out.ids.size()) < min_corners)
    out.problem = Cat(out.ids.size(), " corners found, fewer than ", min_corners);
  return out;
}

BoardDetection DetectCheckerboard(const BoardSpec& b, const cv::Mat& grey, int min_corners) {
  BoardDetection out;
  const cv::Size inner(b.squares_x - 1, b.squares_y - 1);
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCornersSB(grey, inner, corners, cv::CALIB_CB_ACCURACY)) {
    out.problem = "the checkerboard was not found whole (a checkerboard must be seen entire)";
    return out;
  }
  // OpenCV may number the corners from either end. The board's odd count of squares one way
  // tells the ends apart: the outer square at corner 0 is black in print, its opposite white.
  const cv::Point2f first = corners.front(), inward = corners[std::size_t(inner.width + 1)];
  const cv::Point2f outer_square = first + 0.5f * (first - inward);
  const cv::Point ip(int(std::lround(outer_square.x)), int(std::lround(outer_square.y)));
  const bool reversed = cv::Rect(0, 0, grey.cols, grey.rows).contains(ip) &&
                        grey.at<std::uint8_t>(ip) > cv::mean(grey)[0];
  if (reversed) std::reverse(corners.begin(), corners.end());
  for (int i = 0; i < int(corners.size()); ++i) {
    out.ids.push_back(i);
    out.pixels.push_back(corners[std::size_t(i)]);
  }
  if (int(out.ids.size()) < min_corners) out.problem = Cat(out.ids.size(), " corners found, fewer than ", min_corners);
  return out;
}

}  // namespace

std::map<int, cv::Point2f> BoardDetection::ById() const {
  std::map<int, cv::Point2f> at;
  for (std::size_t i = 0; i < ids.size(); ++i) at[ids[i]] = pixels[i];
  return at;
}

double NeighbourSpacingPx(const BoardSpec& b, const BoardDetection& d, std::size_t i,
                          const std::map<int, cv::Point2f>& by_id) {
  const int nx = b.squares_x - 1, id = d.ids[i];
  double best = 0;
  for (int n : {id - 1, id + 1, id - nx, id + nx}) {
    const auto it = by_id.find(n);
    if (it == by_id.end()) continue;
    const double dist = cv::norm(it->second - d.pixels[i]);
    best = best == 0 ? dist : std::min(best, dist);
  }
  return best;
}

void BoardSpec::Check() const {
  SHERD_CHECK_INPUT(squares_x >= 3 && squares_y >= 3 && squares_x <= 100 && squares_y <= 100,
                    "board: 3 to 100 squares each way, not ", squares_x, "x", squares_y);
  SHERD_CHECK_INPUT(square_mm > 0 && std::isfinite(square_mm), "board: square_mm must be positive");
  SHERD_CHECK_INPUT(thickness_mm >= 0 && std::isfinite(thickness_mm), "board: thickness_mm must be >= 0");
  SHERD_CHECK_INPUT(white_albedo > 0 && white_albedo <= 1, "board: white_albedo must be in (0, 1]");
  if (kind == BoardKind::kCheckerboard)
    SHERD_CHECK_INPUT((squares_x + squares_y) % 2 == 1, "board: a checkerboard needs an odd number of squares one way ",
                      "(", squares_x, "x", squares_y, " looks the same turned half round)");
  if (kind != BoardKind::kCharuco) return;
  SHERD_CHECK_INPUT(marker_mm > 0 && marker_mm < square_mm, "board: marker_mm must be in (0, square_mm)");
  SHERD_CHECK_INPUT(Dictionaries().count(dictionary), "board: unknown ArUco dictionary '", dictionary, "'");
  const int markers = (squares_x * squares_y) / 2;
  const auto dict = Dictionary(*this);
  SHERD_CHECK_INPUT(dict->bytesList.rows >= markers, "board: dictionary ", dictionary, " has ", dict->bytesList.rows,
                    " markers; the board needs ", markers);
}

Eigen::Vector3d BoardSpec::Corner(int id) const {
  const int ix = id % (squares_x - 1), iy = id / (squares_x - 1);
  return {(ix + 1) * square_mm, (iy + 1) * square_mm, 0.0};
}

cv::Mat BoardSpec::Print(int px) const {
  Check();
  SHERD_CHECK_INPUT(px >= 4, "board print: at least 4 pixels per square");
  const cv::Size size(squares_x * px, squares_y * px);
  cv::Mat img;
  if (kind == BoardKind::kCharuco) {
    Charuco(*this)->draw(size, img, 0, 1);
    // OpenCV draws with its y axis flipped against its corner coordinates in some
    // versions; find out from the layout rather than assume.
    const auto board = Charuco(*this);
    const cv::Point3f first = board->objPoints[0][0];
    if (first.y > height_mm() / 2) cv::flip(img, img, 0);
  } else {
    img = cv::Mat(size, CV_8U);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) img.at<std::uint8_t>(y, x) = ((x / px + y / px) & 1) ? 255 : 0;
  }
  return img;
}

BoardSpec BoardSpec::FromJson(const nlohmann::json& j, const std::string& where) {
  BoardSpec b;
  const std::string kind = j.value("kind", std::string("charuco"));
  SHERD_CHECK_INPUT(kind == "charuco" || kind == "checkerboard", where, ".kind: charuco or checkerboard, not '", kind,
                    "'");
  b.kind = kind == "charuco" ? BoardKind::kCharuco : BoardKind::kCheckerboard;
  b.squares_x = j.value("squares_x", b.squares_x);
  b.squares_y = j.value("squares_y", b.squares_y);
  b.square_mm = j.value("square_mm", b.square_mm);
  b.marker_mm = j.value("marker_mm", b.marker_mm);
  b.dictionary = j.value("dictionary", b.dictionary);
  b.thickness_mm = j.value("thickness_mm", b.thickness_mm);
  b.white_albedo = j.value("white_albedo", b.white_albedo);
  try {
    b.Check();
  } catch (const InputError& e) {
    throw InputError(Cat(where, ": ", e.what()));
  }
  return b;
}

nlohmann::json BoardSpec::ToJson() const {
  nlohmann::json j = {{"kind", kind == BoardKind::kCharuco ? "charuco" : "checkerboard"},
                      {"squares_x", squares_x}, {"squares_y", squares_y}, {"square_mm", square_mm},
                      {"thickness_mm", thickness_mm}, {"white_albedo", white_albedo}};
  if (kind == BoardKind::kCharuco) {
    j["marker_mm"] = marker_mm;
    j["dictionary"] = dictionary;
  }
  return j;
}

cv::Mat BoardGrey(const cv::Mat& image, int bits) {
  cv::Mat m = image;
  if (m.channels() == 3) cv::extractChannel(m, m, 1);
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 255.0 / double((1u << bits) - 1));
  SHERD_CHECK_INPUT(m.type() == CV_8U, "a board image must be 8 or 16 bit, grey or colour");
  return m;
}

BoardDetection DetectBoard(const BoardSpec& board, const cv::Mat& grey, int min_corners) {
  board.Check();
  SHERD_CHECK_INPUT(grey.type() == CV_8U, "board detection needs an 8-bit grey image");
  return board.kind == BoardKind::kCharuco ? DetectCharuco(board, grey, min_corners)
                                           : DetectCheckerboard(board, grey, min_corners);
}

}  // namespace sherd
