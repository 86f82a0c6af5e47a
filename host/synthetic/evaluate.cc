// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/evaluate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/base/error.h"
#include "common/base/json_util.h"
#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/sl/calibration.h"

namespace sherd {

namespace fs = std::filesystem;
using json = nlohmann::json;

void EvaluateOptions::Check() const {
  SHERD_CHECK_INPUT(part_threshold_mm >= 0, "evaluate: part threshold must be >= 0");
  SHERD_CHECK_INPUT(points_per_fragment >= 100, "evaluate: at least 100 points per fragment");
}

namespace {

using Points = std::vector<Eigen::Vector3f>;

Points Moved(const Points& p, const Rigid3d& t) {
  Points o;
  o.reserve(p.size());
  for (const auto& x : p) o.push_back((t * x.cast<double>()).cast<float>());
  return o;
}

double MeanNearest(const Points& from, const Points& to) {
  if (from.empty() || to.empty()) return 0;
  const KnnIndex index(to);
  double sum = 0;
  for (const auto& p : from) {
    float d2 = 0;
    index.Nearest(p, &d2);
    sum += std::sqrt(double(d2));
  }
  return sum / double(from.size());
}

// Breaking Bad's chamfer is symmetric: the two directed means, averaged.
double Chamfer(const Points& a, const Points& b) { return 0.5 * (MeanNearest(a, b) + MeanNearest(b, a)); }

struct Placed {
  bool placed = false;
  int component = -1;
  Rigid3d assembly_from_fragment = Rigid3d::Identity();
};
using Placements = std::map<std::string, Placed>;

// A true fragment: its points (in its file's frame, thinned) and true pose.
struct True {
  std::string name;
  Points points;
  Rigid3d original_from_fragment;
  std::vector<std::string> neighbours;
};

struct TruthSet {
  std::vector<True> fragments;
  std::set<std::string> intruders;
  std::map<std::string, std::size_t> by_name;
};

std::string PairKey(const std::string& a, const std::string& b) { return a < b ? a + "|" + b : b + "|" + a; }

Placements ReadPlacements(const json& as, const fs::path& file) {
  Placements placed;
  for (const auto& f : as.at("fragments")) {
    Placed p;
    p.placed = f.at("placed").get<bool>();
    p.component = f.at("component").get<int>();
    p.assembly_from_fragment =
        TransformFromJson(f.at("assembly_from_fragment"), file.string() + ": " + f.at("name").get<std::string>());
    placed[f.at("name").get<std::string>()] = p;
  }
  return placed;
}

TruthSet ReadTruth(const json& truth, const fs::path& truth_file, const EvaluateOptions& o) {
  TruthSet set;
  for (const auto& f : truth.at("fragments")) {
    True t;
    t.name = f.at("name").get<std::string>();
    t.original_from_fragment = TransformFromJson(f.at("original_from_fragment"), truth_file.string() + ": " + t.name);
    for (const auto& n : f.at("neighbours")) t.neighbours.push_back(n.get<std::string>());
    const fs::path file = truth_file.parent_path() / f.at("file").get<std::string>();
    const Points all = ReadMesh(file).vertices;
    SHERD_CHECK_INPUT(!all.empty(), file.string(), ": no points");
    const std::size_t step = std::max<std::size_t>(1, all.size() / std::size_t(o.points_per_fragment));
    for (std::size_t i = 0; i < all.size(); i += step) t.points.push_back(all[i]);
    set.fragments.push_back(std::move(t));
  }
  for (const auto& f : truth.value("intruders", json::array())) set.intruders.insert(f.at("name").get<std::string>());
  SHERD_CHECK_INPUT(!set.fragments.empty(), truth_file.string(), ": no fragments");
  for (std::size_t i = 0; i < set.fragments.size(); ++i) set.by_name[set.fragments[i].name] = i;
  return set;
}

// Mean displacement of a fragment's points between where `original_from_assembly` puts them
// and where they belong.
double PlacementError(const True& t, const Placed& p, const Rigid3d& original_from_assembly) {
  const Rigid3d put = original_from_assembly * p.assembly_from_fragment;
  double sum = 0;
  for (const auto& x : t.points) sum += (put * x.cast<double>() - t.original_from_fragment * x.cast<double>()).norm();
  return sum / double(t.points.size());
}

// One component into the original's frame. One misplaced piece must not tilt the rest, so
// the motion is robust: each placed piece proposes the motion that puts it right; the
// proposal under which most pieces land within the part threshold wins, and is refitted by
// least squares over the points of those pieces.
Rigid3d AlignComponent(const std::vector<const True*>& members, const Placements& placed, double threshold) {
  Rigid3d best = Rigid3d::Identity();
  long best_count = -1;
  double best_sum = 0;
  for (const True* k : members) {
    const Rigid3d g = k->original_from_fragment * placed.at(k->name).assembly_from_fragment.inverse();
    long count = 0;
    double sum = 0;
    for (const True* q : members) {
      const double e = PlacementError(*q, placed.at(q->name), g);
      count += e < threshold, sum += std::min(e, threshold);
    }
    if (count > best_count || (count == best_count && sum < best_sum)) best = g, best_count = count, best_sum = sum;
  }
  Points from, to;
  for (const True* q : members)
    if (PlacementError(*q, placed.at(q->name), best) < threshold) {
      const Points a = Moved(q->points, placed.at(q->name).assembly_from_fragment);
      const Points b = Moved(q->points, q->original_from_fragment);
      from.insert(from.end(), a.begin(), a.end());
      to.insert(to.end(), b.begin(), b.end());
    }
  return from.size() >= 3 ? FitRigid(from, to) : best;
}

std::map<int, Rigid3d> AlignComponents(const TruthSet& truth, const Placements& placed, double threshold) {
  std::map<int, std::vector<const True*>> members;
  for (const True& t : truth.fragments) {
    const auto it = placed.find(t.name);
    if (it != placed.end() && it->second.placed) members[it->second.component].push_back(&t);
  }
  std::map<int, Rigid3d> original_from_assembly;
  for (const auto& [c, mem] : members) original_from_assembly[c] = AlignComponent(mem, placed, threshold);
  return original_from_assembly;
}

// A fragment's points on its breaks: within 1.5 mm of a true neighbour present (in the
// original's frame). A missing neighbour's side of the break is not there.
std::vector<std::uint8_t> OnBreaks(const True& t, const Points& truth_points, const TruthSet& truth) {
  std::vector<std::uint8_t> on_break(truth_points.size(), 0);
  for (const auto& nb : t.neighbours) {
    const auto j = truth.by_name.find(nb);
    if (j == truth.by_name.end()) continue;
    const True& other = truth.fragments[j->second];
    const Points other_points = Moved(other.points, other.original_from_fragment);  // the index keeps a reference
    const KnnIndex index(other_points);
    for (std::size_t k = 0; k < truth_points.size(); ++k) {
      float d2 = 0;
      std::uint32_t nearest = 0;
      on_break[k] |= index.NearestWithin(truth_points[k], 1.5f * 1.5f, &nearest, &d2);
    }
  }
  return on_break;
}

// Per fragment: the pose's errors, the part chamfer and the splicing error (paper 000's
// mean distance, over the points on the breaks, between where they are put and belong).
FragmentEvaluation ScoreFragment(const True& t, const Placed& p, const Rigid3d& original_from_assembly,
                                 const TruthSet& truth, double threshold, Points* put_out, long* break_points,
                                 double* break_sum) {
  FragmentEvaluation e;
  e.name = t.name;
  e.placed = true;
  e.component = p.component;
  const Points truth_points = Moved(t.points, t.original_from_fragment);
  const Rigid3d put_pose = original_from_assembly * p.assembly_from_fragment;
  const Points put = Moved(t.points, put_pose);
  e.rotation_error_deg = RotationAngle(t.original_from_fragment.inverse() * put_pose) * 180 / M_PI;
  e.translation_error_mm = (Centroid(put) - Centroid(truth_points)).norm();
  e.part_chamfer_mm = Chamfer(put, truth_points);
  e.accurate = e.part_chamfer_mm < threshold;
  const std::vector<std::uint8_t> on_break = OnBreaks(t, truth_points, truth);
  double sum = 0;
  long n = 0;
  for (std::size_t k = 0; k < put.size(); ++k)
    if (on_break[k]) sum += (put[k] - truth_points[k]).norm(), ++n;
  e.splicing_error_mm = n ? sum / double(n) : 0.0;
  *break_points += n, *break_sum += sum;
  put_out->insert(put_out->end(), put.begin(), put.end());
  return e;
}

// Breaking Bad's pose and shape metrics; a fragment not placed counts as 180 degrees and as
// the object's size.
void ScorePoses(const TruthSet& truth, const Placements& placed, const std::map<int, Rigid3d>& original_from_assembly,
                const Points& whole_true, double diagonal, Evaluation* ev) {
  double sum_r2 = 0, sum_t2 = 0, splice_sum = 0;
  long splice_n = 0;
  int accurate = 0;
  Points whole_placed;
  for (const True& t : truth.fragments) {
    const auto it = placed.find(t.name);
    if (it == placed.end() || !it->second.placed) {
      sum_r2 += 180.0 * 180.0, sum_t2 += diagonal * diagonal;
      ev->per_fragment.push_back({.name = t.name});
      continue;
    }
    ++ev->placed;
    const FragmentEvaluation e = ScoreFragment(t, it->second, original_from_assembly.at(it->second.component), truth,
                                               ev->part_threshold_mm, &whole_placed, &splice_n, &splice_sum);
    sum_r2 += e.rotation_error_deg * e.rotation_error_deg;
    sum_t2 += e.translation_error_mm * e.translation_error_mm;
    accurate += e.accurate;
    ev->per_fragment.push_back(e);
  }
  const double n = double(truth.fragments.size());
  ev->rotation_rmse_deg = std::sqrt(sum_r2 / n);
  ev->translation_rmse_mm = std::sqrt(sum_t2 / n);
  ev->part_accuracy = accurate / n;
  ev->shape_chamfer_mm = whole_placed.empty() ? diagonal : Chamfer(whole_placed, whole_true);
  ev->splicing_error_mm = splice_n ? splice_sum / double(splice_n) : 0.0;
}

// The pairs the truth says meet (both present), and those the assembly used: tree and loop
// matches, gap fills' and group joins' meetings.
std::set<std::string> TruePairs(const TruthSet& truth) {
  std::set<std::string> pairs;
  for (const auto& t : truth.fragments)
    for (const auto& nb : t.neighbours)
      if (truth.by_name.count(nb)) pairs.insert(PairKey(t.name, nb));
  return pairs;
}

std::set<std::string> UsedPairs(const json& as) {
  std::set<std::string> used;
  for (const auto& m : as.at("matches")) {
    const std::string use = m.value("use", "tree");
    if (use == "tree" || use == "loop") used.insert(PairKey(m.at("a").get<std::string>(), m.at("b").get<std::string>()));
  }
  if (as.contains("gap_fills"))
    for (const auto& g : as.at("gap_fills"))
      for (const auto& t : g.at("touches")) used.insert(PairKey(g.at("fragment").get<std::string>(), t.get<std::string>()));
  if (as.contains("group_joins"))
    for (const auto& g : as.at("group_joins"))
      for (const auto& t : g.at("touches")) used.insert(PairKey(t.at(0).get<std::string>(), t.at(1).get<std::string>()));
  return used;
}

void ScoreAdjacency(const std::set<std::string>& true_pairs, const std::set<std::string>& used, Evaluation* ev) {
  long hit = 0;
  for (const auto& k : used) hit += true_pairs.count(k);
  ev->adjacency_precision = used.empty() ? 0.0 : double(hit) / double(used.size());
  ev->adjacency_recall = true_pairs.empty() ? 1.0 : double(hit) / double(true_pairs.size());
}

// Retrieval (paper 000, Table 2): each true fragment ranks every other file by a score;
// mean average precision against its true neighbours. Ties are ranked pessimistically (true
// neighbours last), so that no score is no help.
double MeanAveragePrecision(const TruthSet& truth, const std::vector<std::string>& names,
                            const std::set<std::string>& true_pairs, const std::map<std::string, double>& by_pair) {
  double ap_sum = 0;
  int ap_n = 0;
  for (const auto& t : truth.fragments) {
    std::vector<std::pair<double, std::string>> ranked;
    for (const auto& other : names) {
      if (other == t.name) continue;
      const auto it = by_pair.find(PairKey(t.name, other));
      ranked.emplace_back(it == by_pair.end() ? -1e300 : it->second, other);
    }
    std::sort(ranked.begin(), ranked.end(), [&](const auto& x, const auto& y) {
      if (x.first != y.first) return x.first > y.first;
      return true_pairs.count(PairKey(t.name, x.second)) < true_pairs.count(PairKey(t.name, y.second));
    });
    int relevant = 0, seen = 0;
    double ap = 0;
    for (const auto& [score, other] : ranked) {
      ++seen;
      if (true_pairs.count(PairKey(t.name, other))) ap += double(++relevant) / seen;
    }
    if (relevant > 0) ap_sum += ap / relevant, ++ap_n;
  }
  return ap_n ? ap_sum / ap_n : 0.0;
}

// The matches' scores (a match not credible scores at most 0), and the k-means baseline's.
void ScoreRetrieval(const json& as, const TruthSet& truth, const Placements& placed,
                    const std::set<std::string>& true_pairs, Evaluation* ev) {
  std::map<std::string, double> score, baseline;
  for (const auto& m : as.at("matches")) {
    const double s = m.at("score").get<double>();
    score[PairKey(m.at("a").get<std::string>(), m.at("b").get<std::string>())] =
        m.value("credible", true) ? s : std::min(0.0, s);
  }
  for (const auto& m : as.value("retrieval_baseline", json::array()))
    baseline[PairKey(m.at("a").get<std::string>(), m.at("b").get<std::string>())] = m.at("score").get<double>();
  std::vector<std::string> names;
  for (const auto& [name, p] : placed) names.push_back(name);
  ev->retrieval_map = MeanAveragePrecision(truth, names, true_pairs, score);
  ev->retrieval_map_kmeans = baseline.empty() ? 0.0 : MeanAveragePrecision(truth, names, true_pairs, baseline);
}

void ScoreIntruders(const TruthSet& truth, const Placements& placed, Evaluation* ev) {
  ev->intruders = int(truth.intruders.size());
  for (const auto& [name, p] : placed) {
    if (truth.intruders.count(name))
      ev->intruders_excluded += !p.placed;
    else
      ev->true_fragments_excluded += !p.placed;
  }
}

Evaluation Evaluate(const fs::path& assembly_file, const fs::path& truth_file, const EvaluateOptions& o) {
  const json as = ReadJsonFile(assembly_file), truth_json = ReadJsonFile(truth_file);
  SHERD_CHECK_INPUT(as.value("format", "") == "sherd-assembly/1", assembly_file.string(), ": not a sherd-assembly/1 file");
  SHERD_CHECK_INPUT(truth_json.value("format", "") == "sherd-fracture/1", truth_file.string(),
                    ": not a sherd-fracture/1 file");
  const Placements placed = ReadPlacements(as, assembly_file);
  const TruthSet truth = ReadTruth(truth_json, truth_file, o);
  BoundingBox box;
  Points whole_true;
  for (const auto& t : truth.fragments)
    for (const auto& p : Moved(t.points, t.original_from_fragment)) box.Extend(p.cast<double>()), whole_true.push_back(p);
  const double diagonal = box.Size().norm();
  Evaluation ev;
  ev.fragments = int(truth.fragments.size());
  ev.part_threshold_mm = o.part_threshold_mm > 0 ? o.part_threshold_mm : 0.01 * diagonal;
  ScorePoses(truth, placed, AlignComponents(truth, placed, ev.part_threshold_mm), whole_true, diagonal, &ev);
  const std::set<std::string> true_pairs = TruePairs(truth);
  ScoreAdjacency(true_pairs, UsedPairs(as), &ev);
  ScoreRetrieval(as, truth, placed, true_pairs, &ev);
  ScoreIntruders(truth, placed, &ev);
  return ev;
}

}  // namespace

json Evaluation::ToJson() const {
  json per = json::array();
  for (const auto& f : per_fragment) {
    json e = {{"name", f.name}, {"placed", f.placed}};
    if (f.placed)
      e.update({{"component", f.component},
                {"rotation_error_deg", f.rotation_error_deg},
                {"translation_error_mm", f.translation_error_mm},
                {"part_chamfer_mm", f.part_chamfer_mm},
                {"accurate", f.accurate},
                {"splicing_error_mm", f.splicing_error_mm}});
    per.push_back(e);
  }
  return {{"fragments", fragments},
          {"placed", placed},
          {"rotation_rmse_deg", rotation_rmse_deg},
          {"translation_rmse_mm", translation_rmse_mm},
          {"part_accuracy", part_accuracy},
          {"part_threshold_mm", part_threshold_mm},
          {"shape_chamfer_mm", shape_chamfer_mm},
          {"splicing_error_mm", splicing_error_mm},
          {"adjacency_precision", adjacency_precision},
          {"adjacency_recall", adjacency_recall},
          {"retrieval_map", retrieval_map},
          {"retrieval_map_kmeans", retrieval_map_kmeans},
          {"intruders", intruders},
          {"intruders_excluded", intruders_excluded},
          {"true_fragments_excluded", true_fragments_excluded},
          {"per_fragment", per}};
}

Evaluation EvaluateAssembly(const fs::path& assembly_file, const fs::path& truth_file, const EvaluateOptions& o) {
  o.Check();
  try {
    return Evaluate(assembly_file, truth_file, o);
  } catch (const json::exception& e) {
    // A field missing or of the wrong type, somewhere in either file.
    throw InputError(Cat(assembly_file.string(), " (against ", truth_file.string(), "): ", e.what()));
  }
}

}  // namespace sherd
