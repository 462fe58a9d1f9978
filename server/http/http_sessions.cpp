#include "http_sessions.h"

#include "http_problem.h"
#include "content_negotiation.h"
#include "json_body.h"
#include "json_bounded.h"
#include "session_worker.h"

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
// The create call also waits for the worker's exec and library loading, which no
// step_time_limit accounts for (seconds under a sanitizer build).
constexpr double kWorkerStartSeconds = 10.0;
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
  Header(out, "ecaso_sessions_ended_total", "counter",
         "Live control sessions ended, by reason (lost: its worker was killed at a limit or died).");
  const char* const reasons[] = {"deleted", "expired", "lost"};
  for (int i = 0; i < 3; ++i) out << "ecaso_sessions_ended_total{reason=\"" << reasons[i] << "\"} " << ended_[i] << '\n';
  Header(out, "ecaso_sessions_restored_total", "counter",
         "Sessions rebuilt from the session store by replaying their log (after a restart).");
  out << "ecaso_sessions_restored_total " << restored_ << '\n';
  Header(out, "ecaso_sessions_rejected_total", "counter", "Session creations refused with 429 at the session limit.");
  out << "ecaso_sessions_rejected_total " << rejected_ << '\n';
  Header(out, "ecaso_session_steps_total", "counter", "Session step requests, by outcome.");
  for (const live::StepOutcome outcome : live::kStepOutcomes)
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

HttpSessions::HttpSessions(SessionLimits limits) : limits_(std::move(limits)) {
  if (limits_.store_path.empty()) return;
  store_ = SessionStore::Open(limits_.store_path, limits_.store_full_sync, store_error_);
  if (!store_) return;
  std::string error;
  const std::vector<StoredSessionHead> stored = store_->Sessions(error);
  if (!error.empty()) {
    store_error_ = "cannot read the session store " + limits_.store_path + ": " + error;
    store_.reset();
    return;
  }
  // Each stored session waits, without a worker, for its next request; its idle time goes on
  // from its last stored use, so one idle past the TTL is removed now.
  const Clock::time_point now = Clock::now();
  const double now_unix =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::lock_guard sessions_lock(mutex_);
  for (const StoredSessionHead& head : stored) {
    auto entry = std::make_shared<Entry>();
    entry->id = head.id;
    entry->dormant = true;
    const double idle_s = std::clamp(now_unix - head.last_used_unix, 0.0, limits_.idle_ttl_s);
    entry->last_used = now - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(idle_s));
    sessions_.emplace(head.id, std::move(entry));
  }
  PurgeExpired();
  if (sessions_.empty()) return;
  std::fprintf(stderr, "ecaso serve: %zu sessions in the session store %s are carried on\n", sessions_.size(),
               limits_.store_path.c_str());
  std::vector<std::pair<Clock::time_point, std::string>> order;
  for (const auto& [id, entry] : sessions_) order.emplace_back(entry->last_used, id);
  std::sort(order.rbegin(), order.rend());
  restorer_ = std::thread([this, order] {
    for (const auto& [unused, id] : order) {
      if (stopping_) return;
      std::shared_ptr<Entry> entry;
      {
        std::lock_guard find_lock(mutex_);
        if (const auto it = sessions_.find(id); it != sessions_.end()) entry = it->second;
      }
      if (!entry) continue;
      std::lock_guard session_lock(entry->mutex);
      httplib::Response unused_response;
      if (entry->dormant) Restore(*entry, unused_response);
    }
    std::unique_lock wait(restorer_mutex_);
    restorer_stop_.wait(wait, [this] { return stopping_.load(); });
  });
}

HttpSessions::~HttpSessions() {
  {
    std::lock_guard lock(restorer_mutex_);
    stopping_ = true;
  }
  restorer_stop_.notify_all();
  if (restorer_.joinable()) restorer_.join();
}

void HttpSessions::RemoveStored(const std::string& id) {
  std::string error;
  if (store_ && !store_->Remove(id, error))
    std::fprintf(stderr, "ecaso serve: could not remove session %s from the session store: %s\n", id.c_str(),
                 error.c_str());
}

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
      RemoveStored(it->first);
      it = sessions_.erase(it);
      metrics_.Ended(SessionEnd::kExpired);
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
                   " s without a request, " +
                   (store_ ? std::string("or its worker was lost")
                           : std::string("its worker was lost, or the service restarted (it keeps sessions in memory only)")) +
                   "; create a new one with POST /v1/sessions",
               {{"id", "session \"" + printable + "\" does not exist"}});
  return nullptr;
}

std::string HttpSessions::StateWithTtl(const std::string& state) const {
  json::JsonParse parsed = json::ParseJsonBounded(state);
  json::Document document = parsed.document ? json::Document(std::move(*parsed.document)) : json::Document::object();
  document["idle_ttl_s"] = limits_.idle_ttl_s;
  return json::Dump(document);
}

void HttpSessions::Forget(Entry& entry, SessionEnd why) {
  std::lock_guard lock(mutex_);
  if (const auto it = sessions_.find(entry.id); it != sessions_.end() && it->second.get() == &entry) {
    sessions_.erase(it);
    RemoveStored(entry.id);
    metrics_.Ended(why);
  }
}

bool HttpSessions::Restore(Entry& entry, httplib::Response& response) {
  const Clock::time_point started = Clock::now();
  std::string error;
  std::optional<StoredSession> stored = store_ ? store_->Load(entry.id, error) : std::nullopt;
  std::optional<live::SessionSpec> spec;
  if (stored) {
    const json::JsonParse create = json::ParseJsonBounded(stored->create_body);
    if (create.document) spec = live::ParseSessionSpec(*create.document, stored->max_uavs).spec;
    if (!spec) error = "its stored create document is no longer a valid session";
  }
  if (!spec) {
    std::fprintf(stderr, "ecaso serve: session %s cannot be rebuilt from the session store: %s\n", entry.id.c_str(),
                 error.c_str());
    Forget(entry, SessionEnd::kLost);
    WriteProblem(response, kWorkerLostProblem, 503,
                 "the session could not be rebuilt from the session store, and it ended; create a new session");
    return false;
  }
  entry.max_uavs = stored->max_uavs;
  entry.call_limit_s = spec->settings.StepTimeLimit() + limits_.kill_grace_s;
  if (!entry.process.Spawn(limits_.worker_executable, error)) {
    std::fprintf(stderr, "ecaso serve: no worker to rebuild session %s: %s\n", entry.id.c_str(), error.c_str());
    response.set_header("Retry-After", "5");
    WriteProblem(response, kWorkerLostProblem, 503,
                 "no session worker could be started to carry the session on; retry later (nothing was applied)");
    return false;
  }
  entry.dormant = false;
  if (!Call(entry, worker::session_call::kCreate, stored->create_body, response, entry.id).ok) return false;
  for (const StoredEvent& event : stored->events) {
    if (stopping_) {
      entry.process.Kill();
      entry.dormant = true;
      WriteProblem(response, kShuttingDownProblem, 503, "the service is shutting down");
      return false;
    }
    const bool step = event.kind == StoredEventKind::kStep;
    const Reply reply = Call(entry, step ? worker::session_call::kStep : worker::session_call::kPatch, event.body,
                             response, {}, event.record.value_or(std::string()));
    if (!reply.ok) return false;
    const bool applied = step ? reply.outcome.session_outcome == live::AsString(live::StepOutcome::kAnswered)
                              : reply.outcome.session_errors.empty();
    if (!applied) {
      std::fprintf(stderr, "ecaso serve: session %s: a stored %s was not accepted on replay\n", entry.id.c_str(),
                   step ? "step" : "patch");
      entry.process.Kill();
      Forget(entry, SessionEnd::kLost);
      WriteProblem(response, kWorkerLostProblem, 503,
                   "the session could not be rebuilt from the session store, and it ended; create a new session");
      return false;
    }
  }
  metrics_.Restored();
  std::fprintf(stderr, "ecaso serve: session %s rebuilt from the session store (%zu calls replayed in %.3f s)\n",
               entry.id.c_str(), stored->events.size(),
               std::chrono::duration<double>(Clock::now() - started).count());
  return true;
}

bool HttpSessions::Commit(Entry& entry, StoredEventKind kind, const std::string& body, const std::string& record,
                          httplib::Response& response) {
  if (!store_) return true;
  std::string error;
  const bool ok = kind == StoredEventKind::kStep ? store_->AppendStep(entry.id, body, record, error)
                                                 : store_->AppendPatch(entry.id, body, error);
  if (ok) return true;
  std::fprintf(stderr, "ecaso serve: session %s: the session store did not commit: %s\n", entry.id.c_str(),
               error.c_str());
  // The worker is ahead of the store: drop it, so that the session resumes from what was stored.
  entry.process.Kill();
  entry.dormant = true;
  response.set_header("Retry-After", "1");
  WriteProblem(response, kSessionStoreProblem, 503,
               "the session store could not record this call, so it was not applied; resend it");
  return false;
}

HttpSessions::Reply HttpSessions::Call(Entry& entry, const char* call, const std::string& body,
                                       httplib::Response& response, const std::string& create_id,
                                       const std::string& record) {
  Reply reply;
  if (entry.dormant && !Restore(entry, response)) return reply;
  if (!entry.process.running()) {
    Forget(entry, SessionEnd::kLost);
    WriteProblem(response, kWorkerLostProblem, 503,
                 "the session's worker process is gone and the session with it; create a new session");
    return reply;
  }
  worker::MissionJob job;
  job.session_call = call;
  job.scenario_text = body;
  job.session_id = create_id;
  job.session_max_uavs = entry.max_uavs;
  job.session_record = record;
  enum class Kill { kNone, kDeadline, kMemory } kill = Kill::kNone;
  const double limit_s = entry.call_limit_s + (create_id.empty() ? 0.0 : kWorkerStartSeconds);
  const auto kill_at =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limit_s));
  const worker::Exchange exchange = entry.process.Run(job, [&] {
    if (Clock::now() >= kill_at) kill = Kill::kDeadline;
    else if (limits_.max_worker_memory_bytes > 0 && entry.process.ResidentBytes() > limits_.max_worker_memory_bytes)
      kill = Kill::kMemory;
    return kill == Kill::kNone ? worker::WaitVerdict::kKeepWaiting : worker::WaitVerdict::kKill;
  });
  if (exchange.status == worker::ExchangeStatus::kAnswered && exchange.outcome.ok) {
    reply.ok = true;
    reply.outcome = exchange.outcome;
    return reply;
  }
  entry.process.Kill();
  Forget(entry, SessionEnd::kLost);
  char detail[512];
  if (kill == Kill::kDeadline) {
    std::snprintf(detail, sizeof detail,
                  "the session's %s call was still running %g s after it began (its step_time_limit plus "
                  "ecaso serve --kill-grace) and was stopped; it was not applied, and the session ended with "
                  "its worker. Create a new session with a smaller step_time_limit, fewer UAVs or the qp method",
                  call, limit_s);
    WriteProblem(response, kSessionDeadlineProblem, 504, detail);
  } else if (kill == Kill::kMemory) {
    std::snprintf(detail, sizeof detail,
                  "the session's %s call needed more than %.0f MiB (ecaso serve --max-worker-memory) and was "
                  "stopped; it was not applied, and the session ended with its worker. Create a new session "
                  "with fewer UAVs in conflict or the qp method",
                  call, static_cast<double>(limits_.max_worker_memory_bytes) / (1024.0 * 1024.0));
    WriteProblem(response, kMemoryLimitProblem, 503, detail);
  } else {
    std::fprintf(stderr, "ecaso serve: the worker of session %s failed its %s call: %s\n", entry.id.c_str(), call,
                 exchange.status == worker::ExchangeStatus::kAnswered ? exchange.outcome.error.c_str()
                                                                      : exchange.why.c_str());
    WriteProblem(response, kWorkerLostProblem, 503,
                 "the session's worker process ended unexpectedly and the session with it; create a new session");
  }
  return reply;
}

void HttpSessions::Create(const httplib::Request& request, httplib::Response& response) {
  const std::optional<nlohmann::json> body = ReadBody(request, response);
  if (!body) return;
  ValidationLimits validation;
  validation.max_uavs = limits_.max_uavs;
  validation.max_obstacles = limits_.max_obstacles;
  validation.max_obstacle_vertices = limits_.max_obstacle_vertices;
  live::SessionSpecParse parsed = live::ParseSessionSpec(*body, validation);
  if (parsed.spec) {
    const ControllerSettings& settings = parsed.spec->settings;
    parsed.errors = MissionBudgetErrors(settings.planner, settings.tau, limits_.budget_caps);
  }
  if (!parsed.errors.empty()) {
    WriteProblem(response, 422, "the session is invalid; every problem is listed in errors", parsed.errors);
    return;
  }
  auto entry = std::make_shared<Entry>();
  entry->max_uavs = limits_.max_uavs;
  entry->call_limit_s = parsed.spec->settings.StepTimeLimit() + limits_.kill_grace_s;
  // Held until the worker holds the session: other requests for this id wait for it.
  std::unique_lock session_lock(entry->mutex);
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
    do entry->id = NewId();
    while (sessions_.count(entry->id));
    entry->last_used = Clock::now();
    sessions_.emplace(entry->id, entry);
  }
  std::string error;
  if (!entry->process.Spawn(limits_.worker_executable, error)) {
    std::fprintf(stderr, "ecaso serve: no worker for a new session: %s\n", error.c_str());
    Forget(*entry, SessionEnd::kLost);
    response.set_header("Retry-After", "5");
    WriteProblem(response, kWorkerLostProblem, 503, "no session worker could be started; retry later");
    return;
  }
  const Reply reply = Call(*entry, worker::session_call::kCreate, request.body, response, entry->id);
  if (!reply.ok) return;
  if (store_ && !store_->Create(entry->id, request.body, entry->max_uavs, error)) {
    std::fprintf(stderr, "ecaso serve: the session store did not record a new session: %s\n", error.c_str());
    entry->process.Kill();
    Forget(*entry, SessionEnd::kLost);
    response.set_header("Retry-After", "1");
    WriteProblem(response, kSessionStoreProblem, 503, "the session store could not record the new session; retry");
    return;
  }
  metrics_.Created();
  response.status = 201;
  response.set_header("Location", "/v1/sessions/" + entry->id);
  response.set_content(StateWithTtl(reply.outcome.body), kJsonContentType);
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
  Reply reply;
  {
    std::lock_guard session_lock(entry->mutex);
    reply = Call(*entry, worker::session_call::kStep, request.body, response);
    if (!reply.ok) return;
    if (reply.outcome.session_outcome == live::AsString(live::StepOutcome::kAnswered) &&
        !Commit(*entry, StoredEventKind::kStep, request.body, reply.outcome.session_record, response))
      return;
    // A resend gets the answer the client was sent: the worker regenerates it from the step's
    // record, but a session stored without records (schema 1) kept the answer itself.
    if (std::string error; store_ && reply.outcome.session_outcome == live::AsString(live::StepOutcome::kReplayed))
      if (std::optional<std::string> stored = store_->LastAnswer(entry->id, error)) reply.outcome.body = std::move(*stored);
  }
  Touch(*entry);
  const worker::MissionOutcome& answer = reply.outcome;
  for (const live::StepOutcome outcome : live::kStepOutcomes) {
    if (answer.session_outcome != live::AsString(outcome)) continue;
    metrics_.Step(outcome);
    switch (outcome) {
      case live::StepOutcome::kAnswered:
      case live::StepOutcome::kReplayed:
        response.set_content(answer.body, kJsonContentType);
        return;
      case live::StepOutcome::kOutOfOrder:
        WriteProblem(response, 409,
                     "the step is out of order: the session expects step " + std::to_string(answer.session_next_step),
                     answer.session_errors);
        return;
      case live::StepOutcome::kInvalid:
        WriteProblem(response, 422, "the step is invalid; every problem is listed in errors", answer.session_errors);
        return;
      case live::StepOutcome::kAlreadyAnswered:
        WriteProblem(response, kStepAlreadyAnsweredProblem, 409,
                     "step " + std::to_string(answer.session_next_step - 1) +
                         " was already answered, and this body differs from the one it answered: resend that body "
                         "to get the same answer again, or send step " +
                         std::to_string(answer.session_next_step) + " next",
                     answer.session_errors);
        return;
    }
  }
  WriteProblem(response, 500, "the session's worker gave an unknown step outcome");
}

void HttpSessions::Get(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  std::lock_guard session_lock(entry->mutex);
  const Reply reply = Call(*entry, worker::session_call::kState, "{}", response);
  if (reply.ok) response.set_content(StateWithTtl(reply.outcome.body), kJsonContentType);
}

void HttpSessions::Patch(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  const std::optional<nlohmann::json> body = ReadBody(request, response);
  if (!body) return;
  std::lock_guard session_lock(entry->mutex);
  const Reply reply = Call(*entry, worker::session_call::kPatch, request.body, response);
  if (!reply.ok) return;
  if (!reply.outcome.session_errors.empty()) {
    WriteProblem(response, 422, "the patch is invalid and nothing was changed; every problem is listed in errors",
                 reply.outcome.session_errors);
    return;
  }
  if (!Commit(*entry, StoredEventKind::kPatch, request.body, {}, response)) return;
  response.set_content(StateWithTtl(reply.outcome.body), kJsonContentType);
}

void HttpSessions::Delete(const httplib::Request& request, httplib::Response& response) {
  const std::shared_ptr<Entry> entry = Find(request.matches[1], response);
  if (!entry) return;
  {
    std::lock_guard lock(mutex_);
    // A concurrent DELETE of the same session may have won; it counts once.
    if (sessions_.erase(entry->id) == 0) {
      WriteProblem(response, 404, "the session was deleted by a concurrent request", {{"id", "session was deleted"}});
      return;
    }
    RemoveStored(entry->id);
  }
  metrics_.Ended(SessionEnd::kDeleted);
  response.status = 204;
}

}  // namespace ecaso::http
