// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/evaluate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/calibration.h"
#include "common/error.h"
#include "common/knn.h"
#include "common/obj.h"
#include "host/session.h"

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

json Evaluate(const fs::path& assembly_file, const fs::path& truth_file, const EvaluateOptions& o) {
  const json as = ReadJsonFile(assembly_file), truth = ReadJsonFile(truth_file);
  SHERD_CHECK_INPUT(as.value("format", "") == "sherd-assembly/1", assembly_file.string(), ": not a sherd-assembly/1 file");
  SHERD_CHECK_INPUT(truth.value("format", "") == "sherd-fracture/1", truth_file.string(), ": not a sherd-fracture/1 file");
  std::map<std::string, Placed> placed;
  for (const auto& f : as.at("fragments")) {
    Placed p;
    p.placed = f.at("placed").get<bool>();
    p.component = f.at("component").get<int>();
    p.assembly_from_fragment = TransformFromJson(f.at("assembly_from_fragment"), assembly_file.string() + ": " + f.at("name").get<std::string>());
    placed[f.at("name").get<std::string>()] = p;
  }

  // The true fragments: their points (in their files' frames, thinned) and true poses.
  struct True {
    std::string name;
    Points points;
    Rigid3d original_from_fragment;
    std::vector<std::string> neighbours;
  };
  std::vector<True> frags;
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
    frags.push_back(std::move(t));
  }
  std::set<std::string> intruders;
  for (const auto& f : truth.value("intruders", json::array())) intruders.insert(f.at("name").get<std::string>());
  SHERD_CHECK_INPUT(!frags.empty(), truth_file.string(), ": no fragments");

  BoundingBox box;
  Points whole_true;
  for (const auto& t : frags)
    for (const auto& p : Moved(t.points, t.original_from_fragment)) box.Extend(p.cast<double>()), whole_true.push_back(p);
  const double diagonal = box.Size().norm();
  const double threshold = o.part_threshold_mm > 0 ? o.part_threshold_mm : 0.01 * diagonal;

  // Each component into the original's frame. One misplaced piece must not tilt the rest,
  // so the motion is robust: each placed piece proposes the motion that puts it right; the
  // proposal under which most pieces land within the part threshold wins, and is refitted
  // by least squares over the points of those pieces.
  std::map<int, Rigid3d> original_from_assembly;
  {
    std::map<int, std::vector<std::size_t>> members;
    for (std::size_t k = 0; k < frags.size(); ++k) {
      const auto it = placed.find(frags[k].name);
      if (it != placed.end() && it->second.placed) members[it->second.component].push_back(k);
    }
    auto error = [&](std::size_t k, const Rigid3d& g) {  // mean point displacement
      const Rigid3d put = g * placed.at(frags[k].name).assembly_from_fragment;
      double sum = 0;
      for (const auto& x : frags[k].points)
        sum += (put * x.cast<double>() - frags[k].original_from_fragment * x.cast<double>()).norm();
      return sum / double(frags[k].points.size());
    };
    for (const auto& [c, mem] : members) {
      Rigid3d best = Rigid3d::Identity();
      long best_count = -1;
      double best_sum = 0;
      for (std::size_t k : mem) {
        const Rigid3d g = frags[k].original_from_fragment * placed.at(frags[k].name).assembly_from_fragment.inverse();
        long count = 0;
        double sum = 0;
        for (std::size_t q : mem) {
          const double e = error(q, g);
          count += e < threshold, sum += std::min(e, threshold);
        }
        if (count > best_count || (count == best_count && sum < best_sum)) best = g, best_count = count, best_sum = sum;
      }
      Points from, to;
      for (std::size_t q : mem)
        if (error(q, best) < threshold) {
          const Points a = Moved(frags[q].points, placed.at(frags[q].name).assembly_from_fragment);
          const Points b = Moved(frags[q].points, frags[q].original_from_fragment);
          from.insert(from.end(), a.begin(), a.end());
          to.insert(to.end(), b.begin(), b.end());
        }
      original_from_assembly[c] = from.size() >= 3 ? FitRigid(from, to) : best;
    }
  }

  // Points on the breaks: within 1.5 mm of a true neighbour (in the original's frame).
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < frags.size(); ++i) by_name[frags[i].name] = i;

  json per = json::array();
  double sum_r2 = 0, sum_t2 = 0, splice_sum = 0;
  long splice_n = 0;
  int accurate = 0, placed_count = 0;
  Points whole_placed;
  for (const auto& t : frags) {
    const Points truth_points = Moved(t.points, t.original_from_fragment);
    const Eigen::Vector3d true_centre = Centroid(truth_points);
    const auto it = placed.find(t.name);
    json e = {{"name", t.name}};
    if (it == placed.end() || !it->second.placed) {
      sum_r2 += 180.0 * 180.0, sum_t2 += diagonal * diagonal;
      e["placed"] = false;
      per.push_back(e);
      continue;
    }
    ++placed_count;
    const Rigid3d p = original_from_assembly.at(it->second.component) * it->second.assembly_from_fragment;
    const Points put = Moved(t.points, p);
    whole_placed.insert(whole_placed.end(), put.begin(), put.end());
    const Eigen::Vector3d put_centre = Centroid(put);
    const double rot = RotationAngle(t.original_from_fragment.inverse() * p) * 180 / M_PI;
    const double trans = (put_centre - true_centre).norm();
    const double chamfer = Chamfer(put, truth_points);
    sum_r2 += rot * rot, sum_t2 += trans * trans;
    accurate += chamfer < threshold;
    // Splicing error over this fragment's points on its breaks.
    std::vector<std::uint8_t> on_break(truth_points.size(), 0);
    for (const auto& nb : t.neighbours) {
      const auto j = by_name.find(nb);
      if (j == by_name.end()) continue;  // a missing piece: its side of the break is not there
      const Points other = Moved(frags[j->second].points, frags[j->second].original_from_fragment);
      const KnnIndex index(other);
      for (std::size_t k = 0; k < truth_points.size(); ++k) {
        float d2 = 0;
        std::uint32_t nearest = 0;
        on_break[k] |= index.NearestWithin(truth_points[k], 1.5f * 1.5f, &nearest, &d2);
      }
    }
    double frag_sum = 0;
    long frag_n = 0;
    for (std::size_t k = 0; k < put.size(); ++k)
      if (on_break[k]) frag_sum += (put[k] - truth_points[k]).norm(), ++frag_n;
    splice_sum += frag_sum, splice_n += frag_n;
    e.update({{"placed", true},
              {"component", it->second.component},
              {"rotation_error_deg", rot},
              {"translation_error_mm", trans},
              {"part_chamfer_mm", chamfer},
              {"accurate", chamfer < threshold},
              {"splicing_error_mm", frag_n ? frag_sum / double(frag_n) : 0.0}});
    per.push_back(e);
  }
  const double n = double(frags.size());

  // Adjacency: the matches the assembly used against the true neighbours present.
  auto key = [](std::string a, std::string b) { return a < b ? a + "|" + b : b + "|" + a; };
  std::set<std::string> true_pairs, used_pairs;
  for (const auto& t : frags)
    for (const auto& nb : t.neighbours)
      if (by_name.count(nb)) true_pairs.insert(key(t.name, nb));
  std::map<std::string, double> score;
  for (const auto& m : as.at("matches")) {
    const std::string k = key(m.at("a").get<std::string>(), m.at("b").get<std::string>());
    score[k] = m.value("credible", true) ? m.at("score").get<double>() : std::min(0.0, m.at("score").get<double>());
    const std::string use = m.value("use", "tree");
    if (use == "tree" || use == "loop") used_pairs.insert(k);
  }
  if (as.contains("gap_fills"))
    for (const auto& g : as.at("gap_fills"))
      for (const auto& t : g.at("touches"))
        used_pairs.insert(key(g.at("fragment").get<std::string>(), t.get<std::string>()));
  if (as.contains("group_joins"))
    for (const auto& g : as.at("group_joins"))
      for (const auto& t : g.at("touches"))
        used_pairs.insert(key(t.at(0).get<std::string>(), t.at(1).get<std::string>()));
  long hit = 0;
  for (const auto& k : used_pairs) hit += true_pairs.count(k);
  // Retrieval: each true fragment ranks every other file by a score; mean average precision
  // against its true neighbours.
  std::vector<std::string> names;
  for (const auto& [name, p] : placed) names.push_back(name);
  auto mean_ap = [&](const std::map<std::string, double>& by_pair) {
    double ap_sum = 0;
    int ap_n = 0;
    for (const auto& t : frags) {
      std::vector<std::pair<double, std::string>> ranked;
      for (const auto& other : names) {
        if (other == t.name) continue;
        const auto it = by_pair.find(key(t.name, other));
        ranked.emplace_back(it == by_pair.end() ? -1e300 : it->second, other);
      }
      // Ties ranked pessimistically (true neighbours last), so that no score is no help.
      std::sort(ranked.begin(), ranked.end(), [&](const auto& x, const auto& y) {
        if (x.first != y.first) return x.first > y.first;
        return true_pairs.count(key(t.name, x.second)) < true_pairs.count(key(t.name, y.second));
      });
      int relevant = 0, seen = 0;
      double ap = 0;
      for (const auto& [s, other] : ranked) {
        ++seen;
        if (true_pairs.count(key(t.name, other))) ap += double(++relevant) / seen;
      }
      if (relevant > 0) ap_sum += ap / relevant, ++ap_n;
    }
    return ap_n ? ap_sum / ap_n : 0.0;
  };
  std::map<std::string, double> baseline;
  for (const auto& m : as.value("retrieval_baseline", json::array()))
    baseline[key(m.at("a").get<std::string>(), m.at("b").get<std::string>())] = m.at("score").get<double>();
  int intruders_excluded = 0, true_excluded = 0;
  for (const auto& [name, p] : placed) {
    if (intruders.count(name)) intruders_excluded += !p.placed;
    else true_excluded += !p.placed;
  }

  return {{"fragments", frags.size()},
          {"placed", placed_count},
          {"rotation_rmse_deg", std::sqrt(sum_r2 / n)},
          {"translation_rmse_mm", std::sqrt(sum_t2 / n)},
          {"part_accuracy", accurate / n},
          {"part_threshold_mm", threshold},
          {"shape_chamfer_mm", whole_placed.empty() ? diagonal : Chamfer(whole_placed, whole_true)},
          {"splicing_error_mm", splice_n ? splice_sum / double(splice_n) : 0.0},
          {"adjacency_precision", used_pairs.empty() ? 0.0 : double(hit) / double(used_pairs.size())},
          {"adjacency_recall", true_pairs.empty() ? 1.0 : double(hit) / double(true_pairs.size())},
          {"retrieval_map", mean_ap(score)},
          {"retrieval_map_kmeans", baseline.empty() ? 0.0 : mean_ap(baseline)},
          {"intruders", intruders.size()},
          {"intruders_excluded", intruders_excluded},
          {"true_fragments_excluded", true_excluded},
          {"per_fragment", per}};
}

}  // namespace

json EvaluateAssembly(const fs::path& assembly_file, const fs::path& truth_file, const EvaluateOptions& o) {
  o.Check();
  try {
    return Evaluate(assembly_file, truth_file, o);
  } catch (const json::exception& e) {
    // A field missing or of the wrong type, somewhere in either file.
    throw InputError(Cat(assembly_file.string(), " (against ", truth_file.string(), "): ", e.what()));
  }
}

}  // namespace sherd
