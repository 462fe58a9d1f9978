// The HTTP session API: POST /v1/sessions, POST /v1/sessions/{id}/steps, GET, PATCH and DELETE
// /v1/sessions/{id}. Sessions live in this process's memory only: a restart loses them, and a
// client then gets 404 with a problem document naming the session.
//
// Scheduling: a step runs on the HTTP connection thread that received it, never in the mission
// queue, so it does not wait for batch missions to finish; it waits only for the engine's
// process-wide solver lock, which a batch mission holds for one step's solve at a time. Steps of
// one session are serialised by the session's own mutex; different sessions step in parallel up
// to `max_concurrent_steps`, beyond which a step gets 503 with Retry-After.
#pragma once

// Before httplib.h: it pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include "live_session.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace ecaso::http {

struct SessionLimits {
  int max_sessions = 64;          ///< open at once; past it POST /v1/sessions gets 429 with Retry-After
  double idle_ttl_s = 300.0;      ///< a session unused this long is deleted
  int max_uavs = 256;             ///< per session, counting joins
  int max_concurrent_steps = 6;   ///< steps in flight at once over all sessions; past it 503
};

/// Thread-safe counters, exposed with the service's other metrics.
class SessionMetrics {
 public:
  void Created() { ++created_; }
  void Ended(bool expired) { ++(expired ? expired_ : deleted_); }
  void Rejected() { ++rejected_; }
  void Step(live::StepOutcome outcome) { ++steps_[static_cast<int>(outcome)]; }
  void StepBusy() { ++steps_busy_; }
  std::string Exposition(int active) const;

 private:
  std::atomic<std::uint64_t> created_{0}, deleted_{0}, expired_{0}, rejected_{0}, steps_busy_{0};
  std::atomic<std::uint64_t> steps_[4] = {};
};

class HttpSessions {
 public:
  explicit HttpSessions(SessionLimits limits);

  /// Registers the session routes (and their 405s) on `server`.
  void Install(httplib::Server& server);
  /// Prometheus text of the session counters and the active-session gauge.
  std::string MetricsExposition();

 private:
  struct Entry {
    std::mutex mutex;  // one request of a session at a time
    std::unique_ptr<live::Session> session;
    std::chrono::steady_clock::time_point last_used;
  };

  void Create(const httplib::Request& request, httplib::Response& response);
  void Step(const httplib::Request& request, httplib::Response& response);
  void Get(const httplib::Request& request, httplib::Response& response);
  void Patch(const httplib::Request& request, httplib::Response& response);
  void Delete(const httplib::Request& request, httplib::Response& response);

  /// The session, touched; empty (and a 404 written) when unknown or expired.
  std::shared_ptr<Entry> Find(const std::string& id, httplib::Response& response);
  void Touch(Entry& entry);
  void PurgeExpired();  // requires mutex_
  json::Document StateWithTtl(const live::Session& session) const;
  std::string NewId();

  SessionLimits limits_;
  SessionMetrics metrics_;
  std::mutex mutex_;  // guards sessions_ and every Entry::last_used
  std::map<std::string, std::shared_ptr<Entry>> sessions_;
  std::atomic<int> steps_in_flight_{0};
};

/// The metrics label of a session path ("/v1/sessions/{id}" and so on), or nullptr for others.
const char* SessionRouteLabel(const std::string& path);

}  // namespace ecaso::http
