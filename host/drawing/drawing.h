// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A drawing as archaeologists publish one: panels (views, profiles) in object millimetres,
// printed at one scale with a scale bar, and written as SVG, PDF or PNG through Cairo.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace sherd {

enum class StrokeStyle {
  kOutline,   // the silhouette: the heaviest line
  kContour,   // an occluding contour inside the outline
  kRidge,
  kValley,
  kBreak,     // where a break meets the surface
  kAxis,      // a rotation axis: dash-dot
  kDimension, // thin, for measures
  kSection,   // the cut through a wall: outlined and filled black
};

struct Stroke {
  StrokeStyle style = StrokeStyle::kRidge;
  std::vector<Eigen::Vector2d> points;  // object mm, x right, y up
  bool closed = false;
};

struct Label {
  Eigen::Vector2d at = Eigen::Vector2d::Zero();  // object mm; the text's baseline starts here
  std::string text;
  bool centred = false;
};

struct Panel {
  std::string title;
  std::vector<Stroke> strokes;
  std::vector<Eigen::Vector2d> stipple;  // a break's surface: one dot each
  std::vector<Label> labels;
  Eigen::Vector2d min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Zero();  // its extent, object mm
  void Fit();  // min and max from the strokes, dots and labels
};

struct Drawing {
  std::string title;
  std::vector<Panel> panels;  // laid out left to right
  double scale = 0;           // paper mm per object unit; 0: the largest of ... 5, 2, 1, 1/2, 1/5 ... that fits A4 landscape
  // The object's units: "mm", or another name when the data are not in millimetres (then the
  // scale bar is in them and no ratio is printed).
  std::string units = "mm";
};

// The drawing's scale as a draughtsman writes it: "1:2", "2:1", "1:1".
std::string ScaleText(double scale);

// Writes SVG, PDF or PNG as the extension says (.svg, .pdf, .png). The file appears whole
// or not at all. Throws InputError for another extension, Error when it cannot be written.
void WriteDrawing(const Drawing& drawing, const std::filesystem::path& out);

// The scale WriteDrawing uses for `drawing`.
double DrawingScale(const Drawing& drawing);

}  // namespace sherd
