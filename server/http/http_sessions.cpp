#include "http_sessions.h"

#include "http_problem.h"
#include "content_negotiation.h"
#include "json_body.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <regex>
#include <sstream>

namespace ecaso::http {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kJsonContentType = "application/json";
constexpr const char* kSessionPath = R"(/v1/sessions/([^/]+))";
constexpr const char* kStepsPath = R"(/v1/sessions/([^/]+)/steps)";

void Header(std::ostringstream& out, const char* name, const char* type, const char* help) {
  out << "# HELP " << name << ' ' << help << '\n' << "# TYPE " << name << ' ' << type << '\n';
}

// Ids are client text in a path: keep them printable and short in messages.
std::string PrintableId(const std::string& id) {
  std::string out;
  for (const unsigned char c : id.substr(0, 80)) out += (c < 0x20 || c >= 0x7f || c == '"') ? '?' : static_cast<char>(c);
  return out;
}

bool RequireJson(const httplib::Request& request, httplib::Response& response) {
  if (IsJsonMediaType(request.get_header_value("Content-Type"))) return true;
  WriteProblem(response, 415, "the body must be application/json",
               {{"Content-Type", "Content-Type must be application/json (got \"" +
                                     request.get_header_value("Content-Type") + "\")"}});
  return false;
}

std::optional<nlohmann::json> ReadBody(const httplib::Request& request, httplib::Response& response) {
  if (!RequireJson(request, response)) return std::nullopt;
  JsonBody body = ParseJsonBody(request.body);
  if (!body.document) {
    WriteProblem(response, body.status, body.status == 400 ? "the body is not valid JSON" : "the body has invalid values",
                 body.errors);
    return std::nullopt;
  }
  return std::move(body.document);
}

// Keeps the count of steps in flight for as long as one step runs.
class StepSlot {
 public:
  StepSlot(std::atomic<int>& in_flight, int limit) : in_flight_(in_flight) {
    acquired_ = in_flight_.fetch_add(1) < limit;
  }
  ~StepSlot() { in_flight_.fetch_sub(1); }
  bool acquired() const { return acquired_; }

 private:
  std::atomic<int>& in_flight_;
  bool acquired_ = false;
};

}  // namespace

std::string SessionMetrics::Exposition(int active) const {
  std::ostringstream out;
  Header(out, "ecaso_sessions_active", "gauge", "Live control sessions open now.");
  out << "ecaso_sessions_active " << active << '\n';
  Header(out, "ecaso_sessions_created_total", "counter", "Live control sessions created.");
  out << "ecaso_sessions_created_total " << created_ << '\n';
  Header(out, "ecaso_sessions_ended_total", "counter", "Live control sessions ended, by reason.");
  out << "ecaso_sessions_ended_total{reason=\"deleted\"} " << deleted_ << '\n';
  out << "ecaso_sessions_ended_total{reason=\"expired\"} " << expired_ << '\n';
  Header(out, "ecaso_sessions_rejected_total", "counter", "Session creations refused with 429 at the session limit.");
  out << "ecaso_sessions_rejected_total " << rejected_ << '\n';
  Header(out, "ecaso_session_steps_total", "counter", "Session step requests, by outcome.");
  for (const live::StepOutcome outcome : {live::StepOutcome::kAnswered, live::StepOutcome::kReplayed,
                                          live::StepOutcome::kOutOfOrder, live::StepOutcome::kInvalid})
    out << "ecaso_session_steps_total{outcome=\"" << live::AsString(outcome) << "\"} "
        << steps_[static_cast<int>(outcome)] << '\n';
  out << "ecaso_session_steps_total{outcome=\"busy\"} " << steps_busy_ << '\n';
  return out.str();
}

const char* SessionRouteLabel(const std::string& path) {
  static const std::regex session(kSessionPath), steps(kStepsPath);
  if (path == "/v1/sessions") return "/v1/sessions";
  if (std::regex_match(path, steps)) return "/v1/sessions/{id}/steps";
  if (std::regex_match(path, session)) return "/v1/sessions/{id}";
  return nullptr;
}

HttpSessions::HttpSessions(SessionLimits limits) : limits_(limits) {}

void HttpSessions::Install(httplib::Server& server) {
  using Request = httplib::Request;
  using Response = httplib::Response;
  server.Post("/v1/sessions", [this](const Request& q, Response& r) { Create(q, r); });
  server.Post(kStepsPath, [this](const Request& q, Response& r) { Step(q, r); });
  server.Get(kSessionPath, [this](const Request& q, Response& r) { Get(q, r); });
  server.Patch(kSessionPath, [this](const Request& q, Response& r) { Patch(q, r); });
  server.Delete(kSessionPath, [this](const Request& q, Response& r) { Delete(q, r); });

  const auto not_allowed = [](std::string allow) {
    return [allow](const Request& request, Response& response) {
      response.set_header("Allow", allow);
      WriteProblem(response, 405, request.method + " is not allowed on " + request.path + "; allowed: " + allow,
                   {{"method", "method " + request.method + " is not one of: " + allow}});
    };
  };
  for (const char* path : {"/v1/sessions", kStepsPath}) {
    server.Get(path, not_allowed("POST"));
    server.Put(path, not_allowed("POST"));
    server.Patch(path, not_allowed("POST"));
    server.Delete(path, not_allowed("POST"));
    server.Options(path, not_allowed("POST"));
  }
  server.Post(kSessionPath, not_allowed("GET, PATCH, DELETE"));
  server.Put(kSessionPath, not_allowed("GET, PATCH, DELETE"));
  server.Options(kSessionPath, not_allowed("GET, PATCH, DELETE"));
}

std::string HttpSessions::MetricsExposition() {
  int active = 0;
  {
    std::lock_guard lock(mutex_);
    PurgeExpired();
    active = static_cast<int>(sessions_.size());
  }
  return metrics_.Exposition(active);
}

std::string HttpSessions::NewId() {
  static thread_local std::random_device device;
  std::string id;
  for (int i = 0; i < 4; ++i) {
    char chunk[9];
    std::snprintf(chunk, sizeof chunk, "%08x", static_cast<unsigned>(device()));
    id += chunk;
  }
  return id;
}

void HttpSessions::PurgeExpired() {
  const Clock::time_point now = Clock::now();
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    const double idle_s = std::chrono::duration<double>(now - it->second->last_used).count();
    // A session with a request in flight is in use, however long that request takes.
    if (idle_s >= limits_.idle_ttl_s && it->second.use_count() == 1) {
      it = sessions_.erase(it);
      metrics_.Ended(true);
    } else {
      ++it;
    }
  }
}

void HttpSessions::Touch(Entry& entry) {
  std::lock_guard lock(mutex_);
  entry.last_used = Clock::now();
}

std::shared_ptr<HttpSessions::Entry> HttpSessions::Find(const std::string& id, httplib::Response& response) {
  {
    std::lock_guard lock(mutex_);
    PurgeExpired();
    if (const auto it = sessions_.find(id); it != sessions_.end()) {
      it->second->last_used = Clock::now();
      return it->second;
    }
  }
  char ttl[32];
  std::snprintf(ttl, sizeof ttl, "%g", limits_.idle_ttl_s);
  const std::string printable = PrintableId(id);
  WriteProblem(response, 404,
               "no session \"" + printable + "\": it was deleted, it expired after " + ttl +
                   " s without a request, or the service restarted (sessions are kept in memory only); "
                   "create a new one with POST /v1/sessions",
               {{"id", "session \"" + printable + "\" does not exist"}});
  return nullptr;
}

json::Document HttpSessions::StateWithTtl(const live::Session& session) const {
  json::Document state = session.State();
  state["idle_ttl_s"] = limits_.idle_ttl_s;
  return state;
}

void HttpSessions::Create(const httplib::Request& request, httplib::Response& response) {
  const std::optional<nlohmann::json> body = ReadBody(request, response);
  if (!body) return;
  live::SessionSpecParse parsed = live::ParseSessionSpec(*body, limits_.max_uavs);
  if (!parsed.spec) {
    WriteProblem(response, 422, "the session is invalid; every problem is listed in errors", parsed.errors);
    return;
  }
  auto entry = std::make_shared<Entry>();
  std::string id;
  {
    std::lock_guard lock(mutex_);
    PurgeExpired();
    if (static_cast<int>(sessions_.size()) >= limits_.max_sessions) {
      // The soonest a slot frees by itself: when the least recently used session expires.
      Clock::time_point oldest = Clock::now();
      for (const auto& [unused, e] : sessions_) oldest = std::min(oldest, e->last_used);
      const double left_s = limits_.idle_ttl_s - std::chrono::duration<double>(Clock::now() - oldest).count();
      const int retry_after = static_cast<int>(std::clamp(std::ceil(left_s), 1.0, 86400.0));
      metrics_.Rejected();
      response.set_header("Retry-After", std::to_string(retry_after));
      WriteProblem(response, 429,
                   "the service has " + std::to_string(limits_.max_sessions) +
                       " sessions open (--max-sessions); delete one or retry after " + std::to_string(retry_after) + " s",
                   {{"", "at most " + std::to_string(limits_.max_sessions) + " sessions may be open at once"}});
      return;
    }
    do id = NewId();
    while (sessions_.count(id));
    entry->session = std::make_unique<live::Session>(id, *parsed.spec, limits_.max_uavs);
    entry->last_used = Clock::now();
    sessions_.emplace(id, entry);
  }
  metrics_.Created();
  response.status = 201;
  response.set_header("Location", "/v1/sessions/" + id);
  std::lock_guard session_lock(entry->mutex);
  response.set_content(json::Dump(StateWithTtl(*entry->session)), kJsonContentType);
}

void HttpSessions::Step(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  const std::optional<nlohmann::json> body = ReadBody(request, response);
  if (!body) return;
  const StepSlot slot(steps_in_flight_, limits_.max_concurrent_steps);
  if (!slot.acquired()) {
    metrics_.StepBusy();
    response.set_header("Retry-After", "1");
    WriteProblem(response, 503,
                 std::to_string(limits_.max_concurrent_steps) +
                     " session steps are being planned already; retry this step (it was not applied) after 1 s");
    return;
  }
  live::StepAnswer answer;
  {
    std::lock_guard session_lock(entry->mutex);
    answer = entry->session->Step(*body);
  }
  Touch(*entry);
  metrics_.Step(answer.outcome);
  switch (answer.outcome) {
    case live::StepOutcome::kAnswered:
    case live::StepOutcome::kReplayed:
      response.set_content(json::Dump(answer.document), kJsonContentType);
      return;
    case live::StepOutcome::kOutOfOrder:
      WriteProblem(response, 409,
                   "the step is out of order: the session expects step " + std::to_string(answer.next_step), answer.errors);
      return;
    case live::StepOutcome::kInvalid:
      WriteProblem(response, 422, "the step is invalid; every problem is listed in errors", answer.errors);
      return;
  }
}

void HttpSessions::Get(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  std::lock_guard session_lock(entry->mutex);
  response.set_content(json::Dump(StateWithTtl(*entry->session)), kJsonContentType);
}

void HttpSessions::Patch(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  const std::optional<nlohmann::json> body = ReadBody(request, response);
  if (!body) return;
  std::lock_guard session_lock(entry->mutex);
  const live::PatchAnswer answer = entry->session->Patch(*body);
  if (!answer.errors.empty()) {
    WriteProblem(response, 422, "the patch is invalid and nothing was changed; every problem is listed in errors",
                 answer.errors);
    return;
  }
  response.set_content(json::Dump(StateWithTtl(*entry->session)), kJsonContentType);
}

void HttpSessions::Delete(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  {
    std::lock_guard lock(mutex_);
    // A concurrent DELETE of the same session may have won; it counts once.
    if (sessions_.erase(entry->session->id()) == 0) {
      WriteProblem(response, 404, "the session was deleted by a concurrent request", {{"id", "session was deleted"}});
      return;
    }
  }
  metrics_.Ended(false);
  response.status = 204;
}

}  // namespace ecaso::http
