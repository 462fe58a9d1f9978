// `ecaso serve`: the HTTP planning service on cpp-httplib.
//
// Lifecycle, as in cpp-httplib's docker/main.cc: a Config, then Bind (port 0 picks a free one),
// then Run on the calling thread until Stop. Stop is called from an ordinary thread (the serve
// command's sigwait thread), never from a signal handler: it stops accepting and lets every
// request in flight finish. Running missions get `shutdown_grace_s`, then are asked to stop at
// their next step (answered 200 with status "timeout"); a worker still inside a step
// `kill_grace_s` after that is killed and its request answered 503 (shutting-down).
//
// Concurrency: httplib serves requests on `threads` cheap threads through a GuardedServer
// (idle connections wait without a thread, deadlines per request, a connection limit that sheds
// idle connections first: http_guarded_server.h). Missions never run on them:
// each one goes through a bounded FIFO queue (`queue_capacity`) to one of `mission_workers`
// worker processes (`ecaso worker`, mission_worker_process.h), so missions fly in parallel
// although Ipopt 3.11 with MUMPS cannot solve twice at once in one process, a mission that
// overruns its deadline inside a step can be killed, and a worker that crashes takes only its
// own request down (answered 503; the slot starts a new worker). Health, metrics and the spec
// never wait behind missions.
#pragma once

// Before httplib.h: it pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include "ecaso/scenario.h"
#include "http_in_process.h"
#include "http_mission_queue.h"
#include "http_problem.h"
#include "http_sessions.h"
#include "mission_worker_process.h"
#include "prometheus_metrics.h"
#include "result_size.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ecaso::http {

/// Mission worker processes by default: the machine's cores, at most 16.
int DefaultMissionWorkers();

/// Every option of `ecaso serve`, with its documented default. The flags and ranges are in one
/// table, serve_options.cpp.
struct ServeConfig {
  std::string host = "127.0.0.1";
  int port = 8080;                          ///< 0 binds any free port
  int threads = 256;                        ///< HTTP request threads (idle connections hold none)
  int max_connections = 1024;               ///< open connections; at it the oldest idle one is shed, else 503
  int mission_workers = DefaultMissionWorkers();  ///< worker processes, i.e. missions flown at once
  int queue_capacity = 16;                  ///< missions admitted at once (flying or waiting); more get 503
  int recycle_after = 500;                  ///< missions per worker process before it is replaced; 0 never
  int max_uavs = 256;                       ///< per scenario
  int max_steps = 20000;                    ///< upper bound on a scenario's max_steps
  int max_obstacles = 2000;                 ///< per scenario or session
  int max_obstacle_vertices = 200000;       ///< per scenario or session, over every obstacle ring
  double max_step_time_limit_s = 30.0;      ///< upper bound on planner.step_time_limit (explicit or 10 tau)
  int max_node_limit = 1000;                ///< upper bound on planner.node_limit
  int max_tree_iteration_limit = 10000;     ///< upper bound on planner.tree_iteration_limit
  int max_ipopt_iterations = 3000;          ///< upper bound on planner.max_iterations
  std::size_t max_body_bytes = 1u << 20;    ///< request body limit, any transfer encoding; larger gets 413
  /// Worst-case result size a mission may have (steps x UAVs x output options, json::EstimateResultSize);
  /// larger scenarios get 422 before they fly.
  std::uint64_t max_response_bytes = json::kDefaultMaxResponseBytes;
  /// Mission results held in memory for clients still reading them, MiB; at or past it new
  /// missions get 503 with Retry-After (a held result is freed within write_timeout_s).
  std::uint64_t max_held_responses_mib = 256;
  double mission_timeout_s = 30.0;          ///< wall time per mission once it starts flying
  double kill_grace_s = 2.0;                ///< a worker still in a step this long past a deadline is killed
  int max_worker_memory_mib = 2048;         ///< a mission or session worker over this resident size is killed
  double shutdown_grace_s = 3.0;            ///< after SIGTERM, time missions get before they are asked to stop
  int keep_alive_timeout_s = 2;             ///< longest wait for a connection's next (or first) request
  double request_timeout_s = 10.0;          ///< a request's headers and body must arrive within this
  double write_timeout_s = 10.0;            ///< a response must be written within this
  bool access_log = true;                   ///< one line per request on stderr
  int max_sessions = 64;                    ///< live control sessions open at once, a worker process each; more get 429
  double session_ttl_s = 300.0;             ///< a session without a request this long is deleted
  /// The crash-safe session store's file (session_store.h); empty or "none": sessions live in
  /// memory only. Empty here, so that embedders and tests opt in; `ecaso serve` defaults to
  /// kDefaultSessionStore in its working directory.
  std::string session_store;
  std::string session_store_sync = "normal";  ///< "normal": durable against a kill of the service; "full": an fsync per commit too
  /// The binary run as `EXECUTABLE worker` for each worker process. `ecaso serve` sets
  /// "/proc/self/exe" (itself); an embedding program (a test) names the ecaso binary.
  std::string worker_executable;
};

/// Every problem with a config, each naming its option ("--port must be in [0, 65535] (got -1)").
std::vector<std::string> ValidateServeConfig(const ServeConfig& config);

class HttpService {
 public:
  explicit HttpService(ServeConfig config);
  ~HttpService();
  HttpService(const HttpService&) = delete;
  HttpService& operator=(const HttpService&) = delete;

  /// Binds host:port and returns the bound port (the chosen one for port 0), or -1 with
  /// bind_error() saying why ("cannot listen on 127.0.0.1:8080: Address already in use").
  int Bind();
  const std::string& bind_error() const { return bind_error_; }
  /// Why the service cannot start before it binds (the session store would not open); empty when it can.
  const std::string& startup_error() const { return sessions_->store_error(); }
  /// Serves until Stop(); returns false when it could not listen. Call after a successful Bind.
  bool Run();
  /// Stops accepting, waits for requests in flight, then returns once Run() has returned or
  /// Run() was never entered. Idempotent; safe from any thread except a signal handler.
  void Stop();

  /// Parses and routes one raw HTTP request in-process, without a socket (fuzzing, tests); the
  /// response bytes. Safe while the service is not running or alongside it.
  std::string ProcessRawRequest(std::string_view raw) { return server_.ProcessRaw(raw); }

  const ServeConfig& config() const { return config_; }
  int port() const { return port_; }
  /// Process ids of the running mission workers, by slot (-1 for none); for tests and the soak.
  std::vector<int> WorkerPids() const;

 private:
  void InstallRoutes();
  void HandleMission(const httplib::Request& request, httplib::Response& response);
  void HandleSafetyDistance(const httplib::Request& request, httplib::Response& response);
  /// What a mission slot hands back to the connection thread: the result, or a problem.
  struct MissionReply {
    int status = 200;
    std::string body;  ///< when 200
    std::shared_ptr<void> held;  ///< when 200: counts body against --max-held-responses while alive
    std::string content_type;
    std::optional<ProblemKind> kind;  ///< when not 200; by default the status code's kind
    std::string detail;
    int retry_after_s = 0;  ///< > 0 adds Retry-After
  };
  /// `client_socket` is the requesting connection's (or -1): a mission whose client hangs up,
  /// queued or in flight, is dropped so that it does not hold a worker nobody waits for.
  MissionReply FlyOnWorker(int slot, const worker::MissionJob& job, int client_socket);
  /// Why the watch of a flying mission killed its worker.
  enum class KillReason { kNone, kDeadline, kShutdown, kAbandoned, kMemory };
  // The steps of FlyOnWorker, in order.
  /// The problem for a mission that must not start (client gone, shutting down, results unread).
  std::optional<MissionReply> RefusalBeforeFlight(int client_socket);
  /// Starts the slot's worker if it has none or it died idle; the problem when none would start.
  std::optional<MissionReply> EnsureWorker(int slot);
  /// Sends the job and waits for its answer, killing the worker past the deadline, over the
  /// memory cap, once the client hangs up or the drain is over; kill_reason says which.
  worker::Exchange RunWatched(worker::WorkerProcess& process, const worker::MissionJob& job, int client_socket,
                              KillReason& kill_reason);
  /// The exchange as a reply: the result, or the problem its failure maps to.
  MissionReply ReplyFor(int slot, worker::Exchange exchange, KillReason kill_reason);
  /// Retires a worker that has flown --recycle-after missions, restarts a lost one, and
  /// publishes the slot's pid.
  void RecycleOrReplaceWorker(int slot);
  MissionReply ReplyForKill(KillReason kill_reason);
  static MissionReply AbandonedReply();
  void StartWorker(int slot);
  double SecondsSinceStop() const;  ///< < 0 before Stop()
  bool ShouldCutMissionsShort() const;
  int RetryAfterSeconds() const;
  /// True when the results held for their clients have reached --max-held-responses.
  bool HoldingTooManyResults() const;
  std::string HeldResultsDetail() const;
  std::shared_ptr<void> HoldResult(std::uint64_t bytes);
  void LogRequest(const httplib::Request& request, const httplib::Response& response);

  ServeConfig config_;
  InProcessServer server_;
  ServiceMetrics metrics_;
  std::vector<std::unique_ptr<worker::WorkerProcess>> workers_;  ///< by slot, each touched only by its slot thread
  mutable std::mutex worker_pids_mutex_;
  std::vector<int> worker_pids_;
  std::unique_ptr<MissionQueue> missions_;
  std::unique_ptr<HttpSessions> sessions_;
  int port_ = -1;
  std::string bind_error_;
  std::atomic<std::uint64_t> held_response_bytes_{0};  ///< bodies of MissionReply::held alive

  std::atomic<bool> run_entered_{false};
  std::atomic<bool> run_returned_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::int64_t> stop_requested_at_ns_{0};  ///< steady clock
  std::mutex stop_mutex_;

  std::atomic<double> mean_mission_seconds_{1.0};  ///< exponential moving average, for Retry-After
  std::mutex log_mutex_;
};

}  // namespace ecaso::http
