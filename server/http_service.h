// `ecaso serve`: the HTTP planning service on cpp-httplib.
//
// Lifecycle, as in cpp-httplib's docker/main.cc: a Config, then Bind (port 0 picks a free one),
// then Run on the calling thread until Stop. Stop is called from an ordinary thread (the serve
// command's sigwait thread), never from a signal handler: it stops accepting, lets every request
// in flight finish, and gives running missions `shutdown_grace_s` before they are cut short and
// answered with status "timeout".
//
// Concurrency: httplib serves connections on `threads` threads. Missions run on a separate pool
// of `mission_workers` threads (default 1) behind a bounded queue of `queue_capacity` missions;
// the engine serialises each Ipopt/Bonmin solve behind one process-wide lock, because Ipopt 3.11
// with MUMPS crashes on concurrent solves. Health, metrics and the spec never wait behind missions.
#pragma once

// Before httplib.h: it pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include "ecaso/scenario.h"
#include "http_in_process.h"
#include "http_mission_queue.h"
#include "http_sessions.h"
#include "prometheus_metrics.h"
#include "result_size.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace ecaso::http {

/// Every option of `ecaso serve`, with its documented default.
struct ServeConfig {
  std::string host = "127.0.0.1";
  int port = 8080;                          ///< 0 binds any free port
  int threads = 16;                         ///< HTTP connection threads
  /// Missions flown at once. 1 by default: every solve takes the engine's process-wide lock, so a
  /// second worker in the same process adds no throughput, and the time it waits for the lock
  /// counts against its steps' wall-clock guard.
  int mission_workers = 1;
  int queue_capacity = 8;                   ///< missions admitted at once (flying or waiting); more get 503
  int max_uavs = 256;                       ///< per scenario
  int max_steps = 20000;                    ///< upper bound on a scenario's max_steps
  std::size_t max_body_bytes = 1u << 20;    ///< request body limit; larger bodies get 413
  /// Worst-case result size a mission may have (steps x UAVs x output options, json::EstimateResultSize);
  /// larger scenarios get 422 before they fly.
  std::uint64_t max_response_bytes = json::kDefaultMaxResponseBytes;
  double mission_timeout_s = 30.0;          ///< wall time per mission once it starts flying
  double shutdown_grace_s = 3.0;            ///< after SIGTERM, time missions get before they are cut short
  int keep_alive_timeout_s = 2;             ///< idle keep-alive connections close after this
  bool access_log = true;                   ///< one line per request on stderr
  int max_sessions = 64;                    ///< live control sessions open at once; more get 429
  double session_ttl_s = 300.0;             ///< a session without a request this long is deleted
};

/// Every problem with a config, each naming its option ("--port must be in [0, 65535] (got -1)").
std::vector<std::string> ValidateServeConfig(const ServeConfig& config);

class HttpService {
 public:
  explicit HttpService(ServeConfig config);
  ~HttpService();
  HttpService(const HttpService&) = delete;
  HttpService& operator=(const HttpService&) = delete;

  /// Binds host:port and returns the bound port (the chosen one for port 0), or -1.
  int Bind();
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

 private:
  void InstallRoutes();
  void HandleMission(const httplib::Request& request, httplib::Response& response);
  void HandleSafetyDistance(const httplib::Request& request, httplib::Response& response);
  bool ShouldCutMissionsShort() const;
  int RetryAfterSeconds() const;
  void LogRequest(const httplib::Request& request, const httplib::Response& response);

  ServeConfig config_;
  InProcessServer server_;
  ServiceMetrics metrics_;
  std::unique_ptr<MissionQueue> missions_;
  std::unique_ptr<HttpSessions> sessions_;
  int port_ = -1;

  std::atomic<bool> run_entered_{false};
  std::atomic<bool> run_returned_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::int64_t> stop_requested_at_ns_{0};  ///< steady clock
  std::mutex stop_mutex_;

  std::atomic<double> mean_mission_seconds_{1.0};  ///< exponential moving average, for Retry-After
  std::mutex log_mutex_;
};

}  // namespace ecaso::http
