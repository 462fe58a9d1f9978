// `ecaso serve`: options into a ServeConfig, then bind, serve, and stop gracefully on SIGTERM.
//
// Signals: SIGTERM and SIGINT are blocked before any thread starts, so every thread inherits the
// mask and none runs a handler; one thread takes them with sigwait() and calls Stop() like any
// other code. That also works as PID 1 in a container, where the kernel ignores signals that
// have no handler installed: a blocked signal is still queued for sigwait().
#include "commands.h"
#include "http_service.h"
#include "serve_options.h"

#include <malloc.h>
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <thread>

namespace ecaso::cli {
namespace {

int Serve(http::ServeConfig config) {
  // posix_spawn of /proc/self/exe runs this very binary, even if the file was replaced since.
  config.worker_executable = "/proc/self/exe";
  // glibc gives each of the many connection threads' malloc arenas room to keep freed request
  // bodies (up to --max-body each); four arenas bound that fragmentation (measured in the soak:
  // README, Reliability). Missions allocate in their worker processes, not here.
  mallopt(M_ARENA_MAX, 4);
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
  if (!service->startup_error().empty()) {
    std::fprintf(stderr, "ecaso serve: %s (choose another --session-store, or none)\n",
                 service->startup_error().c_str());
    return 1;
  }
  const int port = service->Bind();
  if (port < 0) {
    // "cannot listen on 127.0.0.1:8080: Address already in use": a port another server holds is
    // refused (no SO_REUSEPORT), so two servers never split one port's clients.
    std::fprintf(stderr, "ecaso serve: %s (choose another --port, or stop the server that holds it)\n",
                 service->bind_error().c_str());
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
  for (const http::ServeOption& option : http::ServeOptions()) option.add(*serve, *config);
  serve->callback([config, &exit_code] { exit_code = Serve(*config); });
}

}  // namespace ecaso::cli
