#include "running_service.h"

#include <chrono>

#include <utility>

namespace ecaso::test {
namespace {

http::ServeConfig WithTestDefaults(http::ServeConfig config) {
  config.port = 0;
  config.access_log = false;
  config.worker_executable = ECASO_BINARY;
  return config;
}

}  // namespace

RunningService::RunningService(http::ServeConfig config) : service_(WithTestDefaults(std::move(config))) {
  port_ = service_.Bind();
  if (port_ > 0) thread_ = std::thread([this] { served_ = service_.Run(); });
}

RunningService::~RunningService() { StopAndJoin(); }

void RunningService::StopAndJoin() {
  service_.Stop();
  if (thread_.joinable()) thread_.join();
}

httplib::Client RunningService::Client() const {
  httplib::Client client("127.0.0.1", port_);
  client.set_read_timeout(120, 0);
  client.set_connection_timeout(5, 0);
  return client;
}

bool WaitForMetricsLine(int port, const std::string& line) {
  httplib::Client probe("127.0.0.1", port);
  probe.set_read_timeout(10, 0);
  for (int attempt = 0; attempt < 6000; ++attempt) {
    const auto metrics = probe.Get("/metrics");
    if (metrics && metrics->body.find("\n" + line + "\n") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace ecaso::test
