// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd-scan serve` on the virtual rig, through HTTP as a browser or a script uses it: the
// token, the bounds of the sessions directory, request limits, one scan at a time while
// many clients watch, and a downloaded session byte for byte the command line's.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <future>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/base/file_util.h"
#include "device/serve/server.h"
#include "tests/cli_util.h"

// After the project's headers: OpenSSL's, which it pulls in, trouble Clang's reading of Eigen.
#include <httplib.h>

namespace sherd::serve {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// One server for the whole program (CTest runs it as one case): a scan is the expensive part.
struct Served {
  fs::path dir = testing::ScratchDir("sherd_serve_test");
  std::unique_ptr<Server> server;
  std::thread thread;
  int port = 0;
  std::string token;
  Served() {
    fs::remove_all(dir);
    ServeOptions o;
    o.sessions = dir / "sessions";
    o.port = 0;
    server = std::make_unique<Server>(o);
    port = server->Bind();
    token = server->token();
    thread = std::thread([this] { server->Run(); });
  }
  ~Served() {
    server->Stop();
    thread.join();
    server.reset();
    fs::remove_all(dir);
  }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(60, 0);
    return c;
  }
  httplib::Headers Auth() const { return {{"Authorization", "Bearer " + token}}; }
};

Served& S() {
  static Served s;
  return s;
}

int Status(const httplib::Result& r) { return r ? r->status : -1; }

TEST(Serve, ThePageNeedsNoTokenAndEveryApiCallDoes) {
  auto c = S().Client();
  auto page = c.Get("/");
  ASSERT_EQ(Status(page), 200);
  EXPECT_NE(page->body.find("<title>Sherd rig</title>"), std::string::npos);
  EXPECT_EQ(Status(c.Get("/app.js")), 200);
  EXPECT_EQ(Status(c.Get("/api/status")), 401);
  EXPECT_EQ(Status(c.Get("/api/status", {{"Authorization", "Bearer nope"}})), 401);
  EXPECT_EQ(Status(c.Get("/api/status", {{"Authorization", S().token}})), 401);  // no scheme
  EXPECT_EQ(Status(c.Get("/api/sessions", {{"Authorization", "Bearer " + S().token + "x"}})), 401);
  EXPECT_EQ(Status(c.Post("/api/scans", "{\"name\":\"x\"}", "application/json")), 401);
  EXPECT_EQ(Status(c.Post("/api/login", "{\"token\":\"nope\"}", "application/json")), 401);
  EXPECT_EQ(Status(c.Post("/api/login", json{{"token", S().token}}.dump(), "application/json")), 200);
  const auto status = c.Get("/api/status", S().Auth());
  ASSERT_EQ(Status(status), 200);
  EXPECT_EQ(json::parse(status->body)["scanning"], false);
}

TEST(Serve, NoRequestLeavesTheSessions) {
  const fs::path sessions = S().dir / "sessions";
  fs::create_directories(S().dir / "outside");
  WriteFileAtomically(S().dir / "outside" / "secret.json", std::string("{\"secret\":1}"));
  fs::create_symlink(S().dir / "outside", sessions / "linked");
  auto c = S().Client();
  for (const std::string path :
       {"/api/sessions/linked/files", "/api/sessions/linked/file/secret.json", "/api/sessions/linked.tar",
        "/api/sessions/../outside/file/secret.json", "/api/sessions/%2e%2e/file/outside/secret.json",
        "/api/sessions/x/file/..%2f..%2foutside%2fsecret.json", "/api/sessions/x/file/%2e%2e/%2e%2e/outside/secret.json",
        "/api/sessions/%252e%252e/files", "/api/sessions/.token/files", "/api/sessions/x/file/..\\..\\secret.json"}) {
    const auto r = c.Get(path, S().Auth());
    EXPECT_TRUE(Status(r) == 404 || Status(r) == 400) << path << ": " << Status(r);
    if (r) {
      EXPECT_EQ(r->body.find("secret\":1"), std::string::npos) << path;
    }
  }
  const auto list = c.Get("/api/sessions", S().Auth());
  ASSERT_EQ(Status(list), 200);
  EXPECT_EQ(list->body.find("linked"), std::string::npos) << "a symbolic link is not a session";
  fs::remove(sessions / "linked");
}

TEST(Serve, OversizeAndMalformedBodiesAreRefused) {
  auto c = S().Client();
  EXPECT_EQ(Status(c.Post("/api/scans", S().Auth(), std::string(200 * 1024, ' '), "application/json")), 413);
  EXPECT_EQ(Status(c.Post("/api/scans", S().Auth(), "{not json", "application/json")), 400);
  EXPECT_EQ(Status(c.Post("/api/scans", S().Auth(), "{\"name\": 3}", "application/json")), 400);
  EXPECT_EQ(Status(c.Post("/api/scans", S().Auth(), "{\"name\": \"../x\"}", "application/json")), 404);
  EXPECT_EQ(Status(c.Post("/api/turntable/jog", S().Auth(), "{\"degrees\": 1e9}", "application/json")), 400);
  EXPECT_EQ(Status(c.Get("/api/preview.jpg?pattern=laser", S().Auth())), 400);
}

TEST(Serve, PreviewAndPlatter) {
  auto c = S().Client();
  const auto white = c.Get("/api/preview.jpg?pattern=white", S().Auth());
  ASSERT_EQ(Status(white), 200) << (white ? white->body : "");
  EXPECT_EQ(white->get_header_value("Content-Type"), "image/jpeg");
  EXPECT_EQ(white->body.substr(0, 2), "\xff\xd8");
  const json stats = json::parse(white->get_header_value("X-Sherd-Stats"));
  EXPECT_EQ(stats["histogram"].size(), 64u);
  EXPECT_GT(stats["suggested_exposure_us"].get<double>(), 0);
  EXPECT_GT(stats["sharpness"].get<double>(), 0);
  const auto jog = c.Post("/api/turntable/jog", S().Auth(), "{\"degrees\": 15}", "application/json");
  ASSERT_EQ(Status(jog), 200) << jog->body;
  EXPECT_NEAR(json::parse(jog->body)["angle_deg"].get<double>(), 15, 0.1);
}

// The scan the page starts, watched by 20 preview clients and a status poller, refused a
// second start, and downloaded: the same bytes as `sherd-scan scan` writes.
TEST(Serve, OneScanAtATimeWatchedByManyAndTheSameAsTheCommandLines) {
  auto c = S().Client();
  ASSERT_EQ(Status(c.Get("/api/preview.jpg?pattern=fringe", S().Auth())), 200);
  const auto start = c.Post("/api/scans", S().Auth(), json{{"name", "pot"}, {"views", 6}}.dump(), "application/json");
  ASSERT_EQ(Status(start), 202) << start->body;
  const auto second = c.Post("/api/scans", S().Auth(), json{{"name", "pot2"}, {"views", 6}}.dump(), "application/json");
  EXPECT_EQ(Status(second), 409);
  EXPECT_EQ(Status(c.Post("/api/turntable/jog", S().Auth(), "{\"degrees\": 5}", "application/json")), 409);
  // Browsers that go away mid-request: half a request, then the connection closed.
  for (int i = 0; i < 5; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(std::uint16_t(S().port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    const std::string half = "GET /api/sessions/pot.tar HTTP/1.1\r\nAuthorization: Bearer " + S().token;
    ASSERT_GT(::write(fd, half.data(), half.size()), 0);
    ::close(fd);
  }
  std::atomic<bool> done{false};
  std::vector<std::future<std::pair<int, int>>> viewers;
  for (int i = 0; i < 20; ++i)
    viewers.push_back(std::async(std::launch::async, [&] {
      auto v = S().Client();
      int ok = 0, other = 0;
      while (!done) (Status(v.Get("/api/preview.jpg?pattern=white", S().Auth())) == 200 ? ok : other)++;
      return std::make_pair(ok, other);
    }));
  json status;
  for (int i = 0; i < 600; ++i) {
    status = json::parse(c.Get("/api/status", S().Auth())->body);
    if (!status["scanning"].get<bool>()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  done = true;
  for (auto& f : viewers) {
    const auto [ok, other] = f.get();
    EXPECT_GT(ok, 0);
    EXPECT_EQ(other, 0);
  }
  ASSERT_EQ(status["scan"]["state"], "complete") << status.dump();
  EXPECT_EQ(status["scan"]["view"], 6);
  const auto tar = c.Get("/api/sessions/pot.tar", S().Auth());
  ASSERT_EQ(Status(tar), 200);
  const fs::path got = S().dir / "download", cli = S().dir / "cli";
  fs::create_directories(got);
  WriteFileAtomically(S().dir / "pot.tar", tar->body);
  ASSERT_EQ(testing::RunCommand("tar -xf " + (S().dir / "pot.tar").string() + " -C " + got.string()).status, 0);
  const auto r = testing::RunCommand(std::string(SHERD_SCAN_EXE) + " scan --quiet --rig sim --views 6 --out " + cli.string());
  ASSERT_EQ(r.status, 0) << r.output;
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(cli)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), cli);
    if (rel == "progress.jsonl") continue;  // wall-clock times: not part of the session proper
    ASSERT_TRUE(fs::exists(got / "pot" / rel)) << rel;
    EXPECT_TRUE(ReadFileBytes(e.path()) == ReadFileBytes(got / "pot" / rel)) << rel << " differs";
    ++compared;
  }
  EXPECT_GE(compared, 8);
  const auto files = json::parse(c.Get("/api/sessions/pot/files", S().Auth())->body);
  EXPECT_GE(files.size(), 8u);
  const auto view = c.Get("/api/sessions/pot/file/views/000.ply", S().Auth());
  ASSERT_EQ(Status(view), 200);
  EXPECT_TRUE(std::vector<char>(view->body.begin(), view->body.end()) == ReadFileBytes(cli / "views" / "000.ply"));
}

// `sherd-scan calibrate`'s workflow from the page: here the turntable alone (the virtual
// rig's camera kept), in the scan's slot, its calibration.json then a file like any other.
TEST(Serve, CalibrationFromThePage) {
  auto c = S().Client();
  EXPECT_EQ(Status(c.Post("/api/calibrations", S().Auth(), json{{"name", "c"}, {"skip", {"lens"}}}.dump(), "application/json")), 400);
  EXPECT_EQ(Status(c.Post("/api/calibrations", S().Auth(), json{{"name", "c"}, {"held_poses", 3}}.dump(), "application/json")), 400);
  const auto start = c.Post("/api/calibrations", S().Auth(),
                            json{{"name", "cal"}, {"platter_views", 4}, {"skip", {"camera"}}}.dump(), "application/json");
  ASSERT_EQ(Status(start), 202) << start->body;
  json status;
  for (int i = 0; i < 600; ++i) {
    status = json::parse(c.Get("/api/status", S().Auth())->body);
    if (!status["scanning"].get<bool>()) break;
    EXPECT_EQ(Status(c.Post("/api/scans", S().Auth(), json{{"name", "during"}}.dump(), "application/json")), 409);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_EQ(status["scan"]["state"], "complete") << status.dump();
  EXPECT_EQ(status["scan"]["kind"], "calibration");
  const json sessions = json::parse(c.Get("/api/sessions", S().Auth())->body);
  bool listed = false;
  for (const json& s : sessions) listed |= s["name"] == "cal" && s["kind"] == "calibration" && s["status"] == "complete";
  EXPECT_TRUE(listed) << sessions.dump();
  const auto cal = c.Get("/api/sessions/cal/file/calibration.json", S().Auth());
  ASSERT_EQ(Status(cal), 200);
  EXPECT_TRUE(json::parse(cal->body).contains("cameras"));
}

}  // namespace
}  // namespace sherd::serve
