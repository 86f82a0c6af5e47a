// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/puzzle.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "host/meshing/poisson_mesh.h"
#include "host/synthetic/fracture.h"

namespace sherd {

namespace fs = std::filesystem;
using json = nlohmann::json;

void PuzzleOptions::Check() const {
  SHERD_CHECK_INPUT(shift_diagonals >= 0, "puzzle: the shift must be >= 0 diagonals");
  SHERD_CHECK_INPUT(touch_diagonals > 0 && touch_diagonals < 0.1, "puzzle: the touch distance must be in (0, 0.1) diagonals");
  SHERD_CHECK_INPUT(min_touch_share > 0 && min_touch_share <= 1, "puzzle: the touch share must be in (0, 1]");
}

namespace {

struct Piece {
  std::string name;
  TriangleMesh mesh;  // or a cloud: no triangles
  BoundingBox box;
  std::unique_ptr<KnnIndex> index;
  double spacing = 0;  // median distance from a vertex to its nearest
};

Piece ReadPiece(const fs::path& file) {
  Piece p;
  p.name = file.stem().string();
  p.mesh = ReadMesh(file);
  SHERD_CHECK_INPUT(p.mesh.vertices.size() >= 3, file.string(), ": only ", p.mesh.vertices.size(), " points");
  for (const auto& v : p.mesh.vertices) p.box.Extend(v.cast<double>());
  return p;
}

// The share of a's vertices within `touch` of b's.
double TouchShare(const Piece& a, const Piece& b, double touch) {
  long near = 0;
  std::uint32_t i;
  float d2;
  for (const auto& v : a.mesh.vertices) near += b.index->NearestWithin(v, float(touch * touch), &i, &d2);
  return double(near) / double(a.mesh.vertices.size());
}

bool BoxesMeet(const BoundingBox& a, const BoundingBox& b, double margin) {
  return (a.min.array() - margin <= b.max.array()).all() && (b.min.array() - margin <= a.max.array()).all();
}

std::vector<std::vector<int>> Neighbours(const std::vector<Piece>& pieces, double touch, double min_share) {
  const int n = int(pieces.size());
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if (BoxesMeet(pieces[std::size_t(a)].box, pieces[std::size_t(b)].box, touch)) pairs.emplace_back(a, b);
  std::vector<char> touching(pairs.size(), 0);
  tbb::parallel_for(std::size_t(0), pairs.size(), [&](std::size_t k) {
    const Piece &a = pieces[std::size_t(pairs[k].first)], &b = pieces[std::size_t(pairs[k].second)];
    // Vertices of two meshes of one break do not coincide: within their own spacing, too.
    const double t = std::max(touch, 1.5 * std::max(a.spacing, b.spacing));
    touching[k] = std::max(TouchShare(a, b, t), TouchShare(b, a, t)) >= min_share;
  });
  std::vector<std::vector<int>> out(pieces.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!touching[k]) continue;
    const auto [a, b] = pairs[k];
    out[std::size_t(a)].push_back(b), out[std::size_t(b)].push_back(a);
  }
  return out;
}

}  // namespace

json WritePuzzle(const std::vector<fs::path>& files, const fs::path& out, const PuzzleOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(files.size() >= 2, "puzzle needs two or more pieces, got ", files.size());
  std::vector<Piece> pieces(files.size());
  // The index refers to the vertices where they lie: built once the piece is in place.
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) {
    pieces[k] = ReadPiece(files[k]);
    pieces[k].index = std::make_unique<KnnIndex>(pieces[k].mesh.vertices);
    PointCloud vertices;
    vertices.positions = pieces[k].mesh.vertices;
    pieces[k].spacing = MedianSpacing(vertices, *pieces[k].index);
  });
  BoundingBox whole;
  for (const auto& p : pieces) whole.Extend(p.box.min), whole.Extend(p.box.max);
  const double diagonal = whole.Size().norm();
  SHERD_CHECK_INPUT(diagonal > 0, "puzzle: the pieces have no extent");
  const auto neighbours = Neighbours(pieces, o.touch_diagonals * diagonal, o.min_touch_share);

  fs::create_directories(out / "truth");
  std::mt19937 rng(o.seed);
  TriangleMesh original;
  json fragments = json::array();
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    TriangleMesh m = pieces[k].mesh;
    original.Append(m);
    const Rigid3d original_from_fragment = RandomPose(&m, o.shift_diagonals * diagonal, rng);
    const std::string file = pieces[k].name + ".ply";
    WritePly(out / file, m);
    json nb = json::array();
    for (int j : neighbours[k]) nb.push_back(pieces[std::size_t(j)].name);
    fragments.push_back({{"file", file},
                         {"name", pieces[k].name},
                         {"source_file", files[k].filename().string()},
                         {"original_from_fragment", TransformToJson(original_from_fragment)},
                         {"triangles", m.triangles.size()},
                         {"neighbours", nb}});
  }
  const json truth = {{"format", "sherd-fracture/1"},
                      {"units", "input"},
                      {"source", "puzzle"},
                      {"pieces", pieces.size()},
                      {"seed", o.seed},
                      {"diagonal", diagonal},
                      {"representation", original.triangles.empty() ? "points" : "mesh"},
                      {"fragments", fragments},
                      {"dropped", json::array()},
                      {"intruders", json::array()}};
  WritePly(out / "truth" / "original.ply", original);
  WriteFileAtomically(out / "truth.json", truth.dump(2) + "\n");
  return truth;
}

}  // namespace sherd
