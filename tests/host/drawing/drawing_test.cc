// SPDX-License-Identifier: GPL-3.0-or-later
// Drawings scored against what the built-in amphora's generator knows: its creases (the
// fluting's valleys, the groove, the lip's edges), its rim and its axis; on the whole vessel
// and on its pieces under random poses. One amphora and one fracture set serve every case.
#include "host/drawing/draw.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <numeric>
#include <random>

#include "common/base/error.h"
#include "common/base/json_util.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/mesh_distance.h"
#include "host/drawing/completion.h"
#include "host/splicing/splice.h"
#include "host/synthetic/fracture.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;

fs::path Scratch() {
  static const fs::path dir = [] {
    const fs::path d = testing::ScratchDir("sherd_drawing_test");
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// The scratch folder goes when the program ends.
struct RemoveScratch : ::testing::Environment {
  void TearDown() override { fs::remove_all(Scratch()); }
};
[[maybe_unused]] const auto* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

AmphoraOptions Amphora() {
  AmphoraOptions o;
  o.segments = 480, o.rows = 400;
  return o;
}

const fs::path& AmphoraFile() {
  static const fs::path file = [] {
    const fs::path f = Scratch() / "amphora.ply";
    WritePly(f, MakeAmphora(Amphora()));
    return f;
  }();
  return file;
}

// A whole vessel is drawn without looking for breaks (splicing's segmentation takes its
// lip, foot and handles for break strips); a piece with.
ModelOptions Sampling(bool breaks = false) {
  ModelOptions m;
  m.spacing_mm = 0.5;
  m.breaks = breaks;
  return m;
}

// Share of `truth` points within `d` of any of `found`.
double Covered(const std::vector<Eigen::Vector3d>& truth, const std::vector<Eigen::Vector3f>& found, double d) {
  if (truth.empty() || found.empty()) return 0;
  const KnnIndex index(found);
  std::size_t hit = 0;
  for (const auto& p : truth) {
    float d2 = 0;
    index.Nearest(p.cast<float>(), &d2);
    hit += std::sqrt(d2) <= d;
  }
  return double(hit) / double(truth.size());
}

struct Zone {
  double z0, z1;
  double min_r = 30;  // the outer wall's (the fluting and the groove lie beyond 30 mm)
};

// Recall: the creases in `zone` found by lines of `kind` within 1 mm; precision: the line
// points (of any kind) on the outer wall in the zone that lie within 1.5 mm of a crease.
void Score(const DrawnModel& d, Zone zone, bool valley, double* recall, double* precision) {
  std::vector<Eigen::Vector3d> truth;
  std::vector<Eigen::Vector3f> creases_f;
  for (const auto& c : AmphoraCreases(Amphora()))
    for (const auto& p : c.points)
      if (p.z() >= zone.z0 && p.z() <= zone.z1 && std::hypot(p.x(), p.y()) > zone.min_r) {
        if (c.valley == valley) truth.push_back(p);
        creases_f.push_back(p.cast<float>());
      }
  std::vector<Eigen::Vector3f> of_kind, in_zone;
  for (const auto& l : d.features.lines)
    for (const auto& p : l.points) {
      if (p.z() < zone.z0 + 1 || p.z() > zone.z1 - 1) continue;
      if ((l.kind == LineKind::kValley) == valley) of_kind.push_back(p);
      in_zone.push_back(p);
    }
  *recall = Covered(truth, of_kind, 1.0);
  std::vector<Eigen::Vector3d> found;
  for (const auto& p : in_zone)
    if (std::abs(std::atan2(p.y(), p.x())) > 0.25 && std::abs(std::abs(std::atan2(p.y(), p.x())) - M_PI) > 0.25)
      found.push_back(p.cast<double>());  // away from the handles
  *precision = Covered(found, creases_f, 1.5);
}

const DrawnModel& DrawnAmphora() {
  static const DrawnModel d = [] {
    DrawOptions o;
    o.model = Sampling();
    return DrawModel(AmphoraFile(), o);
  }();
  return d;
}

TEST(Drawing, FindsTheAmphorasFlutingGrooveAndLip) {
  const DrawnModel& d = DrawnAmphora();
  double recall = 0, precision = 0;
  Score(d, {23, 43}, true, &recall, &precision);
  std::printf("  fluting valleys: recall %.3f precision %.3f\n", recall, precision);
  EXPECT_GT(recall, 0.9);
  EXPECT_GT(precision, 0.9);
  Score(d, {98, 102}, true, &recall, &precision);
  std::printf("  groove: recall %.3f precision %.3f\n", recall, precision);
  EXPECT_GT(recall, 0.9);
  EXPECT_GT(precision, 0.9);
  Score(d, {147, 153, 0}, false, &recall, &precision);
  std::printf("  lip edges (ridges): recall %.3f\n", recall);
  EXPECT_GT(recall, 0.8);
  // A whole vessel: no breaks found, its axis stands the views up.
  EXPECT_TRUE(d.breaks.empty());
  EXPECT_TRUE(d.ToJson()["of_revolution"].get<bool>());
}

TEST(Drawing, TheViewsHoldTheOutlineAndTheVisibleLines) {
  const DrawnModel& d = DrawnAmphora();
  ASSERT_EQ(d.drawing.panels.size(), 3u);
  const Panel& front = d.drawing.panels[0];
  EXPECT_EQ(front.title, "front");
  // Stood up by its axis: 150 mm tall in the front view, about 100 mm across the handles.
  EXPECT_NEAR(front.max.y() - front.min.y(), 150, 2);
  int outlines = 0, lines = 0;
  for (const auto& s : front.strokes) outlines += s.style == StrokeStyle::kOutline, lines += s.style == StrokeStyle::kValley;
  EXPECT_GE(outlines, 1);
  EXPECT_GT(lines, 8);  // the front half of the fluting, the groove
}

// Two parallel squares facing the viewer, the far one larger: a line on the far square
// behind the near one is hidden, one on its uncovered part is drawn.
TEST(Drawing, LinesBehindTheSurfaceAreHidden) {
  PointCloud s;
  for (double x = -20; x <= 20; x += 0.5)
    for (double y = -20; y <= 20; y += 0.5) {
      s.positions.emplace_back(float(x), float(y), -10.f);
      if (std::abs(x) <= 10 && std::abs(y) <= 10) s.positions.emplace_back(float(x), float(y), 0.f);
    }
  s.normals.assign(s.size(), Eigen::Vector3f::UnitZ());
  FeatureLine hidden{LineKind::kRidge, {}, 1}, shown{LineKind::kValley, {}, 1};
  for (double y = -8; y <= 8; y += 0.5) {
    hidden.points.emplace_back(0.f, float(y), -10.f);
    shown.points.emplace_back(15.f, float(y), -10.f);
  }
  const ViewFrame v{"front", Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  const Panel p = DrawView(s, 0.5, {hidden, shown}, {}, v);
  int ridges = 0, valleys = 0, contours = 0;
  for (const auto& st : p.strokes)
    ridges += st.style == StrokeStyle::kRidge, valleys += st.style == StrokeStyle::kValley,
        contours += st.style == StrokeStyle::kContour;
  EXPECT_EQ(ridges, 0);
  EXPECT_EQ(valleys, 1);
  EXPECT_GE(contours, 1);  // the near square's edge, where the depth jumps by 10 mm
}

void ExpectAxis(const VesselProfile& p, const Eigen::Matrix3d& original_from_model, const char* what) {
  const Eigen::Vector3d axis = original_from_model * p.fit.axis.direction;
  const double angle = AxisAngleDeg(axis, Eigen::Vector3d::UnitZ());
  std::printf("  %s: axis %.3f deg (+- %.3f), inliers %.2f, roundness %.2f mm\n", what, angle, p.axis_uncertainty_deg,
              p.fit.inlier_share, p.roundness_mm);
  EXPECT_LT(angle, 0.5) << what;
}

void ExpectRim(const VesselProfile& p, const Eigen::Matrix3d& original_from_model, const char* what) {
  const double truth = 2 * 26.0;  // the generator's profile at the lip
  ASSERT_TRUE(p.rim.has_value()) << what;
  std::printf("  %s: rim %.3f mm (+- %.3f), error %.3f %%\n", what, p.rim->diameter_mm, p.rim->uncertainty_mm,
              100 * (p.rim->diameter_mm / truth - 1));
  EXPECT_LT(std::abs(p.rim->diameter_mm / truth - 1), 0.005) << what;
  EXPECT_GT((original_from_model * p.fit.axis.direction).z(), 0) << what << ": the axis points to the rim";
}

TEST(Profile, TheWholeAmphorasRimAndAxis) {
  const ProfiledModel p = ProfileModel(AmphoraFile(), Sampling());
  ASSERT_TRUE(p.profile.fit.ok) << p.profile.fit.why;
  ExpectAxis(p.profile, Eigen::Matrix3d::Identity(), "whole");
  ExpectRim(p.profile, Eigen::Matrix3d::Identity(), "whole");
  // The wall is 5 mm thick where it is plain (the belly above the fluting).
  for (std::size_t i = 0; i < p.profile.outer.size(); ++i)
    if (std::abs(p.profile.outer[i].z - 60) < 2) {  // where the wall stands upright (the belly's widest)
      EXPECT_NEAR(p.profile.thickness[i], 5, 0.2) << p.profile.outer[i].z;
    }
  EXPECT_NEAR(p.profile.max_diameter_mm, 100, 2.5);
  // The base: the foot's resting edge, 48 mm across (the generator's profile at z = 0).
  ASSERT_TRUE(p.profile.bottom.intact);
  std::printf("  whole: base %.3f mm, error %.3f %%\n", p.profile.bottom.diameter_mm,
              100 * (p.profile.bottom.diameter_mm / 48 - 1));
  EXPECT_LT(std::abs(p.profile.bottom.diameter_mm / 48 - 1), 0.01);
  const nlohmann::json j = p.ToJson();
  EXPECT_EQ(j["format"], "sherd-profile/1");
  EXPECT_NEAR(j["rim"]["diameter_mm"].get<double>(), p.profile.rim->diameter_mm, 1e-9);
}

// Every piece under a random pose: its own axis, and the rim's diameter of those that hold a
// good share of the lip; or (a piece that is mostly a handle, whose tube is the likelier
// body of revolution) an honest refusal, never a wrong axis.
// The amphora in seven pieces, in the original's frame, for the profile and completion cases.
const std::vector<Fragment>& SevenPieces() {
  static const std::vector<Fragment> pieces = [] {
    FractureOptions fo;
    fo.pieces = 7;
    fo.voxel_mm = 0.8;
    fo.seed = 4;
    return FractureMesh(MakeAmphora(Amphora()), fo);
  }();
  return pieces;
}

int LipVertices(const TriangleMesh& m) {
  return int(std::count_if(m.vertices.begin(), m.vertices.end(), [](const auto& v) { return v.z() > 149.5f; }));
}

TEST(Profile, ThePiecesAxesAndRimsUnderRandomPoses) {
  const auto& pieces = SevenPieces();
  std::mt19937 rng(5);
  int axes = 0, rims = 0;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    TriangleMesh m = pieces[k].mesh;
    const int lip = LipVertices(m);
    const Rigid3d original_from_piece = RandomPose(&m, 100, rng);
    const fs::path file = Scratch() / ("piece_" + std::to_string(k) + ".ply");
    WritePly(file, m);
    const ProfiledModel p = ProfileModel(file, Sampling(true));
    if (!p.profile.fit.ok) {
      std::printf("  %s: %s\n", file.stem().c_str(), p.profile.fit.why.c_str());
      continue;
    }
    ExpectAxis(p.profile, original_from_piece.linear(), file.stem().c_str());
    ++axes;
    if (lip < 200) continue;
    ExpectRim(p.profile, original_from_piece.linear(), file.stem().c_str());
    ++rims;
  }
  EXPECT_GE(axes, 5);
  EXPECT_GE(rims, 1);
  // The pieces put back together (as splice's assembled.ply holds them: one file, every
  // piece in the assembly's frame), under a random pose: the vessel's axis and rim again.
  TriangleMesh assembled;
  for (const auto& piece : pieces) assembled.Append(piece.mesh);
  const Rigid3d original_from_assembly = RandomPose(&assembled, 100, rng);
  const fs::path file = Scratch() / "assembled.ply";
  WritePly(file, assembled);
  const ProfiledModel p = ProfileModel(file, Sampling(true));
  ASSERT_TRUE(p.profile.fit.ok) << p.profile.fit.why;
  ExpectAxis(p.profile, original_from_assembly.linear(), "assembled");
  ExpectRim(p.profile, original_from_assembly.linear(), "assembled");
}

// Completion from symmetry: the seven pieces less the two largest that hold no lip (so the
// rim still tops the profile), as a splice leaves them, in the report's section. The ghost
// must lie on the true vessel and cover the missing pieces' surface (but for the handles,
// which are no part of a body of revolution).
TEST(Completion, TheGhostHoldsWhatTwoMissingPiecesLeave) {
  const auto& pieces = SevenPieces();
  std::vector<std::size_t> order(pieces.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return pieces[a].volume_mm3 > pieces[b].volume_mm3; });
  std::vector<std::size_t> missing;
  for (std::size_t k : order)
    if (missing.size() < 2 && LipVertices(pieces[k].mesh) < 200) missing.push_back(k);
  SpliceResult r;
  r.units = "mm";
  r.assembly.components = 1;
  float z0 = 1e9f, z1 = -1e9f;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    if (std::count(missing.begin(), missing.end(), k)) continue;
    const fs::path file = Scratch() / ("kept_" + std::to_string(k) + ".ply");
    WritePly(file, pieces[k].mesh);
    r.fragments.push_back(LoadModel(file, Sampling(true)));
    r.assembly.component.push_back(0);
    r.assembly.assembly_from_fragment.push_back(Rigid3d::Identity());
    for (const auto& v : pieces[k].mesh.vertices) z0 = std::min(z0, v.z()), z1 = std::max(z1, v.z());
  }
  const fs::path out = Scratch() / "completion";
  fs::create_directories(out / "report");
  const std::string html = CompletionReportSection(r, out);
  EXPECT_NE(html.find("Missing: "), std::string::npos) << html;
  EXPECT_NE(html.find("report/completion0_view0.png"), std::string::npos) << html;
  EXPECT_TRUE(fs::exists(out / "report" / "completion0_view1.png"));
  const PointCloud ghost = ReadPly(out / "completion_0.ply").cloud;
  ASSERT_GT(ghost.size(), 1000u);
  const TriangleMesh original = MakeAmphora(Amphora());
  const MeshDistance truth(original);
  std::vector<double> d;
  for (const auto& p : ghost.positions) d.push_back(truth.Distance(p.cast<double>(), 10));
  std::sort(d.begin(), d.end());
  const double on = double(std::upper_bound(d.begin(), d.end(), 1.0) - d.begin()) / double(d.size());
  std::vector<Eigen::Vector3d> lost;  // the missing pieces' own surface, where the pieces kept reach
  for (std::size_t k : missing)
    for (const auto& v : pieces[k].mesh.vertices)
      if (v.z() > z0 + 3 && v.z() < z1 - 3 && std::abs(std::sin(std::atan2(v.y(), v.x()))) > 0.25 &&
          truth.Distance(v.cast<double>(), 1) < 0.05)
        lost.push_back(v.cast<double>());
  const double covered = Covered(lost, ghost.positions, 2.0);
  std::printf("  ghost: %zu points, median %.3f mm from the true vessel, %.1f %% within 1 mm; covers %.1f %% of "
              "the %zu surface points the two missing pieces held\n",
              ghost.size(), d[d.size() / 2], 100 * on, 100 * covered, lost.size());
  EXPECT_LE(d[d.size() / 2], 0.3);
  EXPECT_GE(on, 0.9);
  EXPECT_GE(covered, 0.85);
  // Without the pieces that hold the lip, no rim is claimed: the one intact end left is the
  // base, closed by its floor, and the axis points away from it.
  PointCloud no_lip;
  std::vector<std::uint8_t> intact;
  for (std::size_t k = 0, f = 0; k < pieces.size(); ++k) {
    if (std::count(missing.begin(), missing.end(), k)) continue;
    const AnalysedFragment& m = r.fragments[f++];
    if (LipVertices(pieces[k].mesh) >= 200) continue;
    no_lip.Append(m.sample);
    for (const auto x : m.fracture) intact.push_back(!x);
  }
  const Completion c = CompleteBySymmetry(no_lip, intact, r.fragments[0].spacing_mm);
  ASSERT_TRUE(c.ok) << c.why;
  EXPECT_FALSE(c.profile.rim.has_value()) << "a rim of " << c.profile.rim->diameter_mm << " mm claimed";
  if (c.profile.bottom.intact) {
    EXPECT_GT(c.profile.fit.axis.direction.z(), 0) << "the axis points away from the base, up the vessel";
  }
}

// Real data: Breaking Bad's DrinkBottle broken in two (unit-normalised, no normals). Each
// piece's axis, fitted on its own, mapped by the true obj1_from_obj2 (T^-1: the README),
// is the other's: the same line, and the bottle's widest diameter is the same.
TEST(Profile, TheRealBottlesTwoPiecesShareOneAxis) {
  const fs::path data = fs::path(SHERD_DATA) / "drinkbottle_fractured_62";
  ASSERT_TRUE(fs::exists(data / "solution.json")) << data << ": the real test data is missing (SHERD_DATA_DIR)";
  ModelOptions m;  // its own spacing: the file's units
  const ProfiledModel a = ProfileModel(data / "obj1_challenge.ply", m), b = ProfileModel(data / "obj2_challenge.ply", m);
  ASSERT_TRUE(a.profile.fit.ok && b.profile.fit.ok) << a.profile.fit.why << b.profile.fit.why;
  const nlohmann::json solution = ReadJsonFile(data / "solution.json");
  Eigen::Matrix4d t;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) t(i, j) = solution["T"][std::size_t(i)][std::size_t(j)].get<double>();
  const Rigid3d obj1_from_obj2 = Rigid3d(t).inverse();
  const Axis& a1 = a.profile.fit.axis;
  const Eigen::Vector3d d2 = obj1_from_obj2.linear() * b.profile.fit.axis.direction;
  const Eigen::Vector3d p2 = obj1_from_obj2 * b.profile.fit.axis.point;
  const double angle = AxisAngleDeg(a1.direction, d2);
  const Eigen::Vector3d off = p2 - a1.point;
  const double apart = (off - off.dot(a1.direction) * a1.direction).norm();
  const double radius = a.profile.max_diameter_mm / 2;
  std::printf("  DrinkBottle: axes %.3f deg apart, lines %.5f apart (%.2f %% of the radius); widest %.4f and %.4f\n",
              angle, apart, 100 * apart / radius, a.profile.max_diameter_mm, b.profile.max_diameter_mm);
  EXPECT_LT(angle, 0.5);
  EXPECT_LT(apart, 0.01 * radius);
  EXPECT_NEAR(a.profile.max_diameter_mm / b.profile.max_diameter_mm, 1, 0.03);
}

TEST(Profile, AStoneIsNoBodyOfRevolution) {
  StoneOptions so;
  so.rows = 120, so.segments = 240;
  const fs::path file = Scratch() / "stone.ply";
  WritePly(file, MakeStone(so));
  ModelOptions m;
  m.spacing_mm = 1.0;
  m.breaks = false;
  const ProfiledModel p = ProfileModel(file, m);
  std::printf("  stone: %s (roundness %.2f mm)\n", p.profile.fit.why.c_str(), p.profile.roundness_mm);
  EXPECT_FALSE(p.profile.fit.ok);
  EXPECT_FALSE(p.profile.fit.why.empty());
}

TEST(Drawing, WritesSvgPdfAndPng) {
  const ProfiledModel p = ProfileModel(AmphoraFile(), Sampling());
  for (const char* ext : {".svg", ".pdf", ".png"}) {
    const fs::path f = Scratch() / (std::string("profile") + ext);
    WriteDrawing(p.drawing, f);
    ASSERT_TRUE(fs::exists(f)) << f;
    std::ifstream in(f, std::ios::binary);
    std::string head(8, '\0');
    in.read(head.data(), 8);
    if (std::string(ext) == ".pdf") {
      EXPECT_EQ(head.substr(0, 5), "%PDF-");
    }
    if (std::string(ext) == ".svg") {
      EXPECT_NE(head.find("<?xml"), std::string::npos);
    }
  }
  const cv::Mat png = cv::imread((Scratch() / "profile.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(png.empty());
  // The section is filled black: a good share of the page is ink.
  EXPECT_GT(cv::countNonZero(png < 64), 2000);
  EXPECT_THROW(WriteDrawing(p.drawing, Scratch() / "profile.txt"), InputError);
  EXPECT_EQ(ScaleText(0.5), "1:2");
  EXPECT_EQ(ScaleText(2), "2:1");
}

TEST(DrawCli, DrawsProfilesAndNamesWhatIsWrong) {
  const std::string sherd = SHERD_SHERD_EXE;
  const fs::path svg = Scratch() / "cli.svg", profile = Scratch() / "cli_profile.pdf";
  const std::string model = AmphoraFile().string();
  auto r = testing::RunCommand(sherd + " draw " + model + " --out " + svg.string() + " --spacing 1 --no-breaks --views front");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(svg) && fs::exists(Scratch() / "cli.png")) << r.output;
  r = testing::RunCommand(sherd + " profile " + model + " --out " + profile.string() + " --spacing 1 --no-breaks --bootstrap 4");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(profile) && fs::exists(Scratch() / "cli_profile.json")) << r.output;
  EXPECT_NE(r.output.find("rim diameter"), std::string::npos) << r.output;
  // Bad usage names the option; a stone has no profile (work that failed: exit 1).
  r = testing::RunCommand(sherd + " draw " + model + " --out " + svg.string() + " --scale 1:x");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--scale"), std::string::npos) << r.output;
  r = testing::RunCommand(sherd + " draw " + model + " --out " + (Scratch() / "x.txt").string() + " --views back");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("back"), std::string::npos) << r.output;
  StoneOptions so;
  so.rows = 120, so.segments = 240;
  const fs::path stone = Scratch() / "cli_stone.ply";
  WritePly(stone, MakeStone(so));
  r = testing::RunCommand(sherd + " profile " + stone.string() + " --out " + (Scratch() / "stone.svg").string() +
                          " --spacing 1 --no-breaks");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("not round"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace sherd
