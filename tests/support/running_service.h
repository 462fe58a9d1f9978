// An HttpService serving on its own thread on an ephemeral port for the lifetime of the object.
// The destructor stops and joins even when an assertion fails half-way, so no test leaves a
// server or thread behind.
#pragma once

#include "http_service.h"

#include <atomic>
#include <string>
#include <thread>

namespace ecaso::test {

class RunningService {
 public:
  /// Port 0 (never a fixed port: tests run in parallel), no access log, and the real ecaso binary
  /// as the mission worker (a test program has no `worker` subcommand).
  explicit RunningService(http::ServeConfig config);
  ~RunningService();
  RunningService(const RunningService&) = delete;
  RunningService& operator=(const RunningService&) = delete;

  int port() const { return port_; }  ///< <= 0 when Bind failed
  http::HttpService& service() { return service_; }
  void StopAndJoin();
  bool served() const { return served_; }  ///< what Run() returned, once it has

  /// A client of this server: 120 s read timeout, 5 s connection timeout.
  httplib::Client Client() const;

 private:
  http::HttpService service_;
  int port_ = -1;
  std::thread thread_;
  std::atomic<bool> served_{false};
};

/// Polls GET /metrics of the server on `port` until its exposition holds `line` as a whole line.
/// A hang guard, not a timing check: gives up after about a minute.
bool WaitForMetricsLine(int port, const std::string& line);

}  // namespace ecaso::test
