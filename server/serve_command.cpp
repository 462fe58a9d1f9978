// `ecaso serve`: options into a ServeConfig, then bind, serve, and stop gracefully on SIGTERM.
//
// Signals: SIGTERM and SIGINT are blocked before any thread starts, so every thread inherits the
// mask and none runs a handler; one thread takes them with sigwait() and calls Stop() like any
// other code. That also works as PID 1 in a container, where the kernel ignores signals that
// have no handler installed: a blocked signal is still queued for sigwait().
#include "commands.h"
#include "http_service.h"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <thread>

namespace ecaso::cli {
namespace {

int Serve(const http::ServeConfig& config) {
  const auto problems = http::ValidateServeConfig(config);
  if (!problems.empty()) {
    for (const auto& problem : problems) std::fprintf(stderr, "ecaso serve: %s\n", problem.c_str());
    return 2;
  }

  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  if (pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr) != 0) {
    std::fprintf(stderr, "ecaso serve: could not block SIGTERM and SIGINT\n");
    return 1;
  }

  auto service = std::make_unique<http::HttpService>(config);
  const int port = service->Bind();
  if (port < 0) {
    std::fprintf(stderr, "ecaso serve: cannot bind %s:%d\n", config.host.c_str(), config.port);
    return 1;
  }
  std::fprintf(stderr, "ecaso serve: listening on http://%s:%d\n", config.host.c_str(), port);
  std::fflush(stderr);

  std::atomic<bool> serving_done{false};
  std::thread signal_waiter([&] {
    for (;;) {
      int signal_number = 0;
      if (sigwait(&stop_signals, &signal_number) != 0) continue;
      if (serving_done) return;  // woken by the main thread below, not by an operator
      std::fprintf(stderr, "ecaso serve: %s received; finishing requests in flight\n",
                   signal_number == SIGTERM ? "SIGTERM" : "SIGINT");
      service->Stop();
      return;
    }
  });

  const bool served = service->Run();
  serving_done = true;
  // The waiter is still in sigwait() when the server stopped for another reason; wake it.
  pthread_kill(signal_waiter.native_handle(), SIGTERM);
  signal_waiter.join();
  service.reset();
  std::fprintf(stderr, "ecaso serve: stopped\n");
  return served ? 0 : 1;
}

}  // namespace

void RegisterServeCommand(CLI::App& app, int& exit_code) {
  auto config = std::make_shared<http::ServeConfig>();
  CLI::App* serve = app.add_subcommand("serve", "Serve the planner over HTTP (OpenAPI at GET /v1/openapi.yaml)");
  serve->add_option("--host", config->host, "Address to listen on")->capture_default_str();
  serve->add_option("--port", config->port, "TCP port; 0 picks a free one and prints it")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  serve->add_option("--threads", config->threads, "HTTP connection threads")
      ->check(CLI::Range(2, 1024))
      ->capture_default_str();
  serve->add_option("--mission-workers", config->mission_workers, "Missions flown at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  serve->add_option("--queue", config->queue_capacity,
                    "Missions admitted at once, flying or waiting; beyond it POST /v1/missions gets 503")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  serve->add_option("--max-uavs", config->max_uavs, "Most UAVs a scenario may have")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve->add_option("--max-steps", config->max_steps, "Largest max_steps a scenario may ask for")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve->add_option("--max-body", config->max_body_bytes, "Largest request body, bytes; larger gets 413")
      ->check(CLI::Range(std::size_t{64}, std::size_t{1} << 30))
      ->capture_default_str();
  serve->add_option("--max-response", config->max_response_bytes,
                    "Refuse (422) a scenario whose result could exceed this many bytes (worst case: every UAV "
                    "flies all max_steps)")
      ->capture_default_str();
  serve->add_option("--timeout", config->mission_timeout_s,
                    "Wall time per mission once it starts flying, s; then it stops with status \"timeout\"")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve->add_option("--shutdown-grace", config->shutdown_grace_s,
                    "After SIGTERM, time running missions get before they are cut short as \"timeout\", s")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  serve->add_option("--keep-alive", config->keep_alive_timeout_s, "Idle keep-alive connections close after this, s")
      ->check(CLI::Range(1, 60))
      ->capture_default_str();
  serve->add_option("--max-sessions", config->max_sessions,
                    "Live control sessions open at once; beyond it POST /v1/sessions gets 429")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  serve->add_option("--session-ttl", config->session_ttl_s,
                    "A session without a request for this long is deleted, s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve->add_flag("!--no-access-log", config->access_log, "Do not log one line per request on stderr");
  serve->callback([config, &exit_code] { exit_code = Serve(*config); });
}

}  // namespace ecaso::cli
