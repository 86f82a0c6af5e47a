// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/serve/server.h"

#include <httplib.h>

#include <cstdio>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "device/serve/access.h"
#include "device/serve/page_assets.h"
#include "device/serve/rig_service.h"
#include "device/serve/tar.h"

namespace sherd::serve {
namespace fs = std::filesystem;
using nlohmann::json;
using httplib::Request;
using httplib::Response;

void ServeOptions::Check() const {
  rig.Check();
  SHERD_CHECK_INPUT(!sessions.empty(), "serve needs a sessions directory");
  SHERD_CHECK_INPUT(port >= 0 && port <= 65535, "port ", port, " is not a TCP port");
  SHERD_CHECK_INPUT(max_body_bytes >= 1024, "max_body_bytes must be at least 1024");
  SHERD_CHECK_INPUT(threads >= 2 && threads <= 256, "threads must be 2..256");
}

struct Server::Impl {
  ServeOptions o;
  AccessToken token;
  RigService rig;
  httplib::Server http;
  int port = 0;

  explicit Impl(const ServeOptions& options)
      : o(options), token(LoadOrCreateToken(options.sessions / ".sherd-serve-token")), rig(options.rig, options.sessions) {}

  void Routes();
  void Api(const std::string& pattern, bool post, std::function<void(const Request&, Response&)> handler);
};

namespace {

void Reply(Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

json Body(const Request& req) {
  if (req.body.empty()) return json::object();
  json j = json::parse(req.body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw Refused(400, "the request body must be a JSON object");
  return j;
}

template <typename T>
T Field(const json& j, const char* key, T fallback) {
  if (!j.contains(key)) return fallback;
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw Refused(400, Cat("\"", key, "\" has the wrong type"));
  }
}

}  // namespace

// Every API handler: its errors as JSON with the status that fits; a fault of the rig is 500.
void Server::Impl::Api(const std::string& pattern, bool post, std::function<void(const Request&, Response&)> handler) {
  auto wrapped = [handler](const Request& req, Response& res) {
    try {
      handler(req, res);
    } catch (const Refused& e) {
      Reply(res, e.status(), {{"error", e.what()}});
    } catch (const InputError& e) {
      Reply(res, 400, {{"error", e.what()}});
    } catch (const std::exception& e) {
      Reply(res, 500, {{"error", e.what()}});
    }
  };
  if (post) http.Post(pattern, wrapped);
  else http.Get(pattern, wrapped);
}

void Server::Impl::Routes() {
  for (const PageAsset& a : PageAssets())
    http.Get(std::string(a.path), [a](const Request&, Response& res) {
      res.set_content(std::string(a.body), std::string(a.content_type));
      res.set_header("Cache-Control", "no-store");
    });
  // The login is the one API call without the token: it says whether the token is right.
  http.Post("/api/login", [this](const Request& req, Response& res) {
    const json j = json::parse(req.body, nullptr, false);
    const bool ok = j.is_object() && j.contains("token") && j["token"].is_string() &&
                    Authorised(token.value, "Bearer " + j["token"].get<std::string>());
    Reply(res, ok ? 200 : 401, ok ? json{{"ok", true}} : json{{"error", "wrong token"}});
  });
  Api("/api/status", false, [this](const Request&, Response& res) { Reply(res, 200, rig.Status()); });
  Api("/api/preview.jpg", false, [this](const Request& req, Response& res) {
    std::optional<double> exposure;
    if (req.has_param("exposure_us")) exposure = std::stod(req.get_param_value("exposure_us"));
    const PreviewFrame f = rig.Preview(req.has_param("pattern") ? req.get_param_value("pattern") : "white", exposure);
    res.set_content(f.jpeg, "image/jpeg");
    res.set_header("X-Sherd-Stats", json(f.stats.ToJson()).dump());
    res.set_header("X-Sherd-Live", f.live ? "1" : "0");
  });
  Api("/api/turntable/jog", true, [this](const Request& req, Response& res) {
    Reply(res, 200, rig.Jog(Field<double>(Body(req), "degrees", 0.0)));
  });
  Api("/api/scans", true, [this](const Request& req, Response& res) {
    const json j = Body(req);
    rig.StartScan({Field<std::string>(j, "name", ""), Field<int>(j, "views", 0), Field<std::string>(j, "object", "")});
    Reply(res, 202, rig.Status());
  });
  Api("/api/calibrations", true, [this](const Request& req, Response& res) {
    const json j = Body(req);
    CalibrationRequest c;
    c.name = Field<std::string>(j, "name", "");
    c.held_poses = Field<int>(j, "held_poses", c.held_poses);
    c.platter_views = Field<int>(j, "platter_views", c.platter_views);
    for (const std::string& step : Field<std::vector<std::string>>(j, "skip", {})) {
      if (step != "camera" && step != "projector" && step != "turntable")
        throw Refused(400, Cat("skip: camera, projector or turntable, not ", step));
      (step == "camera" ? c.camera : step == "projector" ? c.projector : c.turntable) = false;
    }
    rig.StartCalibration(c);
    Reply(res, 202, rig.Status());
  });
  Api("/api/scans/stop", true, [this](const Request&, Response& res) {
    rig.StopScan();
    Reply(res, 202, rig.Status());
  });
  Api("/api/scans/resume", true, [this](const Request& req, Response& res) {
    rig.ResumeScan(Field<std::string>(Body(req), "name", ""));
    Reply(res, 202, rig.Status());
  });
  Api("/api/sessions", false, [this](const Request&, Response& res) { Reply(res, 200, rig.Sessions()); });
  Api(R"(/api/sessions/([^/]+)/files)", false,
      [this](const Request& req, Response& res) { Reply(res, 200, rig.Files(req.matches[1])); });
  Api(R"(/api/sessions/([^/]+)/file/(.+))", false, [this](const Request& req, Response& res) {
    const fs::path p = InsideSessions(rig.sessions(), req.matches[1], req.matches[2]);
    if (!fs::is_regular_file(p)) throw Refused(404, Cat("no file ", std::string(req.matches[2]), " in session ", std::string(req.matches[1])));
    const std::vector<char> bytes = ReadFileBytes(p);
    res.set_content(std::string(bytes.begin(), bytes.end()), p.extension() == ".json" ? "application/json" : "application/octet-stream");
  });
  Api(R"(/api/sessions/([^/]+)\.tar)", false, [this](const Request& req, Response& res) {
    const std::string name = req.matches[1];
    const fs::path dir = InsideSessions(rig.sessions(), name);
    if (!fs::is_directory(dir)) throw Refused(404, Cat("no session named ", name));
    res.set_content(TarOf(dir, name), "application/x-tar");
    res.set_header("Content-Disposition", "attachment; filename=\"" + name + ".tar\"");
  });
}

Server::Server(const ServeOptions& options) {
  options.Check();
  impl_ = std::make_unique<Impl>(options);
  httplib::Server& h = impl_->http;
  h.set_payload_max_length(options.max_body_bytes);
  h.set_keep_alive_max_count(20);
  h.set_keep_alive_timeout(2);
  h.set_read_timeout(5, 0);
  h.set_write_timeout(10, 0);
  const int threads = options.threads;
  h.new_task_queue = [threads] { return new httplib::ThreadPool(std::size_t(threads)); };
  // Every API request but the login carries the token; the page's own files need none.
  h.set_pre_routing_handler([this](const Request& req, Response& res) {
    if (req.path.rfind("/api/", 0) != 0 || req.path == "/api/login") return httplib::Server::HandlerResponse::Unhandled;
    if (Authorised(impl_->token.value, req.get_header_value("Authorization")))
      return httplib::Server::HandlerResponse::Unhandled;
    Reply(res, 401, {{"error", "this request needs the rig's token (Authorization: Bearer TOKEN)"}});
    return httplib::Server::HandlerResponse::Handled;
  });
  impl_->Routes();
}

Server::~Server() = default;

int Server::Bind() {
  Impl& i = *impl_;
  i.port = i.o.port == 0 ? i.http.bind_to_any_port(i.o.host) : (i.http.bind_to_port(i.o.host, i.o.port) ? i.o.port : -1);
  if (i.port < 0) throw Error(Cat("cannot listen on ", i.o.host, ":", i.o.port, " (in use, or not an address of this machine)"));
  return i.port;
}

void Server::Run() { impl_->http.listen_after_bind(); }
void Server::Stop() { impl_->http.stop(); }
const std::string& Server::token() const { return impl_->token.value; }
bool Server::token_created() const { return impl_->token.created; }

}  // namespace sherd::serve
