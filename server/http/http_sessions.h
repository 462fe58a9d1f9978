// The HTTP session API: POST /v1/sessions, POST /v1/sessions/{id}/steps, GET, PATCH and DELETE
// /v1/sessions/{id}. With a session store (session_store.h) every accepted create, step and patch
// is committed before it is answered, and a session the process does not hold in a worker (after
// a restart, or a failed write) is rebuilt by replaying its log in a fresh worker when a request
// names it. Without one, a restart loses every session, and a client then gets 404.
//
// Each session lives in its own worker process (`ecaso worker`, session_worker.h), spawned at
// create and killed at delete or expiry, so its solvers never share a process with another
// session's or a mission's. A call waits for its worker at most the session's step_time_limit
// plus --kill-grace, and the worker may hold at most --max-worker-memory: past either it is
// killed, the request is answered 504 or 503, and the session ends (its planner state went with
// the process). The service itself stays well whatever one session asks of its planner.
//
// Scheduling: a step runs on the HTTP connection thread that received it, never in the mission
// queue, so it does not wait for batch missions to finish. Steps of one session are serialised
// by the session's own mutex; different sessions step in parallel up to `max_concurrent_steps`,
// beyond which a step gets 503 with Retry-After.
#pragma once

// Before httplib.h: it pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include "live_session.h"
#include "mission_budget_caps.h"
#include "mission_worker_process.h"
#include "session_store.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace ecaso::http {

struct SessionLimits {
  int max_sessions = 64;          ///< open at once; past it POST /v1/sessions gets 429 with Retry-After
  double idle_ttl_s = 300.0;      ///< a session unused this long is deleted
  int max_uavs = 256;             ///< per session, counting joins
  int max_obstacles = 2000;       ///< per session
  int max_obstacle_vertices = 200000;  ///< per session, over every obstacle ring
  int max_concurrent_steps = 6;   ///< steps in flight at once over all sessions; past it 503
  MissionBudgetCaps budget_caps;  ///< the solver budgets a session may ask for, as for a mission
  std::string worker_executable;  ///< run as `EXECUTABLE worker` for each session
  double kill_grace_s = 2.0;      ///< a call still running this long past its step_time_limit is killed
  std::uint64_t max_worker_memory_bytes = 0;  ///< a worker over this resident size is killed; 0: no cap
  std::string store_path;         ///< the session store's file; empty: sessions live in memory only
  bool store_full_sync = false;   ///< synchronous=FULL (an fsync per commit), else NORMAL
};

/// Why a session ended, for the metrics.
enum class SessionEnd { kDeleted, kExpired, kLost };

/// Thread-safe counters, exposed with the service's other metrics.
class SessionMetrics {
 public:
  void Created() { ++created_; }
  void Ended(SessionEnd why) { ++ended_[static_cast<int>(why)]; }
  void Rejected() { ++rejected_; }
  void Restored() { ++restored_; }
  void Step(live::StepOutcome outcome) { ++steps_[static_cast<int>(outcome)]; }
  void StepBusy() { ++steps_busy_; }
  std::string Exposition(int active) const;

 private:
  std::atomic<std::uint64_t> created_{0}, rejected_{0}, steps_busy_{0}, restored_{0};
  std::atomic<std::uint64_t> ended_[3] = {};
  std::atomic<std::uint64_t> steps_[std::size(live::kStepOutcomes)] = {};
};

class HttpSessions {
 public:
  explicit HttpSessions(SessionLimits limits);
  /// Stops rebuilding stored sessions (one being replayed stays dormant) and waits for that.
  ~HttpSessions();
  /// Why the session store could not be opened (the service must not start); empty when it was,
  /// or when there is none.
  const std::string& store_error() const { return store_error_; }

  /// Registers the session routes (and their 405s) on `server`.
  void Install(httplib::Server& server);
  /// Prometheus text of the session counters and the active-session gauge.
  std::string MetricsExposition();

 private:
  struct Entry {
    std::string id;
    double call_limit_s = 0.0;  ///< step_time_limit + kill_grace_s
    int max_uavs = 0;           ///< the --max-uavs the session was created under
    /// In the store but not in a worker: the next call first rebuilds it. Guarded by `mutex`.
    bool dormant = false;
    std::mutex mutex;           // one request of a session at a time; guards process
    worker::WorkerProcess process;
    std::chrono::steady_clock::time_point last_used;  // guarded by HttpSessions::mutex_
    // Its session is being discarded, so there is nothing for the worker to finish.
    ~Entry() { process.Kill(); }
  };
  /// A call's worker answer, or the problem that ended the session.
  struct Reply {
    bool ok = false;
    worker::MissionOutcome outcome;  ///< when ok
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
  /// Sends one call to the session's worker (the caller holds entry.mutex). When the worker does
  /// not answer within the call limit and memory cap, it is killed, the session is ended, and the
  /// problem is written to `response`.
  /// `record`: a replayed step's stored record.
  Reply Call(Entry& entry, const char* call, const std::string& body, httplib::Response& response,
             const std::string& create_id = {}, const std::string& record = {});
  void Forget(Entry& entry, SessionEnd why);
  /// Rebuilds a dormant session in a fresh worker from its stored log (the caller holds
  /// entry.mutex); false with the problem written when it cannot.
  bool Restore(Entry& entry, httplib::Response& response);
  /// Commits an accepted call before it is answered. When the write fails, the worker is stopped
  /// (the session is rebuilt from the store at its next request, without this call) and 503 is
  /// written.
  /// A step is stored with its record (the worker's), not its answer.
  bool Commit(Entry& entry, StoredEventKind kind, const std::string& body, const std::string& record,
              httplib::Response& response);
  void RemoveStored(const std::string& id);
  std::string StateWithTtl(const std::string& state) const;
  std::string NewId();

  SessionLimits limits_;
  SessionMetrics metrics_;
  std::unique_ptr<SessionStore> store_;  // null: no store
  std::string store_error_;
  std::mutex mutex_;  // guards sessions_ and every Entry::last_used
  std::map<std::string, std::shared_ptr<Entry>> sessions_;
  std::atomic<int> steps_in_flight_{0};
  /// Rebuilds the stored sessions one by one after a start, most recently used first, so that
  /// their replay overlaps the clients' outage; a request for one not rebuilt yet does it itself.
  /// It then lives on until the destructor: a worker dies with the thread that spawned it
  /// (PR_SET_PDEATHSIG).
  std::thread restorer_;
  std::atomic<bool> stopping_{false};
  std::mutex restorer_mutex_;
  std::condition_variable restorer_stop_;
};

/// The metrics label of a session path ("/v1/sessions/{id}" and so on), or nullptr for others.
const char* SessionRouteLabel(const std::string& path);

}  // namespace ecaso::http
