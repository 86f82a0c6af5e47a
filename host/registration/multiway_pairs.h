// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The pairwise half of multiway registration (multiway.h): each scan described once, and
// each pair's candidate motions, registered globally and refined by ICP, with the figures
// that tell a fit from a near miss. Internal to host/registration.

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <vector>

#include "common/filters/edge_points.h"
#include "host/registration/multiway.h"

namespace sherd::multiway {

// What each scan is described by once: its ICP samples, an index over its points, its rim
// (where its coverage ends: no pair may end there), its global features and its noise
// (the median distance of its points from their neighbours' plane).
struct ScanData {
  const PointCloud* cloud = nullptr;
  PointCloud sample;
  PointCloud mid;  // a coarser sample (half the global cell), for the pairs' first fits
  std::unique_ptr<KnnIndex> index;
  std::unique_ptr<BoundaryTest> rim;
  std::unique_ptr<GlobalFeatures> features;
  double noise_mm = 0;
};

struct Setup {
  GlobalOptions global;
  double sample_mm = 0, kernel_mm = 0, spacing_mm = 0;
  std::vector<std::unique_ptr<ScanData>> scans;
  double reach() const { return 3 * kernel_mm; }  // the last ICP stage's pairing distance
  const ScanData& operator[](int k) const { return *scans[std::size_t(k)]; }
};

Setup Prepare(const std::vector<PointCloud>& scans, const MultiwayOptions& options, const ScanScale& scale);

// The share of b's sample (or its coarser one) within `reach` of a's points, b placed by a_from_b.
double Share(const ScanData& a, const ScanData& b, const Rigid3d& a_from_b, double reach, bool mid = false);

// Turntable steps between views i and j of n (the shorter way round).
inline int Steps(int i, int j, int n) { return std::min(std::abs(i - j), n - std::abs(i - j)); }

// True when two estimates of one relative pose agree within the loop tolerances.
bool Agrees(const Rigid3d& a, const Rigid3d& b, const Setup& s, const MultiwayOptions& o);

// Why an edge cannot be used on its own merits, or "".
std::string Reject(const MultiwayEdge& e, const Setup& s, int scans, const MultiwayOptions& o);

// Fine ICP of j onto i from i_from_j, measured; `dropped` says why it failed, if it did.
// `mid`: j's coarser sample moves (enough to tell a fit from a miss, at a fraction of the cost).
MultiwayEdge RefineFrom(const Setup& s, int i, int j, const Rigid3d& i_from_j, const MultiwayOptions& o,
                        bool mid = false);

// The pair's distinct motions that fit (best overlap first), from the priors or global
// registration; if none fits, one entry: the best attempt, with `dropped` saying why.
std::vector<MultiwayEdge> PairHypotheses(const Setup& s, int i, int j, int pair, const MultiwayOptions& o);

}  // namespace sherd::multiway
