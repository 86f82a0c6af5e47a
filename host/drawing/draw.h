// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What `sherd draw` and `sherd profile` do: a model (a mesh or a cloud, a whole object, one
// sherd, or a splice's assembled.ply) sampled evenly with outward normals and segmented into
// intact surface and breaks (host/splicing/fragment_analysis.h); then its feature lines in
// orthographic views (draw) or its vessel profile (profile). docs/drawings.md.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "host/drawing/drawing.h"
#include "host/drawing/feature_lines.h"
#include "host/drawing/profile.h"
#include "host/drawing/views.h"
#include "host/splicing/fragment_analysis.h"

namespace sherd {

struct ModelOptions {
  double spacing_mm = 0;            // the sample's; 0: the data's own, coarsened to at most max_points
  std::size_t max_points = 300000;
  bool breaks = true;               // segment the breaks (a whole model has none: found so)
  void Check() const;
};

// The model read, sampled, given outward normals and (with `breaks`) segmented; its
// `fracture` flags are all zero where no break was found.
AnalysedFragment LoadModel(const std::filesystem::path& file, const ModelOptions& options = {});

// The spacing LoadModel samples `model` at.
double ModelSpacing(const AnalysedFragment& model, const ModelOptions& options);

struct DrawOptions {
  ModelOptions model;
  FeatureLineOptions lines;
  ViewOptions view;
  std::vector<std::string> views = {"front", "side", "top"};
  double scale = 0;  // paper mm per object mm; 0: the largest usual scale that fits A4
  void Check() const;
};

struct DrawnModel {
  AnalysedFragment model;
  FeatureLineResult features;
  std::vector<FeatureLine> breaks;  // where the break faces meet the intact surface
  AxisFit axis;                     // the up of the views when ok
  Drawing drawing;
  double seconds_load = 0, seconds_lines = 0, seconds_views = 0;
  nlohmann::json ToJson() const;    // counts, lengths, times
};

DrawnModel DrawModel(const std::filesystem::path& file, const DrawOptions& options = {});

struct ProfiledModel {
  AnalysedFragment model;
  VesselProfile profile;
  Drawing drawing;
  nlohmann::json ToJson() const;  // "format": "sherd-profile/1"
};

ProfiledModel ProfileModel(const std::filesystem::path& file, const ModelOptions& model = {},
                           const ProfileOptions& options = {});

// The archaeologist's profile drawing: the axis, the wall's section filled black on the
// right, the outside's outline on the left, the rim's diameter.
Panel ProfilePanel(const VesselProfile& profile, const std::string& units = "mm");

}  // namespace sherd
