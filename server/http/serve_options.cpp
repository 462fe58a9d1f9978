#include "serve_options.h"

#include "integer_option.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <sstream>
#include <thread>

namespace ecaso::http {
namespace {

template <typename T>
std::string Text(T value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

template <typename T>
ServeOption Ranged(std::string flag, std::string help, T ServeConfig::*member, T low, T high) {
  ServeOption option;
  option.flag = flag;
  option.help = help;
  option.add = [flag, help, member, low, high](CLI::App& command, ServeConfig& config) {
    CLI::Option* added = command.add_option(flag, config.*member, help)->capture_default_str();
    if constexpr (std::is_integral_v<T>) added->check(IntegerIn(low, high));
    else added->check(CLI::Range(low, high));
  };
  option.check = [flag, member, low, high](const ServeConfig& config) -> std::optional<std::string> {
    const T value = config.*member;
    if constexpr (std::is_floating_point_v<T>) {
      if (std::isfinite(value) && value >= low && value <= high) return std::nullopt;
    } else {
      if (value >= low && value <= high) return std::nullopt;
    }
    return flag + " must be in [" + Text(low) + ", " + Text(high) + "] (got " + Text(value) + ")";
  };
  return option;
}

std::vector<ServeOption> BuildTable() {
  std::vector<ServeOption> table;
  ServeOption host;
  host.flag = "--host";
  host.help = "Address to listen on";
  host.add = [](CLI::App& command, ServeConfig& config) {
    command.add_option("--host", config.host, "Address to listen on")->capture_default_str();
  };
  host.check = [](const ServeConfig& config) -> std::optional<std::string> {
    if (config.host.empty()) return "--host must not be empty";
    return std::nullopt;
  };
  table.push_back(host);
  table.push_back(Ranged("--port", "TCP port; 0 picks a free one and prints it", &ServeConfig::port, 0, 65535));
  table.push_back(Ranged("--threads",
                         "HTTP request threads: a request holds one while it is read, handled and answered "
                         "(idle connections hold none; missions run in workers)",
                         &ServeConfig::threads, 4, 4096));
  table.push_back(Ranged("--max-connections",
                         "Open connections at most; at it a new connection closes the oldest idle one, or "
                         "gets 503 and is closed when none is idle",
                         &ServeConfig::max_connections, 8, 65536));
  table.push_back(Ranged("--mission-workers", "Mission worker processes, i.e. missions flown at once (default: cores, at most 16)",
                         &ServeConfig::mission_workers, 1, 64));
  table.push_back(Ranged("--queue",
                         "Missions admitted at once, flying or waiting; beyond it POST /v1/missions gets 503",
                         &ServeConfig::queue_capacity, 1, 4096));
  table.push_back(Ranged("--recycle-after",
                         "Replace a worker process after this many missions (contains solver leaks); 0 never",
                         &ServeConfig::recycle_after, 0, 1000000));
  table.push_back(Ranged("--max-uavs", "Most UAVs a scenario may have", &ServeConfig::max_uavs, 1, 1024));
  table.push_back(Ranged("--max-steps", "Largest max_steps a scenario may ask for", &ServeConfig::max_steps, 1, 100000));
  table.push_back(Ranged("--max-obstacles", "Most obstacles a scenario or session may have (zones included)",
                         &ServeConfig::max_obstacles, 0, 100000));
  table.push_back(Ranged("--max-obstacle-vertices",
                         "Most polygon vertices a scenario or session may have, over every obstacle ring",
                         &ServeConfig::max_obstacle_vertices, 0, 1000000));
  table.push_back(Ranged("--max-step-time", "Largest planner.step_time_limit a scenario may ask for (or default to), s",
                         &ServeConfig::max_step_time_limit_s, 0.001, 3600.0));
  table.push_back(Ranged("--max-node-limit", "Largest planner.node_limit a scenario may ask for",
                         &ServeConfig::max_node_limit, 1, 1000000));
  table.push_back(Ranged("--max-tree-iterations", "Largest planner.tree_iteration_limit a scenario may ask for",
                         &ServeConfig::max_tree_iteration_limit, 1, 10000000));
  table.push_back(Ranged("--max-ipopt-iterations", "Largest planner.max_iterations a scenario may ask for",
                         &ServeConfig::max_ipopt_iterations, 1, 1000000));
  table.push_back(Ranged("--max-body", "Largest request body, bytes, chunked or not; larger gets 413",
                         &ServeConfig::max_body_bytes, std::size_t{64}, std::size_t{1} << 30));
  table.push_back(Ranged("--max-response",
                         "Refuse (422) a scenario whose result could exceed this many bytes (worst case: every UAV "
                         "flies all max_steps)",
                         &ServeConfig::max_response_bytes, std::uint64_t{1024}, std::uint64_t{1} << 40));
  table.push_back(Ranged("--max-held-responses",
                         "Mission results held for clients still reading them, MiB; at or past it POST "
                         "/v1/missions gets 503 with Retry-After (a result is freed within --write-timeout)",
                         &ServeConfig::max_held_responses_mib, std::uint64_t{1}, std::uint64_t{1} << 20));
  table.push_back(Ranged("--timeout",
                         "Wall time per mission once it starts flying, s; checked between steps (then 200 with "
                         "status \"timeout\") and enforced inside a step after --kill-grace more (then 504)",
                         &ServeConfig::mission_timeout_s, 0.01, 86400.0));
  table.push_back(Ranged("--kill-grace",
                         "Time a worker still in a step past a deadline (--timeout, or the drain) gets before it "
                         "is killed, s",
                         &ServeConfig::kill_grace_s, 0.05, 600.0));
  table.push_back(Ranged("--max-worker-memory",
                         "Resident memory a mission or session worker may hold, MiB; a worker over it is killed and "
                         "its request answered 503 (memory-limit)",
                         &ServeConfig::max_worker_memory_mib, 16, 1048576));
  table.push_back(Ranged("--shutdown-grace",
                         "After SIGTERM, time running missions get to finish before they are asked to stop at "
                         "their next step (answered with status \"timeout\"), s",
                         &ServeConfig::shutdown_grace_s, 0.0, 3600.0));
  table.push_back(Ranged("--keep-alive", "Longest wait for a connection's next request (and its first), s",
                         &ServeConfig::keep_alive_timeout_s, 1, 60));
  table.push_back(Ranged("--request-timeout",
                         "Time a request's headers and body get to arrive, from its first byte, s; then 408",
                         &ServeConfig::request_timeout_s, 0.1, 600.0));
  table.push_back(Ranged("--write-timeout", "Time a response gets to be written, s", &ServeConfig::write_timeout_s,
                         0.1, 600.0));
  table.push_back(Ranged("--max-sessions",
                         "Live control sessions open at once (each in its own worker process); beyond it POST "
                         "/v1/sessions gets 429",
                         &ServeConfig::max_sessions, 1, 1024));
  table.push_back(Ranged("--session-ttl", "A session without a request for this long is deleted, s",
                         &ServeConfig::session_ttl_s, 0.01, 86400.0));
  ServeOption store;
  store.flag = "--session-store";
  store.help = "SQLite file that keeps every live session across restarts (each step committed before it is "
               "answered); none keeps sessions in memory only";
  store.add = [help = store.help](CLI::App& command, ServeConfig& config) {
    config.session_store = kDefaultSessionStore;
    command.add_option("--session-store", config.session_store, help)->capture_default_str();
  };
  store.check = [](const ServeConfig& config) -> std::optional<std::string> {
    if (config.session_store.find('\0') != std::string::npos) return "--session-store must be a file path or none";
    return std::nullopt;
  };
  table.push_back(store);
  ServeOption sync;
  sync.flag = "--session-store-sync";
  sync.help = "normal: each commit is in the WAL before the answer (it survives a restart or a SIGKILL of the "
              "service, not a power loss); full: also synced to disk, an fsync per step";
  sync.add = [help = sync.help](CLI::App& command, ServeConfig& config) {
    command.add_option("--session-store-sync", config.session_store_sync, help)
        ->capture_default_str()
        ->check(CLI::IsMember({"full", "normal"}));
  };
  sync.check = [](const ServeConfig& config) -> std::optional<std::string> {
    if (config.session_store_sync == "full" || config.session_store_sync == "normal") return std::nullopt;
    return "--session-store-sync must be full or normal (got " + config.session_store_sync + ")";
  };
  table.push_back(sync);
  ServeOption access_log;
  access_log.flag = "--no-access-log";
  access_log.help = "Do not log one line per request on stderr";
  access_log.add = [](CLI::App& command, ServeConfig& config) {
    command.add_flag("!--no-access-log", config.access_log, "Do not log one line per request on stderr");
  };
  access_log.check = [](const ServeConfig&) -> std::optional<std::string> { return std::nullopt; };
  table.push_back(access_log);
  return table;
}

}  // namespace

int DefaultMissionWorkers() {
  return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 16u));
}

const std::vector<ServeOption>& ServeOptions() {
  static const std::vector<ServeOption> table = BuildTable();
  return table;
}

std::vector<std::string> ValidateServeConfig(const ServeConfig& config) {
  std::vector<std::string> errors;
  for (const ServeOption& option : ServeOptions()) {
    if (auto problem = option.check(config)) errors.push_back(std::move(*problem));
  }
  if (config.queue_capacity < config.mission_workers)
    errors.push_back("--queue must be at least --mission-workers (got " + std::to_string(config.queue_capacity) +
                     " < " + std::to_string(config.mission_workers) + ")");
  if (config.queue_capacity >= config.threads)
    errors.push_back("--queue must be less than --threads, so health checks always find a free thread (got " +
                     std::to_string(config.queue_capacity) + " >= " + std::to_string(config.threads) + ")");
  if (config.worker_executable.empty())
    errors.push_back("the mission worker executable is not set (ecaso serve sets it to itself)");
  return errors;
}

}  // namespace ecaso::http
