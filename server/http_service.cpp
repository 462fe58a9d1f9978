#include "http_service.h"

#include "ecaso/mission.h"
#include "ecaso/render/mission_png.h"
#include "http_problem.h"
#include "http_requests.h"
#include "json_codec.h"
#include "openapi_spec.h"
#include "result_size.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <thread>

namespace ecaso::http {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kJsonContentType = "application/json";

// Set when routing starts on this connection thread and read by the logger on the same thread:
// httplib runs routing, the handler and the logger for one request on one thread.
thread_local Clock::time_point t_request_start;
thread_local bool t_request_timed = false;

struct Route {
  const char* path;
  const char* allow;  // the Allow header of a 405
};
constexpr Route kRoutes[] = {
    {"/v1/missions", "POST"},
    {"/v1/safety-distance", "POST"},
    {"/v1/health", "GET, HEAD"},
    {"/v1/openapi.yaml", "GET, HEAD"},
    {"/metrics", "GET, HEAD"},
};

// A bounded set of route labels keeps /metrics from growing with every path a client invents.
std::string RouteLabel(const std::string& path) {
  for (const auto& route : kRoutes) {
    if (path == route.path) return route.path;
  }
  if (const char* label = SessionRouteLabel(path)) return label;
  return "unmatched";
}

std::string MethodLabel(const std::string& method) {
  static constexpr const char* kKnown[] = {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"};
  for (const char* known : kKnown) {
    if (method == known) return method;
  }
  return "other";
}

// Control characters from a client path would forge log lines.
std::string PrintablePath(const std::string& path) {
  std::string out;
  for (const unsigned char c : path.substr(0, 512)) {
    if (c < 0x20 || c == 0x7f || c == ' ' || c == '"') {
      char escaped[5];
      std::snprintf(escaped, sizeof escaped, "%%%02X", c);
      out += escaped;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::string DetailForStatus(const httplib::Request& request, int status, std::size_t max_body_bytes) {
  switch (status) {
    case 400: return "the request could not be parsed as HTTP";
    case 404: return "no resource at " + PrintablePath(request.path) + "; see GET /v1/openapi.yaml";
    case 413:
      return "the request body is larger than the service accepts (--max-body " + std::to_string(max_body_bytes) +
             " bytes)";
    case 414: return "the request URI is too long";
    default: return "the request failed";
  }
}

struct MissionReply {
  std::string body;
  const char* content_type = kJsonContentType;
};

}  // namespace

std::vector<std::string> ValidateServeConfig(const ServeConfig& config) {
  std::vector<std::string> errors;
  const auto check = [&](bool ok, const std::string& message) {
    if (!ok) errors.push_back(message);
  };
  check(!config.host.empty(), "--host must not be empty");
  check(config.port >= 0 && config.port <= 65535,
        "--port must be in [0, 65535] (got " + std::to_string(config.port) + ")");
  check(config.threads >= 2 && config.threads <= 1024,
        "--threads must be in [2, 1024] (got " + std::to_string(config.threads) + ")");
  check(config.mission_workers >= 1 && config.mission_workers <= 64,
        "--mission-workers must be in [1, 64] (got " + std::to_string(config.mission_workers) + ")");
  check(config.queue_capacity >= config.mission_workers && config.queue_capacity <= 4096,
        "--queue must be in [--mission-workers, 4096] (got " + std::to_string(config.queue_capacity) + ")");
  check(config.queue_capacity < config.threads,
        "--queue must be less than --threads, so health checks always find a free thread (got " +
            std::to_string(config.queue_capacity) + " >= " + std::to_string(config.threads) + ")");
  check(config.max_uavs >= 1, "--max-uavs must be >= 1 (got " + std::to_string(config.max_uavs) + ")");
  check(config.max_steps >= 1, "--max-steps must be >= 1 (got " + std::to_string(config.max_steps) + ")");
  check(config.max_response_bytes >= 1024,
        "--max-response must be >= 1024 bytes (got " + std::to_string(config.max_response_bytes) + ")");
  check(config.max_body_bytes >= 64, "--max-body must be >= 64 bytes (got " + std::to_string(config.max_body_bytes) + ")");
  check(std::isfinite(config.mission_timeout_s) && config.mission_timeout_s > 0.0,
        "--timeout must be > 0 seconds (got " + std::to_string(config.mission_timeout_s) + ")");
  check(std::isfinite(config.shutdown_grace_s) && config.shutdown_grace_s >= 0.0,
        "--shutdown-grace must be >= 0 seconds (got " + std::to_string(config.shutdown_grace_s) + ")");
  check(config.keep_alive_timeout_s >= 1 && config.keep_alive_timeout_s <= 60,
        "--keep-alive must be in [1, 60] seconds (got " + std::to_string(config.keep_alive_timeout_s) + ")");
  check(config.max_sessions >= 1 && config.max_sessions <= 100000,
        "--max-sessions must be in [1, 100000] (got " + std::to_string(config.max_sessions) + ")");
  check(std::isfinite(config.session_ttl_s) && config.session_ttl_s > 0.0,
        "--session-ttl must be > 0 seconds (got " + std::to_string(config.session_ttl_s) + ")");
  return errors;
}

HttpService::HttpService(ServeConfig config) : config_(std::move(config)) {
  missions_ = std::make_unique<MissionQueue>(config_.mission_workers, config_.queue_capacity,
                                             [this](int queued, int running) { metrics_.SetQueueGauges(queued, running); });
  const auto threads = static_cast<std::size_t>(config_.threads);
  server_.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server_.set_payload_max_length(config_.max_body_bytes);
  server_.set_keep_alive_timeout(config_.keep_alive_timeout_s);
  // httplib's default of 5 requests per connection would make clients reconnect constantly.
  server_.set_keep_alive_max_count(1000);
  // Steps run on connection threads: leave room for the queued missions and for health checks.
  sessions_ = std::make_unique<HttpSessions>(SessionLimits{
      config_.max_sessions, config_.session_ttl_s, config_.max_uavs,
      std::max(1, config_.threads - config_.queue_capacity - 2)});
  InstallRoutes();
}

HttpService::~HttpService() {
  Stop();
  missions_->Shutdown();
}

int HttpService::Bind() {
  if (config_.port == 0) {
    port_ = server_.bind_to_any_port(config_.host);
  } else {
    port_ = server_.bind_to_port(config_.host, config_.port) ? config_.port : -1;
  }
  return port_;
}

bool HttpService::Run() {
  run_entered_ = true;
  bool listened = true;
  if (!stop_requested_) listened = server_.listen_after_bind();
  // Every connection thread has joined, so no handler still waits on a mission.
  missions_->Shutdown();
  run_returned_ = true;
  return listened;
}

void HttpService::Stop() {
  std::lock_guard lock(stop_mutex_);
  if (!stop_requested_) {
    stop_requested_at_ns_ = NowNs();
    stop_requested_ = true;
  }
  // httplib's stop() is a no-op until the accept loop runs, so wait for it to start (or for Run
  // to see stop_requested_ and return without listening).
  while (run_entered_ && !run_returned_) {
    if (server_.is_running()) {
      server_.stop();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  while (run_entered_ && !run_returned_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

bool HttpService::ShouldCutMissionsShort() const {
  if (!stop_requested_) return false;
  const double since_stop_s = static_cast<double>(NowNs() - stop_requested_at_ns_.load()) * 1e-9;
  return since_stop_s >= config_.shutdown_grace_s;
}

int HttpService::RetryAfterSeconds() const {
  const double backlog_s =
      mean_mission_seconds_.load() * config_.queue_capacity / std::max(1, config_.mission_workers);
  return static_cast<int>(std::clamp(std::ceil(backlog_s), 1.0, 120.0));
}

void HttpService::InstallRoutes() {
  server_.set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
    t_request_start = Clock::now();
    t_request_timed = true;
    return httplib::Server::HandlerResponse::Unhandled;
  });

  server_.Post("/v1/missions", [this](const httplib::Request& request, httplib::Response& response) {
    HandleMission(request, response);
  });
  server_.Post("/v1/safety-distance", [this](const httplib::Request& request, httplib::Response& response) {
    HandleSafetyDistance(request, response);
  });
  server_.Get("/v1/health", [](const httplib::Request&, httplib::Response& response) {
    json::Document health;
    health["status"] = "ok";
    health["version"] = ECASO_VERSION;
    response.set_content(json::Dump(health), kJsonContentType);
  });
  server_.Get("/v1/openapi.yaml", [](const httplib::Request&, httplib::Response& response) {
    response.set_content(OpenApiYaml(), "application/yaml");
  });
  sessions_->Install(server_);
  server_.Get("/metrics", [this](const httplib::Request&, httplib::Response& response) {
    response.set_content(metrics_.Exposition() + sessions_->MetricsExposition(), "text/plain; version=0.0.4; charset=utf-8");
  });

  // Every other method on a known path is a 405 naming the allowed ones.
  for (const auto& route : kRoutes) {
    const std::string allow = route.allow;
    const auto not_allowed = [allow](const httplib::Request& request, httplib::Response& response) {
      response.set_header("Allow", allow);
      WriteProblem(response, 405, request.method + " is not allowed on " + request.path + "; allowed: " + allow,
                   {{"method", "method " + request.method + " is not one of: " + allow}});
    };
    const std::string path = route.path;
    if (allow == "POST") server_.Get(path, not_allowed);
    else server_.Post(path, not_allowed);
    server_.Put(path, not_allowed);
    server_.Patch(path, not_allowed);
    server_.Delete(path, not_allowed);
    server_.Options(path, not_allowed);
  }

  // Errors httplib produces itself (404, 413, unparsable requests) get a problem document too;
  // responses that already carry one are left alone.
  server_.set_error_handler(httplib::Server::HandlerWithResponse([this](const httplib::Request& request,
                                                                         httplib::Response& response) {
    if (!response.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::vector<FieldError> errors;
    if (response.status == 413) {
      errors.push_back({"", "the body is " + request.get_header_value("Content-Length") +
                                " bytes; the limit is " + std::to_string(config_.max_body_bytes)});
    } else if (response.status == 404) {
      errors.push_back({"path", "no resource at " + PrintablePath(request.path)});
    }
    WriteProblem(response, response.status, DetailForStatus(request, response.status, config_.max_body_bytes), errors);
    return httplib::Server::HandlerResponse::Handled;
  }));

  server_.set_exception_handler([](const httplib::Request& request, httplib::Response& response, std::exception_ptr error) {
    // The client learns only that it failed; the operator gets the reason in the log.
    std::string reason = "unknown exception";
    try {
      if (error) std::rethrow_exception(error);
    } catch (const std::exception& e) {
      reason = e.what();
    } catch (...) {
    }
    std::fprintf(stderr, "ecaso serve: internal error on %s %s: %s\n", request.method.c_str(),
                 PrintablePath(request.path).c_str(), reason.c_str());
    WriteProblem(response, 500, "the service failed to handle this request; the failure is logged");
  });

  server_.set_logger([this](const httplib::Request& request, const httplib::Response& response) {
    LogRequest(request, response);
  });
}

void HttpService::LogRequest(const httplib::Request& request, const httplib::Response& response) {
  const double seconds =
      t_request_timed ? std::chrono::duration<double>(Clock::now() - t_request_start).count() : 0.0;
  t_request_timed = false;
  metrics_.ObserveRequest(RouteLabel(request.path), MethodLabel(request.method), response.status, seconds);
  if (!config_.access_log) return;
  char line[768];
  std::snprintf(line, sizeof line, "%s %s %d %zu %.1fms\n", MethodLabel(request.method).c_str(),
                PrintablePath(request.path).c_str(), response.status, response.body.size(), seconds * 1e3);
  std::lock_guard lock(log_mutex_);
  std::fputs(line, stderr);
}

void HttpService::HandleSafetyDistance(const httplib::Request& request, httplib::Response& response) {
  if (!IsJsonMediaType(request.get_header_value("Content-Type"))) {
    WriteProblem(response, 415, "the body must be application/json",
                 {{"Content-Type", "Content-Type must be application/json (got \"" +
                                       request.get_header_value("Content-Type") + "\")"}});
    return;
  }
  const JsonBody body = ParseJsonBody(request.body);
  if (!body.document) {
    WriteProblem(response, body.status, body.status == 400 ? "the body is not valid JSON" : "the body has invalid values",
                 body.errors);
    return;
  }
  const SafetyDistanceParse parsed = ParseSafetyDistanceRequest(*body.document);
  if (!parsed.request) {
    WriteProblem(response, 422, "the safety-distance request is invalid", parsed.errors);
    return;
  }
  const SafetyDistanceAnswer answer = AnswerSafetyDistance(*parsed.request);
  if (!answer.value) {
    WriteProblem(response, 422, "the safety-distance request is outside the computable range", answer.errors);
    return;
  }
  response.set_content(json::Dump(SafetyDistanceToJson(*answer.value)), kJsonContentType);
}

void HttpService::HandleMission(const httplib::Request& request, httplib::Response& response) {
  if (!IsJsonMediaType(request.get_header_value("Content-Type"))) {
    WriteProblem(response, 415, "the scenario must be sent as application/json",
                 {{"Content-Type", "Content-Type must be application/json (got \"" +
                                       request.get_header_value("Content-Type") + "\")"}});
    return;
  }
  const MissionRepresentation representation = NegotiateMissionRepresentation(request.get_header_value("Accept"));
  if (representation == MissionRepresentation::kNotAcceptable) {
    WriteProblem(response, 406, "the mission result is available as application/json or image/png",
                 {{"Accept", "Accept must allow application/json or image/png (got \"" +
                                 request.get_header_value("Accept") + "\")"}});
    return;
  }
  const JsonBody body = ParseJsonBody(request.body);
  if (!body.document) {
    WriteProblem(response, body.status, body.status == 400 ? "the body is not valid JSON" : "the scenario has invalid values",
                 body.errors);
    return;
  }
  MissionQueryParse query = ParseMissionQuery(request.params);
  json::ScenarioParse parsed = json::ParseScenario(*body.document, ValidationLimits{config_.max_uavs, config_.max_steps});
  if (parsed.scenario && query.errors.empty()) {
    // Refused up front: the response could be far larger than the 1 MiB request (issue 12).
    Scenario sized = *parsed.scenario;
    const bool png_only = representation == MissionRepresentation::kPng;
    if (png_only) sized.output = OutputSettings{false, false};
    const bool image = png_only || query.query.include_image;
    const auto pixels = image ? static_cast<std::uint64_t>(query.query.render.width) * query.query.render.height : 0;
    parsed.errors = json::CheckResultSize(sized, config_.max_response_bytes, "--max-response", pixels);
    if (!parsed.errors.empty()) parsed.scenario.reset();
  }
  if (!parsed.scenario || !query.errors.empty()) {
    std::vector<FieldError> errors = std::move(query.errors);
    errors.insert(errors.end(), parsed.errors.begin(), parsed.errors.end());
    WriteProblem(response, 422, "the scenario is invalid; every problem is listed in errors", errors);
    return;
  }

  const bool want_png = representation == MissionRepresentation::kPng;
  const bool want_image = want_png || query.query.include_image;
  auto scenario = std::make_shared<const Scenario>(std::move(*parsed.scenario));
  auto reply = std::make_shared<std::promise<MissionReply>>();
  std::future<MissionReply> reply_future = reply->get_future();
  const render::RenderOptions render_options = query.query.render;

  const bool admitted = missions_->TrySubmit([this, scenario, reply, want_png, want_image,
                                              render_options]() -> MissionQueue::Publish {
    try {
      const auto started = Clock::now();
      MissionControl control;
      control.wall_time_limit = config_.mission_timeout_s;
      control.should_stop = [this] { return ShouldCutMissionsShort(); };
      const MissionResult result = RunMission(*scenario, control);
      const double elapsed_s = std::chrono::duration<double>(Clock::now() - started).count();
      mean_mission_seconds_ = 0.8 * mean_mission_seconds_.load() + 0.2 * elapsed_s;
      const auto& solver = result.metrics.solver;
      metrics_.ObserveMission(AsString(result.status), solver.total_ms * 1e-3, solver.solves, solver.failures);

      MissionReply out;
      if (want_png) {
        const std::vector<unsigned char> png = render::RenderMissionPng(*scenario, result, render_options);
        out.body.assign(png.begin(), png.end());
        out.content_type = "image/png";
      } else {
        json::Document document = json::ResultToJson(result, *scenario);
        if (want_image) {
          document["image_png_base64"] = Base64Encode(render::RenderMissionPng(*scenario, result, render_options));
        }
        out.body = json::Dump(document);
      }
      return [reply, out = std::move(out)]() mutable { reply->set_value(std::move(out)); };
    } catch (...) {
      return [reply, error = std::current_exception()] { reply->set_exception(error); };
    }
  });
  if (!admitted) {
    metrics_.ObserveRejectedMission();
    const int retry_after = RetryAfterSeconds();
    response.set_header("Retry-After", std::to_string(retry_after));
    WriteProblem(response, 503,
                 "the mission queue is full (" + std::to_string(missions_->capacity()) +
                     " missions admitted); retry after " + std::to_string(retry_after) + " s");
    return;
  }
  // get() rethrows a mission failure here, on the connection thread, where the exception
  // handler turns it into a bare 500.
  MissionReply out = reply_future.get();
  response.set_content(std::move(out.body), out.content_type);
}

}  // namespace ecaso::http
