// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pairwise matching of fracture faces. Two sides of one break are the same surface seen
// from opposite sides: with one side's normals turned over, their descriptors agree. So
// each fragment's fracture points get descriptors twice, as they are and with normals
// flipped; fragment A's are matched against B's flipped ones, and the match kind proposes
// poses; the break edges (host/break_edges.h) propose more. ICP refines each on the
// fracture keys, a quick score picks the few best, and those are refined on every
// fracture point and judged by how the two fragments then meet: the contact area (A's
// fracture points within reach of B's surface, facing it), minus what of either pokes
// into the other, and whether the walls carry on across the break.
//
// Match kinds (pluggable descriptors on the same pose search and score):
//   kPpf        point pair features with pose voting (host/ppf.h): the default
//   kFpfh       Fast Point Feature Histograms of the fracture points (Rusu et al. 2009)
//   kCurvature  paper 000's principal-curvature similarity: (k1, k2) at two scales
// The last two propose poses by RANSAC over descriptor matches.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/geometry/knn.h"
#include "common/geometry/transform.h"
#include "host/registration/global_registration.h"
#include "host/splicing/break_edges.h"
#include "host/splicing/fragment_analysis.h"
#include "host/splicing/ppf.h"

namespace sherd {

enum class MatchKind { kPpf, kFpfh, kCurvature };
const char* ToString(MatchKind k);
MatchKind ParseMatchKind(const std::string& s);

struct MatchOptions {
  MatchKind kind = MatchKind::kPpf;
  // In units of the analysis spacing, so one set of numbers fits any scale of object.
  double key_spacing = 2.0;     // descriptor points: one per cell of this size
  double feature_radius = 10;   // descriptor neighbourhood
  double ppf_reach = 25;        // PPF: pairs up to this far apart
  // PPF's cost grows with the fourth power of its keys' density (references x pairs in
  // reach x entries per feature): pieces whose breaks hold more than max_ppf_keys keys (a
  // solid's, most of its surface) vote with keys, distance step and reach coarsened by
  // ppf_coarsening, set for the whole set by PpfCoarsening so that the largest has about
  // max_ppf_keys. Smaller breaks (every thin wall's) are voted on as they are.
  int max_ppf_keys = 1500;
  double ppf_coarsening = 1;
  double inlier = 3.0;          // RANSAC: a correspondence agrees with a pose within this
  double contact = 0.3;         // contact: a fracture point within this of the other's tangent plane
  int max_iterations = 20000;
  int hypotheses = 6;           // distinct RANSAC poses refined and scored
  int finalists = 3;            // the best of them by a quick score, refined and judged in full
  double normal_opposition_deg = 40;  // sampled pairs' normals must oppose within this
  // A credible match: contact over this share of the smaller fragment's fracture area,
  // and neither fragment into the other by more than this share of the contact.
  double min_contact_share = 0.05;
  double max_penetration_share = 0.15;
  double max_rms_share = 0.6;   // ... and a contact RMS under this share of an evenly filled tolerance's,
  // or, for data whose own spread about its tangent planes (AnalysedFragment::noise_mm) is
  // larger, under noise_rms_share of the pair's spread -- but never above noisy_rms_share
  // of the filled tolerance's, where a contact can no longer be told from a graze. A true
  // contact leaves 0.7-0.8 of the spread (the two sides are two samples of one surface;
  // the spread is measured at a whole spacing), a graze 0.9 and more.
  double noise_rms_share = 0.85;
  double noisy_rms_share = 0.75;
  // ... and the walls carrying on across the break (or running into a hole in the other's
  // scan, where its wall was not seen) over at least this share of the contact:
  // two breaks of one vessel can fit each other, but then its walls do not carry on.
  double min_continuity_share = 0.15;
  bool descriptors = true;      // poses from the descriptors (off: the edges' and the given proposals' only)
  BreakEdgeOptions edges;       // poses from the break edges too (host/break_edges.h)
  bool use_edges = true;
  double continuity_weight = 0.5;  // choosing among poses: each mm^2 of wall carrying on across the break
  unsigned seed = 1;
  void Check() const;
};

// What matching needs of one analysed fragment, computed once.
struct FragmentFeatures {
  PointCloud keys;                                   // fracture points, one per key cell
  PointCloud flipped_keys;                           // the same with normals turned over
  // PPF's coarser keys, flipped, where the set's voting is coarsened (else empty): what
  // the other side's model is matched against, ppf_scene().
  PointCloud coarse_flipped_keys;
  bool ppf_coarse = false;
  const PointCloud& ppf_scene() const { return ppf_coarse ? coarse_flipped_keys : flipped_keys; }
  std::vector<std::vector<float>> descriptor, flipped;  // per key
  // Every fracture sample point. Held by pointer, as the indices are: an index refers to
  // its points, which must not move when the features do.
  std::unique_ptr<PointCloud> fracture_points = std::make_unique<PointCloud>();
  const PointCloud& fracture() const { return *fracture_points; }
  std::unique_ptr<KnnIndex> sample_index;            // over the fragment's sample
  std::unique_ptr<KnnIndex> fracture_index;          // over `fracture`
  std::unique_ptr<PointCloud> intact_points = std::make_unique<PointCloud>();  // the rest
  std::unique_ptr<KnnIndex> intact_index;
  const PointCloud& intact() const { return *intact_points; }
  // The input's own points (a mesh's vertices) on the fracture faces, with normals: the
  // final refinements aim at these, so that the sample's spacing does not limit them.
  std::unique_ptr<PointCloud> dense_points = std::make_unique<PointCloud>();
  std::unique_ptr<KnnIndex> dense_index;
  const PointCloud& dense() const { return *dense_points; }
  std::unique_ptr<PpfModel> ppf;                     // over the keys (kPpf)
  BreakEdges edges;                                  // where the fracture faces meet the walls
};

FragmentFeatures DescribeFragment(const AnalysedFragment& f, const MatchOptions& options);

// MatchOptions::ppf_coarsening for a set of analysed fragments: 1 unless the largest
// fracture holds more than max_ppf_keys keys.
double PpfCoarsening(const std::vector<AnalysedFragment>& fragments, const MatchOptions& options);
// The options for matching with `f` (a group's open breaks, say): coarsened further if its
// fracture holds more keys than the set's largest did.
MatchOptions WithPpfBudget(const MatchOptions& options, const AnalysedFragment& f);

// How two fragments meet at a relative pose, both ways; with stride k, every k-th point
// (a quicker estimate, for the assembly's checks).
struct Contact {
  double contact_mm2 = 0;      // A's fracture points touching B's surface, facing it
  double penetration_mm2 = 0;  // A's points inside B plus B's inside A
  double rms_mm = 0;           // over the contact points
  // Intact surface meeting intact surface at the break's edges: carrying on the same way,
  // or turned against it (a break matched the wrong way round).
  double continuous_mm2 = 0, reversed_mm2 = 0;
  // Intact surface that meets none of the other's but runs into the edge of a hole in its
  // scan: the wall it would carry on into was not seen.
  double unseen_mm2 = 0;
};
Contact MeasureContact(const AnalysedFragment& a, const FragmentFeatures& fa, const AnalysedFragment& b,
                       const FragmentFeatures& fb, const Rigid3d& b_from_a, double contact_mm, int stride = 1);

// Whether a measured contact passes as a break between A and B: see MatchOptions.
bool Credible(const Contact& c, const AnalysedFragment& a, const FragmentFeatures& fa, const AnalysedFragment& b,
              const FragmentFeatures& fb, const MatchOptions& options);

struct PairMatch {
  int a = 0, b = 0;
  Rigid3d b_from_a = Rigid3d::Identity();
  Contact contact;
  double score = 0;       // contact minus twice the penetration, mm^2
  long correspondences = 0, inliers = 0;
  bool credible = false;
  bool rejected = false;  // by a person (SpliceOptions::reject): not credible whatever it scores
  MatchKind kind = MatchKind::kPpf;
};

// A k-means baseline for candidate retrieval (as paper 000 compares against): the fracture
// points' principal curvatures (k1, k2), in units of the spacing, quantised into `words`
// clusters by k-means over all fragments; each fragment a histogram of its words, the
// other's taken with normals turned over ((k1, k2) -> (-k2, -k1)); the score of a pair the
// histograms' intersection. Row-major n x n, symmetric.
std::vector<double> KMeansRetrievalScores(const std::vector<AnalysedFragment>& fragments, int words = 16);

// Never throws for want of a match: a pair with nothing in common comes back with
// score 0 and credible false. `proposals` (b_from_a) join the descriptors' poses: the
// break contours' (host/contour_match.h), say.
PairMatch MatchPair(const AnalysedFragment& a, const FragmentFeatures& fa, const AnalysedFragment& b,
                    const FragmentFeatures& fb, const MatchOptions& options, const std::vector<Rigid3d>& proposals = {});

}  // namespace sherd
