// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Scanned colours against the built-in amphora's paint (its mesh's vertex colours).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"

namespace sherd::testing {

// Colour against the true albedo on the painted bands (58-115 mm up: the black band, the
// relief band's panels, the line below the neck, the clay between), points in the object
// frame: each takes the colour of its nearest true vertices where all eight agree (inside a
// painted field, not on its edge), as grey (the luminance the virtual rig renders). Per
// field colour: the median error and the share of points within 3 grey levels.
struct ColourFigures {
  struct Field {
    double truth = 0, median_error = 0, within_3 = 0;
    long points = 0;
  };
  std::vector<Field> fields;
};

// `channel`: -1 scores grey (each point's red against the truth's luminance), 0..2 that
// channel of a colour camera's points against the truth's.
inline ColourFigures MeasureColours(const std::vector<Eigen::Vector3f>& positions, const std::vector<Rgb>& colours,
                                    const TriangleMesh& truth, int channel = -1) {
  const KnnIndex index(truth.vertices);
  std::map<int, std::vector<double>> errors;  // by true grey x 100
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (positions[i].z() < 58 || positions[i].z() > 115) continue;  // the painted bands' height
    index.Knn(positions[i], 8, &ids, &d2);
    bool same = d2.back() < 4.0f;
    for (auto id : ids) same = same && truth.colors[id] == truth.colors[ids[0]];
    if (!same) continue;
    const Rgb& c = truth.colors[ids[0]];
    const double grey = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    const double want = channel < 0 ? grey : c[std::size_t(channel)];
    errors[int(std::lround(want * 100))].push_back(double(colours[i][std::size_t(std::max(channel, 0))]) - want);
  }
  ColourFigures f;
  for (auto& [grey, e] : errors) {
    std::sort(e.begin(), e.end());
    const long within = std::count_if(e.begin(), e.end(), [](double x) { return std::abs(x) <= 3; });
    f.fields.push_back({grey / 100.0, e[e.size() / 2], double(within) / double(e.size()), long(e.size())});
  }
  return f;
}

// The two largest fields are the outer wall's clay and black paint; the rest (the inner
// wall, seen only grazing through the mouth) are printed.
inline void ExpectTrueColours(ColourFigures f, const char* what, double min_within_3) {
  ASSERT_GE(f.fields.size(), 2u) << what << ": the amphora's clay and black paint";
  std::sort(f.fields.begin(), f.fields.end(), [](const auto& a, const auto& b) { return a.points > b.points; });
  for (std::size_t k = 0; k < f.fields.size(); ++k) {
    const auto& field = f.fields[k];
    std::printf("%s colour: true grey %.1f: %ld points, median error %+.2f, %.1f %% within 3 levels\n", what,
                field.truth, field.points, field.median_error, 100 * field.within_3);
    if (k >= 2) continue;
    EXPECT_LE(std::abs(field.median_error), 3) << what << " at grey " << field.truth;
    EXPECT_GE(field.within_3, min_within_3) << what << " at grey " << field.truth;
  }
}

}  // namespace sherd::testing
