// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Thin-walled glassware for breaking into shards (`sherd fracture builtin:wineglass`):
// closed, outward-oriented meshes of revolution in millimetres, standing on z = 0. Each is
// a wall of constant thickness about a smooth mid-line profile (a rounded lip at the rim),
// with a solid stem and foot for the wine glass. Real glass is transparent; a conservator
// scans it dusted or coated, so these carry a matt light grey.

#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

enum class GlassKind { kWineGlass, kBottle, kBeaker, kGlassBowl };

struct GlassOptions {
  GlassKind kind = GlassKind::kWineGlass;
  double wall_mm = 0;   // 0: the kind's own (wine glass 1.5, bottle 2.5, beaker 2, bowl 3)
  int segments = 480;   // around the axis
  double step_mm = 0.5; // along the outline
  void Check() const;
};

TriangleMesh MakeGlass(const GlassOptions& options = {});

// The kind's own wall thickness, mm.
double GlassWall(GlassKind kind);

// "wineglass", "bottle", "beaker", "glassbowl": the names after "builtin:".
std::vector<std::string> GlassNames();
// Throws InputError for a name not in GlassNames().
GlassKind ParseGlassKind(const std::string& name);

}  // namespace sherd
