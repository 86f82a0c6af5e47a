// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/session_file.h"

#include <gtest/gtest.h>

#include <string>

#include "common/base/error.h"
#include "common/base/json_util.h"

namespace sherd {
namespace {

using nlohmann::json;

const std::string kSeeds = std::string(SHERD_FIXTURES) + "/fuzz_corpus/session/";

// What the rig's program wrote is read and written back to the same JSON, key for key:
// the fields the type does not model are kept, not dropped.
TEST(SessionFile, TheDevicesFilesRoundTrip) {
  for (const char* name : {"capture.json", "scan.json"}) {
    const json written = ReadJsonFile(kSeeds + name);
    const SessionFile s = SessionFile::FromJson(written, name);
    EXPECT_EQ(s.ToJson(), written) << name;
    EXPECT_EQ(SessionFile::FromJson(s.ToJson(), name).ToJson(), written) << name;
  }
}

TEST(SessionFile, TypedFieldsAreRead) {
  const SessionFile scan = ReadSessionFile(kSeeds + "scan.json");
  ASSERT_TRUE(scan.plan);
  EXPECT_EQ(scan.plan->views, int(scan.views.size()));
  EXPECT_EQ(scan.status, "complete");
  ASSERT_TRUE(scan.ground_truth);
  EXPECT_EQ(scan.ground_truth->views.size(), scan.views.size());
  EXPECT_EQ(scan.ground_truth->mesh, "truth/object.ply");
  for (std::size_t k = 0; k < scan.views.size(); ++k) {
    EXPECT_EQ(scan.views[k].index, int(k));
    EXPECT_EQ(scan.views[k].status, "decoded");
    EXPECT_GT(scan.views[k].points, 0);
    EXPECT_FALSE(scan.views[k].camera.empty());
  }
  const SessionFile capture = ReadSessionFile(kSeeds + "capture.json");
  EXPECT_FALSE(capture.plan);  // one view, no turntable plan
  ASSERT_EQ(capture.views.size(), 1u);
  EXPECT_TRUE(capture.views[0].extra.contains("decode"));
}

TEST(SessionFile, AStructRoundTrips) {
  SessionFile s;
  s.rig = {{"backend", "v4l2"}, {"camera", "/dev/video0"}};
  s.plan = SessionPlan{3, 10, 120};
  s.patterns = {{"format", "sherd-patterns/1"}};
  for (int k = 0; k < 3; ++k) {
    SessionFileView v;
    v.index = k, v.angle_deg = 10 + 120 * k, v.camera = "cam0", v.file = "views/00" + std::to_string(k) + ".ply";
    v.points = 1000 + k, v.status = "decoded";
    s.views.push_back(v);
  }
  s.views[1].camera_index = 0;
  s.status = "stopped";
  s.message = "stall at view 2";
  s.extra["processing"] = {{"crop_above_platter_mm", 1.5}};
  const json j = s.ToJson();
  EXPECT_EQ(j["format"], "sherd-session/1");
  EXPECT_EQ(j["views"][1]["camera"], 0);
  EXPECT_FALSE(j.contains("ground_truth"));  // a real rig has none
  EXPECT_EQ(SessionFile::FromJson(j, "s").ToJson(), j);
}

// Each wrong field is named by its path in the file, never a bare JSON library error.
TEST(SessionFile, BadFieldsAreNamed) {
  const json good = ReadJsonFile(kSeeds + "scan.json");
  struct Case {
    const char* path;
    json value;
    const char* named;
  };
  const Case cases[] = {
      {"/format", "sherd-session/9", "format"},
      {"/views/1/angle_deg", "ninety", "views[1].angle_deg"},
      {"/views/0/index", json(), "views[0].index"},
      {"/plan/views", 0, "plan.views"},
      {"/ground_truth/mesh", 3, "ground_truth.mesh"},
      {"/ground_truth/views/2/camera_from_object", json::array({1, 2, 3}), "ground_truth.views[2].camera_from_object"},
      {"/views", json::object(), "views[]"},
  };
  for (const Case& c : cases) {
    json bad = good;
    bad[json::json_pointer(c.path)] = c.value;
    try {
      SessionFile::FromJson(bad, "f.json");
      ADD_FAILURE() << c.path << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.named), std::string::npos) << c.path << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("f.json"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace sherd
