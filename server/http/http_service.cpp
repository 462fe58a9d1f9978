#include "http_service.h"

#include "http_guarded_server.h"
#include "http_problem.h"
#include "content_negotiation.h"
#include "json_body.h"
#include "mission_query.h"
#include "ecaso/render/mission_html.h"
#include "safety_distance_request.h"
#include "mission_budget_caps.h"
#include "json_codec.h"
#include "openapi_spec.h"
#include "result_size.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// A held result is written or given up within the write timeout (Retry-After stays within 120 s).
int HeldResultsRetryAfter(const ServeConfig& config) {
  return static_cast<int>(std::clamp(std::ceil(config.write_timeout_s), 1.0, 120.0));
}

// The solver budgets a mission or a session may ask for on this service.
MissionBudgetCaps BudgetCapsOf(const ServeConfig& config) {
  return {config.max_step_time_limit_s, config.max_node_limit, config.max_tree_iteration_limit,
          config.max_ipopt_iterations};
}

// The scenario caps a mission is validated under on this service.
ValidationLimits ScenarioLimitsOf(const ServeConfig& config) {
  ValidationLimits limits;
  limits.max_uavs = config.max_uavs;
  limits.max_steps = config.max_steps;
  limits.max_obstacles = config.max_obstacles;
  limits.max_obstacle_vertices = config.max_obstacle_vertices;
  return limits;
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::string DetailForStatus(const httplib::Request& request, int status, std::size_t max_body_bytes) {
  switch (status) {
    case 400: return "the request could not be parsed as HTTP";
    case 404: return "no resource at " + PrintablePath(request.path) + "; see GET /v1/openapi.yaml";
    case 408: return "the request did not arrive in time (--request-timeout)";
    case 413:
      return "the request body is larger than the service accepts (--max-body " + std::to_string(max_body_bytes) +
             " bytes)";
    case 414: return "the request URI is too long";
    default: return "the request failed";
  }
}

}  // namespace

namespace {

ConnectionLimits LimitsOf(const ServeConfig& config) {
  ConnectionLimits limits;
  const auto ms = [](double seconds) { return std::chrono::milliseconds(static_cast<long long>(seconds * 1000.0)); };
  limits.keep_alive = ms(config.keep_alive_timeout_s);
  limits.request_timeout = ms(config.request_timeout_s);
  limits.write_timeout = ms(config.write_timeout_s);
  limits.max_body_bytes = config.max_body_bytes;
  limits.max_connections = config.max_connections;
  limits.threads = config.threads;
  return limits;
}

}  // namespace

HttpService::HttpService(ServeConfig config) : config_(std::move(config)), server_(LimitsOf(config_)) {
  const int slots = std::max(1, config_.mission_workers);
  for (int i = 0; i < slots; ++i) workers_.push_back(std::make_unique<worker::WorkerProcess>());
  worker_pids_.assign(static_cast<std::size_t>(slots), -1);
  MissionQueue::SlotHooks hooks;
  hooks.on_start = [this](int slot) { StartWorker(slot); };
  hooks.on_stop = [this](int slot) {
    workers_[static_cast<std::size_t>(slot)]->Retire();
    std::lock_guard lock(worker_pids_mutex_);
    worker_pids_[static_cast<std::size_t>(slot)] = -1;
  };
  missions_ = std::make_unique<MissionQueue>(
      slots, config_.queue_capacity, [this](int queued, int running) { metrics_.SetQueueGauges(queued, running); },
      std::move(hooks));
  // httplib's default of 5 requests per connection would make clients reconnect constantly.
  server_.set_keep_alive_max_count(1000);
  // httplib advertises this in every response's Keep-Alive header (its default is 5 s), while the
  // guarded loop closes idle connections after keep_alive_timeout_s. A client that trusts a longer
  // advertised timeout reuses a connection the server has just closed, and a POST sent on it fails.
  server_.set_keep_alive_timeout(config_.keep_alive_timeout_s);
  // Steps run on connection threads: leave room for the queued missions and for health checks.
  SessionLimits session_limits;
  session_limits.max_sessions = config_.max_sessions;
  session_limits.idle_ttl_s = config_.session_ttl_s;
  session_limits.max_uavs = config_.max_uavs;
  session_limits.max_obstacles = config_.max_obstacles;
  session_limits.max_obstacle_vertices = config_.max_obstacle_vertices;
  session_limits.max_concurrent_steps = std::max(1, config_.threads - config_.queue_capacity - 2);
  session_limits.budget_caps = BudgetCapsOf(config_);
  session_limits.worker_executable = config_.worker_executable;
  session_limits.kill_grace_s = config_.kill_grace_s;
  session_limits.max_worker_memory_bytes = static_cast<std::uint64_t>(config_.max_worker_memory_mib) << 20;
  if (config_.session_store != kNoSessionStore) session_limits.store_path = config_.session_store;
  session_limits.store_full_sync = config_.session_store_sync != "normal";
  sessions_ = std::make_unique<HttpSessions>(session_limits);
  InstallRoutes();
}

HttpService::~HttpService() {
  Stop();
  missions_->Shutdown();
}

int HttpService::Bind() {
  port_ = server_.BindAndListen(config_.host, config_.port, std::min(config_.max_connections, 4096), bind_error_);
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

double HttpService::SecondsSinceStop() const {
  if (!stop_requested_) return -1.0;
  return static_cast<double>(NowNs() - stop_requested_at_ns_.load()) * 1e-9;
}

bool HttpService::ShouldCutMissionsShort() const { return SecondsSinceStop() >= config_.shutdown_grace_s; }

std::vector<int> HttpService::WorkerPids() const {
  std::lock_guard lock(worker_pids_mutex_);
  return worker_pids_;
}

void HttpService::StartWorker(int slot) {
  auto& process = *workers_[static_cast<std::size_t>(slot)];
  std::string error;
  // A process that is itself a worker must never start workers: with a binary that is not
  // ecaso (a test program named by mistake) that would recurse.
  if (std::getenv(worker::kWorkerEnvironmentVariable) != nullptr) {
    error = std::string("refusing to start a mission worker from inside one (") + worker::kWorkerEnvironmentVariable +
            " is set)";
  } else if (config_.worker_executable.empty()) {
    error = "no mission worker executable is configured";
  } else if (process.Spawn(config_.worker_executable, error)) {
    error.clear();
  }
  if (!error.empty()) std::fprintf(stderr, "ecaso serve: mission worker %d: %s\n", slot, error.c_str());
  std::lock_guard lock(worker_pids_mutex_);
  worker_pids_[static_cast<std::size_t>(slot)] = process.running() ? process.pid() : -1;
}

int HttpService::RetryAfterSeconds() const {
  const double backlog_s =
      mean_mission_seconds_.load() * config_.queue_capacity / std::max(1, config_.mission_workers);
  return static_cast<int>(std::clamp(std::ceil(backlog_s), 1.0, 120.0));
}

bool HttpService::HoldingTooManyResults() const {
  return held_response_bytes_.load() >= (config_.max_held_responses_mib << 20);
}

std::string HttpService::HeldResultsDetail() const {
  char detail[256];
  std::snprintf(detail, sizeof detail,
                "the service holds %.1f MiB of mission results its clients have not read yet (--max-held-responses "
                "%llu MiB); retry after %d s",
                static_cast<double>(held_response_bytes_.load()) / (1 << 20),
                static_cast<unsigned long long>(config_.max_held_responses_mib), HeldResultsRetryAfter(config_));
  return detail;
}

std::shared_ptr<void> HttpService::HoldResult(std::uint64_t bytes) {
  held_response_bytes_ += bytes;
  class Held {
   public:
    Held(std::atomic<std::uint64_t>& total, std::uint64_t bytes) : total_(total), bytes_(bytes) {}
    Held(const Held&) = delete;
    Held& operator=(const Held&) = delete;
    ~Held() { total_ -= bytes_; }

   private:
    std::atomic<std::uint64_t>& total_;
    std::uint64_t bytes_;
  };
  return std::make_shared<Held>(held_response_bytes_, bytes);
}

void HttpService::InstallRoutes() {
  server_.set_pre_routing_handler([this](const httplib::Request& request, httplib::Response& response) {
    GuardedServer::BeginBody();
    t_request_start = Clock::now();
    t_request_timed = true;
    // Refused before the body is read, so the connection cannot be reused: what follows the
    // headers is not known to be the next request.
    if (auto problem = CheckRequestFraming(request, config_.max_body_bytes)) {
      GuardedServer::CloseAfterResponse(response);
      WriteProblem(response, problem->status, DetailForStatus(request, problem->status, config_.max_body_bytes),
                   {problem->error});
      return httplib::Server::HandlerResponse::Handled;
    }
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
    const ServerGauges gauges{server_.open_connections(), server_.idle_connections(), server_.idle_connections_shed(),
                              held_response_bytes_.load()};
    response.set_content(metrics_.Exposition() + ServerGaugesExposition(gauges) + sessions_->MetricsExposition(),
                         "text/plain; version=0.0.4; charset=utf-8");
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
    if (GuardedServer::CurrentRequestOverLimit()) {
      // httplib reports a read it could not finish as 400; this one stopped at the byte limit.
      response.status = 413;
      GuardedServer::CloseAfterResponse(response);
      errors.push_back({"", "the body (or headers) went past the limit of " + std::to_string(config_.max_body_bytes) +
                                " bytes before it ended"});
    } else if (GuardedServer::CurrentRequestTimedOut()) {
      // Likewise a read that stopped at the request deadline.
      response.status = 408;
      GuardedServer::CloseAfterResponse(response);
      char message[160];
      std::snprintf(message, sizeof message, "the headers and body must arrive within %g s of the request's first byte",
                    config_.request_timeout_s);
      errors.push_back({"", message});
    } else if (response.status == 414) {
      errors.push_back({"path", "the request line (method, path and query) may take at most " +
                                    std::to_string(kMaxRequestLineBytes) + " bytes"});
    } else if (response.status == 413) {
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
    WriteProblem(response, 406, "the mission result is available as application/json, image/png, application/geo+json, image/gif or text/html",
                 {{"Accept", "Accept must allow application/json, image/png, application/geo+json, image/gif or text/html (got \"" +
                                 request.get_header_value("Accept") + "\")"}});
    return;
  }
  json::ScenarioParse parsed = json::ParseScenarioText(request.body, ScenarioLimitsOf(config_));
  if (parsed.json_failure != json::JsonFailure::kNone) {
    const bool malformed = parsed.json_failure == json::JsonFailure::kMalformed;
    WriteProblem(response, malformed ? 400 : 422, malformed ? "the body is not valid JSON" : "the scenario has invalid values",
                 parsed.errors);
    return;
  }
  if (representation == MissionRepresentation::kGeoJson && parsed.scenario && !parsed.frame) {
    WriteProblem(response, 406, "application/geo+json needs a geodetic scenario",
                 {{"Accept", "application/geo+json is WGS84 [lon, lat] (RFC 7946): the scenario must give "
                             "frame.origin and its positions in [lon, lat], or ask for application/json"}});
    return;
  }
  MissionQueryParse query = ParseMissionQuery(request.params);
  if (parsed.scenario && query.errors.empty()) query.errors = render::ValidateRenderOptionsFor(*parsed.scenario, query.query.render);
  if (representation == MissionRepresentation::kGif && query.errors.empty()) query.errors = AnimationErrors(query.query);
  if (parsed.scenario && query.errors.empty()) {
    // Refused up front: the response could be far larger than the 1 MiB request.
    Scenario sized = *parsed.scenario;
    const bool png_only = representation == MissionRepresentation::kPng;
    const bool gif_only = representation == MissionRepresentation::kGif;
    const bool html_only = representation == MissionRepresentation::kHtml;
    if (png_only || gif_only || html_only) sized.output = OutputSettings{false, false};
    // GeoJSON holds the true paths only: sized as the JSON with every trajectory, an upper bound.
    if (representation == MissionRepresentation::kGeoJson) sized.output = OutputSettings{true, false};
    const bool image = png_only || query.query.include_image;
    const auto pixels = image ? static_cast<std::uint64_t>(query.query.render.width) * query.query.render.height : 0;
    parsed.errors = json::CheckResultSize(sized, config_.max_response_bytes, "--max-response", pixels, image || gif_only || html_only);
    if (html_only && parsed.errors.empty()) {
      const std::size_t bound = render::HtmlByteBound(sized);
      if (bound > config_.max_response_bytes) {
        parsed.errors.push_back({"Accept", "the replay page could take up to " + std::to_string(bound) +
                                               " bytes, over --max-response " + std::to_string(config_.max_response_bytes) +
                                               "; lower max_steps or the fleet"});
      }
    }
    if (gif_only && parsed.errors.empty()) {
      // Every UAV may fly all max_steps: the frames and their bytes are bounded before flying.
      render::AnimationOptions& animation = query.query.animation;
      const std::size_t points = static_cast<std::size_t>(sized.max_steps) + 1;
      // Without an explicit frames, take the most frames whose worst case fits the response cap.
      while (!query.query.frames_given && animation.max_frames > 1 &&
             render::AnimationByteBound(render::AnimationSteps(points, animation.max_frames).size(), animation.width,
                                        animation.height) > config_.max_response_bytes) {
        animation.max_frames = std::max(1, animation.max_frames * 9 / 10);
      }
      const std::size_t frames = render::AnimationSteps(points, animation.max_frames).size();
      const std::uint64_t bound = render::AnimationByteBound(frames, animation.width, animation.height);
      if (bound > config_.max_response_bytes) {
        parsed.errors.push_back({"frames", "the animation could take up to " + std::to_string(bound) +
                                               " bytes, over --max-response " + std::to_string(config_.max_response_bytes) +
                                               "; lower frames, width or height"});
      }
    }
    if (!parsed.errors.empty()) parsed.scenario.reset();
  }
  if (!parsed.scenario || !query.errors.empty()) {
    std::vector<FieldError> errors = std::move(query.errors);
    errors.insert(errors.end(), parsed.errors.begin(), parsed.errors.end());
    WriteProblem(response, 422, "the scenario is invalid; every problem is listed in errors", errors);
    return;
  }

  std::vector<FieldError> over_budget = MissionBudgetErrors(
      *parsed.scenario, BudgetCapsOf(config_));
  if (!over_budget.empty()) {
    WriteProblem(response, 422, "the scenario asks for solver budgets beyond this service's caps", over_budget);
    return;
  }

  if (HoldingTooManyResults()) {
    metrics_.ObserveRejectedMission();
    response.set_header("Retry-After", std::to_string(HeldResultsRetryAfter(config_)));
    WriteProblem(response, kResultsUnreadProblem, 503, HeldResultsDetail());
    return;
  }

  worker::MissionJob job;
  job.scenario_text = request.body;
  job.wall_time_limit_s = config_.mission_timeout_s;
  job.want_png = representation == MissionRepresentation::kPng;
  job.want_geojson = representation == MissionRepresentation::kGeoJson;
  job.want_gif = representation == MissionRepresentation::kGif;
  job.want_html = representation == MissionRepresentation::kHtml;
  job.include_image = representation == MissionRepresentation::kJson && query.query.include_image;
  job.query.assign(request.params.begin(), request.params.end());
  if (job.want_gif && !query.query.frames_given) {
    job.query.emplace_back("frames", std::to_string(query.query.animation.max_frames));
  }
  auto reply = std::make_shared<std::promise<MissionReply>>();
  std::future<MissionReply> reply_future = reply->get_future();

  // The connection thread waits below until the reply is published, so its socket stays open
  // for as long as the slot may look at it.
  const int client_socket = GuardedServer::CurrentSocket();
  const bool admitted = missions_->TrySubmit([this, job = std::move(job), reply, client_socket](int slot) -> MissionQueue::Publish {
    try {
      return [reply, out = FlyOnWorker(slot, job, client_socket)]() mutable { reply->set_value(std::move(out)); };
    } catch (...) {
      return [reply, error = std::current_exception()] { reply->set_exception(error); };
    }
  });
  if (!admitted) {
    metrics_.ObserveRejectedMission();
    const int retry_after = RetryAfterSeconds();
    response.set_header("Retry-After", std::to_string(retry_after));
    if (stop_requested_) {
      WriteProblem(response, kShuttingDownProblem, 503, "the service is shutting down");
      return;
    }
    WriteProblem(response, 503,
                 "the mission queue is full (" + std::to_string(missions_->capacity()) +
                     " missions admitted); retry after " + std::to_string(retry_after) + " s");
    return;
  }
  // get() rethrows a failure here, on the connection thread, where the exception handler turns
  // it into a problem document without internals.
  MissionReply out = reply_future.get();
  if (out.status == 200) {
    response.body = std::move(out.body);
    response.set_header("Content-Type", out.content_type);
    // The Response outlives the write of its body and is destroyed right after it (written,
    // failed or timed out): its releaser holds the count of the body until then.
    response.content_provider_resource_releaser_ = [held = std::move(out.held)](bool) {};
    return;
  }
  if (out.retry_after_s > 0) response.set_header("Retry-After", std::to_string(out.retry_after_s));
  WriteProblem(response, out.kind.value_or(ProblemKindFor(out.status)), out.status, out.detail);
}

HttpService::MissionReply HttpService::FlyOnWorker(int slot, const worker::MissionJob& job, int client_socket) {
  if (std::optional<MissionReply> refused = RefusalBeforeFlight(client_socket)) return std::move(*refused);
  if (std::optional<MissionReply> refused = EnsureWorker(slot)) return std::move(*refused);
  worker::WorkerProcess& process = *workers_[static_cast<std::size_t>(slot)];
  KillReason kill_reason = KillReason::kNone;
  worker::Exchange exchange = RunWatched(process, job, client_socket, kill_reason);
  MissionReply reply = ReplyFor(slot, std::move(exchange), kill_reason);
  RecycleOrReplaceWorker(slot);
  return reply;
}

HttpService::MissionReply HttpService::AbandonedReply() {
  MissionReply reply;
  reply.status = kClientClosedStatus;
  reply.kind = kClientClosedProblem;
  reply.detail = "the client closed its connection; the mission was dropped";
  return reply;
}

std::optional<HttpService::MissionReply> HttpService::RefusalBeforeFlight(int client_socket) {
  if (PeerHasHungUp(client_socket)) {
    metrics_.ObserveAbandonedMission();
    return AbandonedReply();
  }
  MissionReply reply;
  if (ShouldCutMissionsShort()) {
    reply.status = 503;
    reply.kind = kShuttingDownProblem;
    reply.detail = "the service is shutting down; the mission was not started";
    return reply;
  }
  // Checked again here: the results of the missions ahead of this one in the queue count too.
  if (HoldingTooManyResults()) {
    metrics_.ObserveRejectedMission();
    reply.status = 503;
    reply.kind = kResultsUnreadProblem;
    reply.detail = HeldResultsDetail();
    reply.retry_after_s = HeldResultsRetryAfter(config_);
    return reply;
  }
  return std::nullopt;
}

std::optional<HttpService::MissionReply> HttpService::EnsureWorker(int slot) {
  auto& process = *workers_[static_cast<std::size_t>(slot)];
  // A worker killed while idle is replaced now, not found dead by the mission handed to it.
  if (process.running() && !process.Alive()) {
    metrics_.ObserveWorkerLoss("crash");
    std::fprintf(stderr, "ecaso serve: mission worker of slot %d ended while idle; starting a new one\n", slot);
  }
  if (!process.running()) StartWorker(slot);
  if (process.running()) return std::nullopt;
  MissionReply reply;
  reply.status = 503;
  reply.kind = kWorkerLostProblem;
  reply.detail = "no mission worker could be started; retry later";
  reply.retry_after_s = 5;
  return reply;
}

worker::Exchange HttpService::RunWatched(worker::WorkerProcess& process, const worker::MissionJob& job,
                                         int client_socket, KillReason& kill_reason) {
  const auto started = Clock::now();
  const auto overrun = std::chrono::duration<double>(config_.kill_grace_s);
  const auto mission_kill_at = started + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(config_.mission_timeout_s) + overrun);
  const std::uint64_t memory_cap = static_cast<std::uint64_t>(config_.max_worker_memory_mib) << 20;
  const auto verdict = [&]() {
    if (process.ResidentBytes() > memory_cap) {
      kill_reason = KillReason::kMemory;
      return worker::WaitVerdict::kKill;
    }
    if (PeerHasHungUp(client_socket)) {
      kill_reason = KillReason::kAbandoned;
      return worker::WaitVerdict::kKill;
    }
    if (Clock::now() >= mission_kill_at) {
      kill_reason = KillReason::kDeadline;
      return worker::WaitVerdict::kKill;
    }
    const double since_stop_s = SecondsSinceStop();
    if (since_stop_s >= config_.shutdown_grace_s + config_.kill_grace_s) {
      kill_reason = KillReason::kShutdown;
      return worker::WaitVerdict::kKill;
    }
    if (since_stop_s >= config_.shutdown_grace_s) return worker::WaitVerdict::kAskToStop;
    return worker::WaitVerdict::kKeepWaiting;
  };
  worker::Exchange exchange = process.Run(job, verdict);
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - started).count();
  mean_mission_seconds_ = 0.8 * mean_mission_seconds_.load() + 0.2 * elapsed_s;
  return exchange;
}

HttpService::MissionReply HttpService::ReplyFor(int slot, worker::Exchange exchange, KillReason kill_reason) {
  MissionReply reply;
  switch (exchange.status) {
    case worker::ExchangeStatus::kAnswered:
      if (exchange.outcome.ok) {
        reply.body = std::move(exchange.outcome.body);
        reply.held = HoldResult(reply.body.size());  // counted before the mission shows in the metrics
        reply.content_type = exchange.outcome.content_type;
        metrics_.ObserveMission(exchange.outcome.mission_status, exchange.outcome.solver_seconds,
                                exchange.outcome.solves, exchange.outcome.failures);
      } else {
        std::fprintf(stderr, "ecaso serve: mission worker %d failed a mission: %s\n", slot,
                     exchange.outcome.error.c_str());
        reply.status = 500;
        reply.detail = "the mission failed inside the service; the operator's log has the reason";
      }
      break;
    case worker::ExchangeStatus::kKilled:
      return ReplyForKill(kill_reason);
    case worker::ExchangeStatus::kDied:
      metrics_.ObserveWorkerLoss("crash");
      std::fprintf(stderr, "ecaso serve: mission worker of slot %d lost during a mission: %s\n", slot,
                   exchange.why.c_str());
      reply.status = 503;
      reply.kind = kWorkerLostProblem;
      reply.detail = "the mission worker ended unexpectedly; a new one is starting, retry";
      reply.retry_after_s = 1;
      break;
  }
  return reply;
}

HttpService::MissionReply HttpService::ReplyForKill(KillReason kill_reason) {
  if (kill_reason == KillReason::kAbandoned) {
    metrics_.ObserveWorkerLoss("abandoned");
    metrics_.ObserveAbandonedMission();
    return AbandonedReply();
  }
  metrics_.ObserveWorkerLoss(kill_reason == KillReason::kDeadline ? "deadline"
                             : kill_reason == KillReason::kMemory ? "memory"
                                                                  : "shutdown");
  MissionReply reply;
  if (kill_reason == KillReason::kMemory) {
    reply.status = 503;
    reply.kind = kMemoryLimitProblem;
    reply.detail = "the mission needed more than " + std::to_string(config_.max_worker_memory_mib) +
                   " MiB (ecaso serve --max-worker-memory) and was stopped; ask for fewer UAVs in conflict or "
                   "the qp method";
  } else if (kill_reason == KillReason::kDeadline) {
    reply.status = 504;
    char detail[256];
    std::snprintf(detail, sizeof detail,
                  "the mission was still inside a planning step %g s after its %g s deadline (ecaso serve "
                  "--timeout) and was stopped; ask for smaller budgets or fewer UAVs",
                  config_.kill_grace_s, config_.mission_timeout_s);
    reply.detail = detail;
  } else {
    reply.status = 503;
    reply.kind = kShuttingDownProblem;
    reply.detail = "the service is shutting down and the mission did not reach a step boundary within the drain";
  }
  return reply;
}

void HttpService::RecycleOrReplaceWorker(int slot) {
  auto& process = *workers_[static_cast<std::size_t>(slot)];
  if (process.running() && config_.recycle_after > 0 && process.missions_answered() >= config_.recycle_after) {
    process.Retire();
    metrics_.ObserveWorkerLoss("recycled");
  }
  if (!process.running() && !stop_requested_) StartWorker(slot);
  std::lock_guard lock(worker_pids_mutex_);
  worker_pids_[static_cast<std::size_t>(slot)] = process.running() ? process.pid() : -1;
}

}  // namespace ecaso::http
