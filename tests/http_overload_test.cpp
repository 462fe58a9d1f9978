// The service under hostile load: missions that overrun their deadline inside a step, workers
// that crash, budgets beyond the caps, slow and idle connections, oversized chunked bodies, and
// SIGTERM to the real `ecaso serve` process with a long mission in flight. Every wait is bounded
// and no assertion is about speed: each checks that something was answered, refused or closed.
#include "http_service.h"
#include "loopback_socket.h"
#include "running_service.h"
#include "test_files.h"
#include "json_codec.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <future>
#include <regex>
#include <sstream>
#include <thread>

extern char** environ;

namespace ecaso::http {
namespace {

using Json = nlohmann::json;
using test::ReadExample;
using test::ReadFile;
using test::ConnectTo;
using test::RunningService;
using test::WaitForMetricsLine;
using Clock = std::chrono::steady_clock;

Json ProblemOf(const httplib::Result& result, int status) {
  EXPECT_TRUE(result) << "no response";
  if (!result) return Json();
  EXPECT_EQ(result->status, status) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/problem+json");
  const Json problem = Json::parse(result->body, nullptr, false);
  EXPECT_TRUE(problem.is_object()) << result->body;
  return problem;
}

std::vector<std::string> ErrorPaths(const Json& problem) {
  std::vector<std::string> paths;
  if (problem.is_object() && problem.contains("errors"))
    for (const auto& error : problem["errors"]) paths.push_back(error.value("path", ""));
  return paths;
}

// One planning step that runs for many seconds: sixteen UAVs head-on on a circle under miqp with
// Bonmin (the engine's branch-and-bound takes milliseconds), with budgets far above the defaults
// (still within the service's caps).
std::string LongStepScenario() {
  Json scenario = Json::parse(ReadExample("circle-16.json"));
  // A quarter of the circle's radius: the UAVs conflict from the first step, so the first step
  // is already the long one (on the full circle the first steps were short, and under ASan a
  // 2 s deadline could fall between them: a 200 `timeout` instead of a 504).
  for (Json& uav : scenario["uavs"])
    for (const char* end : {"start", "target"})
      for (Json& coordinate : uav[end]) coordinate = coordinate.get<double>() / 4.0;
  scenario["planner"] = {{"method", "miqp"}, {"miqp_solver", "bonmin"}, {"node_limit", 1000},
                         {"tree_iteration_limit", 10000}, {"step_time_limit", 30.0}};
  return scenario.dump();
}

std::string QuickScenario() {
  Json scenario = Json::parse(ReadExample("two-uav-head-on.json"));
  scenario["planner"]["step_time_limit"] = 30.0;
  return scenario.dump();
}

Json WithoutWallClock(Json result) {
  for (const char* key : {"total_ms", "p50_ms", "max_ms"}) result["metrics"]["solver"].erase(key);
  return result;
}

// Each slot starts its worker on its own thread; waits (bounded) until slot 0 has one.
int WorkerPid(RunningService& running) {
  for (int i = 0; i < 1000; ++i) {
    const int pid = running.service().WorkerPids().at(0);
    if (pid > 0) return pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return -1;
}

void SendAll(int fd, const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;  // the server may close early; that is what some tests expect
    sent += static_cast<std::size_t>(n);
  }
}

// Everything the server sends until it closes the connection or `wait` passes.
std::string ReadUntilClosed(int fd, std::chrono::milliseconds wait, bool* closed = nullptr) {
  std::string received;
  const auto give_up = Clock::now() + wait;
  char buffer[4096];
  if (closed) *closed = false;
  while (Clock::now() < give_up) {
    pollfd ready{fd, POLLIN, 0};
    if (::poll(&ready, 1, 50) <= 0) continue;
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) {
      if (closed) *closed = true;
      break;
    }
    received.append(buffer, static_cast<std::size_t>(n));
  }
  return received;
}

TEST(HttpOverloadTest, BudgetsBeyondTheCapsAre422NamingEachField) {
  ServeConfig config;
  config.max_step_time_limit_s = 5.0;
  config.max_node_limit = 2000;  // above the default node_limit (1000), which counts like the guard
  config.max_tree_iteration_limit = 500;
  config.max_ipopt_iterations = 400;
  RunningService running(config);
  auto client = running.Client();

  Json over = Json::parse(ReadExample("two-uav-head-on.json"));
  over["planner"] = {{"method", "miqp"}, {"step_time_limit", 1e9}, {"node_limit", 2001},
                     {"tree_iteration_limit", 501}, {"max_iterations", 401}};
  const Json problem = ProblemOf(client.Post("/v1/missions", over.dump(), "application/json"), 422);
  EXPECT_EQ(ErrorPaths(problem), (std::vector<std::string>{"planner.step_time_limit", "planner.node_limit",
                                                           "planner.tree_iteration_limit", "planner.max_iterations"}))
      << problem.dump();
  EXPECT_NE(problem.dump().find("--max-node-limit"), std::string::npos) << "the message names the flag";

  // The default guard of 10 tau counts too: tau = 1 s gives 10 s, over a 5 s cap.
  Json by_default = Json::parse(ReadExample("two-uav-head-on.json"));
  by_default["planner"].erase("step_time_limit");
  by_default["tau"] = 1.0;
  EXPECT_EQ(ErrorPaths(ProblemOf(client.Post("/v1/missions", by_default.dump(), "application/json"), 422)),
            std::vector<std::string>{"planner.step_time_limit"});

  // node_limit and tree_iteration_limit budget only miqp: another method at their defaults (1000,
  // 150) flies under caps below them.
  ServeConfig low = config;
  low.max_node_limit = 100;
  low.max_tree_iteration_limit = 100;
  RunningService low_caps(low);
  Json linearized = Json::parse(ReadExample("two-uav-head-on.json"));
  linearized["planner"] = {{"method", "linearized"}, {"step_time_limit", 5.0}};
  const auto flown = low_caps.Client().Post("/v1/missions", linearized.dump(), "application/json");
  ASSERT_TRUE(flown);
  EXPECT_EQ(flown->status, 200) << flown->body;
  Json miqp_default = linearized;
  miqp_default["planner"]["method"] = "miqp";
  EXPECT_EQ(ErrorPaths(ProblemOf(low_caps.Client().Post("/v1/missions", miqp_default.dump(), "application/json"), 422)),
            (std::vector<std::string>{"planner.node_limit", "planner.tree_iteration_limit"}));

  // At the caps exactly is allowed.
  Json at = Json::parse(ReadExample("two-uav-head-on.json"));
  at["planner"] = {{"method", "linearized"}, {"step_time_limit", 5.0}, {"max_iterations", 400}};
  const auto accepted = client.Post("/v1/missions", at.dump(), "application/json");
  ASSERT_TRUE(accepted);
  EXPECT_EQ(accepted->status, 200) << accepted->body;
}

TEST(HttpOverloadTest, MissionStillInAStepPastItsDeadlineIs504AndTheSlotGetsANewWorker) {
  ServeConfig config;
  config.mission_workers = 1;
  config.mission_timeout_s = 2.0;
  config.kill_grace_s = 1.0;
  RunningService running(config);
  auto client = running.Client();
  const int first_worker = WorkerPid(running);
  ASSERT_GT(first_worker, 0);

  const Json problem = ProblemOf(client.Post("/v1/missions", LongStepScenario(), "application/json"), 504);
  EXPECT_EQ(problem.value("type", ""), "urn:ecaso:problem:mission-deadline");
  // The killed worker is gone and a new one flies the next mission.
  EXPECT_NE(::kill(first_worker, 0), 0) << "the overrunning worker must have been killed";
  const auto next = client.Post("/v1/missions", QuickScenario(), "application/json");
  ASSERT_TRUE(next);
  EXPECT_EQ(next->status, 200) << next->body;
  EXPECT_NE(WorkerPid(running), first_worker);
  const auto metrics = client.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_NE(metrics->body.find("ecaso_mission_worker_replacements_total{reason=\"deadline\"} 1\n"), std::string::npos);
}

TEST(HttpOverloadTest, AWorkerThatCrashesIsAnswered503AndReplaced) {
  ServeConfig config;
  config.mission_workers = 1;
  RunningService running(config);
  auto in_flight = std::async(std::launch::async, [&] {
    auto client = running.Client();
    return client.Post("/v1/missions", LongStepScenario(), "application/json");
  });
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_running 1"));
  const int victim = WorkerPid(running);
  ASSERT_GT(victim, 0);
  // SIGKILL, not SIGSEGV: under ASan a SEGV sent from outside can land while the worker holds the
  // sanitizer allocator's lock, and its report then hangs until the deadline stops the mission
  // (504). The service treats every death of a worker alike, by signal or by exit.
  ASSERT_EQ(::kill(victim, SIGKILL), 0);

  const auto crashed = in_flight.get();
  const Json problem = ProblemOf(crashed, 503);
  EXPECT_EQ(problem.value("type", ""), "urn:ecaso:problem:worker-lost");
  EXPECT_EQ(crashed->get_header_value("Retry-After"), "1");
  auto client = running.Client();
  const auto next = client.Post("/v1/missions", QuickScenario(), "application/json");
  ASSERT_TRUE(next);
  EXPECT_EQ(next->status, 200) << next->body;
  EXPECT_NE(WorkerPid(running), victim);
}

TEST(HttpOverloadTest, RecyclingReplacesTheWorkerAndKeepsResultsIdentical) {
  ServeConfig config;
  config.mission_workers = 1;
  config.recycle_after = 2;
  RunningService running(config);
  auto client = running.Client();
  std::vector<int> pids;
  std::vector<std::string> results;
  for (int i = 0; i < 3; ++i) {
    pids.push_back(WorkerPid(running));
    const auto result = client.Post("/v1/missions", QuickScenario(), "application/json");
    ASSERT_TRUE(result);
    ASSERT_EQ(result->status, 200) << result->body;
    results.push_back(WithoutWallClock(Json::parse(result->body)).dump());
  }
  EXPECT_EQ(pids[0], pids[1]) << "one worker flies its first two missions";
  EXPECT_NE(pids[1], pids[2]) << "then it is replaced";
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]) << "a fresh worker flies the same mission the same way";
}

TEST(HttpOverloadTest, SlowAndIdleConnectionsLeaveHealthAnswered) {
  ServeConfig config;
  config.request_timeout_s = 1.0;
  config.keep_alive_timeout_s = 1;
  RunningService running(config);
  constexpr int kIdle = 300;
  constexpr int kSlow = 40;  // well beyond the 16 threads that used to be every thread there was
  std::vector<int> idle, slow;
  for (int i = 0; i < kIdle; ++i) idle.push_back(ConnectTo(running.port()));
  for (int i = 0; i < kSlow; ++i) slow.push_back(ConnectTo(running.port()));
  for (int fd : idle) ASSERT_GE(fd, 0);
  for (int fd : slow) ASSERT_GE(fd, 0);
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    // One header byte per connection every 200 ms: each recv() is quick, the request never ends.
    const std::string request = "GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Padding: " + std::string(4000, 'a');
    for (std::size_t at = 0; at < request.size() && !done; ++at) {
      for (int fd : slow) ::send(fd, &request[at], 1, MSG_NOSIGNAL);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });

  httplib::Client probe("127.0.0.1", running.port());
  probe.set_connection_timeout(10, 0);
  probe.set_read_timeout(20, 0);
  int answered = 0;
  for (int i = 0; i < 5; ++i) {
    const auto health = probe.Get("/v1/health");
    if (health && health->status == 200) ++answered;
  }
  EXPECT_EQ(answered, 5) << "every health probe must be answered while slow and idle clients hold connections";

  // A request whose headers never end is closed once its request timeout has passed, and an idle
  // connection once its keep-alive has.
  bool closed = false;
  ReadUntilClosed(slow.front(), std::chrono::milliseconds(15000), &closed);
  EXPECT_TRUE(closed) << "a slow-header connection must be closed by the server";
  closed = false;
  ReadUntilClosed(idle.front(), std::chrono::milliseconds(15000), &closed);
  EXPECT_TRUE(closed) << "an idle connection must be closed by the server";
  done = true;
  trickle.join();
  for (int fd : idle) ::close(fd);
  for (int fd : slow) ::close(fd);
}

TEST(HttpOverloadTest, ConnectionsBeyondTheLimitGetA503AndAreClosed) {
  ServeConfig config;
  config.max_connections = 8;
  config.threads = 32;
  config.request_timeout_s = 30;  // the first eight stay in their requests while the ninth arrives
  RunningService running(config);
  // Each in the middle of its headers: busy, so none can be shed as idle to admit the ninth.
  std::vector<int> held;
  for (int i = 0; i < 8; ++i) {
    held.push_back(ConnectTo(running.port()));
    SendAll(held.back(), "GET /v1/health HTTP/1.1\r\n");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let the server take them
  const int extra = ConnectTo(running.port());
  ASSERT_GE(extra, 0);
  bool closed = false;
  const std::string reply = ReadUntilClosed(extra, std::chrono::milliseconds(10000), &closed);
  EXPECT_TRUE(closed);
  EXPECT_EQ(reply.rfind("HTTP/1.1 503", 0), 0u) << reply;
  EXPECT_NE(reply.find("urn:ecaso:problem:too-many-connections"), std::string::npos) << reply;
  ::close(extra);
  for (int fd : held) ::close(fd);
  // Once they are gone, a new client is served again.
  httplib::Client probe("127.0.0.1", running.port());
  probe.set_read_timeout(20, 0);
  bool served = false;
  for (int i = 0; i < 100 && !served; ++i) {
    const auto health = probe.Get("/v1/health");
    served = health && health->status == 200;
    if (!served) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(served);
}

// One response read off a raw connection: the head, then Content-Length bytes of body.
std::string ReadOneResponse(int fd, std::chrono::milliseconds wait) {
  std::string received;
  const auto give_up = Clock::now() + wait;
  char buffer[4096];
  while (Clock::now() < give_up) {
    const std::size_t head_end = received.find("\r\n\r\n");
    if (head_end != std::string::npos) {
      const std::regex length_header("Content-Length: ([0-9]+)", std::regex::icase);
      std::smatch match;
      const std::string head = received.substr(0, head_end);
      const std::size_t length = std::regex_search(head, match, length_header) ? std::stoul(match[1]) : 0;
      if (received.size() >= head_end + 4 + length) break;
    }
    pollfd ready{fd, POLLIN, 0};
    if (::poll(&ready, 1, 50) <= 0) continue;
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    received.append(buffer, static_cast<std::size_t>(n));
  }
  return received;
}

// A fresh client's health probe: answered at all within 5 s (a hang guard, not a speed check).
bool HealthAnswers(int port) {
  httplib::Client probe("127.0.0.1", port);
  probe.set_connection_timeout(5, 0);
  probe.set_read_timeout(5, 0);
  const auto health = probe.Get("/v1/health");
  return health && health->status == 200;
}

TEST(HttpOverloadTest, IdleConnectionsTakeNoThreadAndTheOldestIsShedAtTheLimit) {
  ServeConfig config;
  config.threads = 8;
  config.queue_capacity = 4;
  config.mission_workers = 1;
  config.max_connections = 32;
  config.keep_alive_timeout_s = 30;  // no idle connection times out during the test
  RunningService running(config);
  // Three times the threads: four idle after a request (keep-alive), twenty before their first.
  std::vector<int> idle;
  for (int i = 0; i < 24; ++i) {
    idle.push_back(ConnectTo(running.port()));
    ASSERT_GE(idle.back(), 0);
    if (i < 4) {
      SendAll(idle.back(), "GET /v1/health HTTP/1.1\r\nHost: x\r\n\r\n");
      EXPECT_EQ(ReadOneResponse(idle.back(), std::chrono::milliseconds(5000)).rfind("HTTP/1.1 200", 0), 0u);
      // The server files the connection as idle after its write, which can trail the client's read
      // under load: without the pause a later connection may be filed first and be the one shed.
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  EXPECT_TRUE(HealthAnswers(running.port())) << "idle connections must not hold the threads health needs";

  // Up to the limit: a new client is admitted by closing the oldest idle connection.
  for (int i = 0; i < 8; ++i) idle.push_back(ConnectTo(running.port()));
  EXPECT_TRUE(HealthAnswers(running.port())) << "at the limit, an idle connection must make room";
  bool closed = false;
  ReadUntilClosed(idle.front(), std::chrono::milliseconds(5000), &closed);
  EXPECT_TRUE(closed) << "the oldest idle connection is the one shed";
  const auto metrics = running.Client().Get("/metrics");
  ASSERT_TRUE(metrics);
  const std::regex shed("\necaso_http_idle_connections_shed_total ([0-9]+)\n");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(metrics->body, match, shed)) << metrics->body;
  EXPECT_GE(std::stoi(match[1]), 1);
  // The newest idle connection still works.
  SendAll(idle.back(), "GET /v1/health HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(ReadOneResponse(idle.back(), std::chrono::milliseconds(5000)).rfind("HTTP/1.1 200", 0), 0u);
  for (int fd : idle) ::close(fd);
}

// As Python's http.client does: the whole body is sent before the response is read.
TEST(HttpOverloadTest, AnOversizedBodyIsAnswered413WithoutResettingTheClient) {
  ServeConfig config;
  config.max_body_bytes = 64 * 1024;
  RunningService running(config);
  const std::string body(8 << 20, ' ');  // 128 times the limit
  const int fd = ConnectTo(running.port());
  ASSERT_GE(fd, 0);
  timeval bound{30, 0};  // a hang guard for the blocking sends
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &bound, sizeof bound);
  const std::string request = "POST /v1/missions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                              "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  EXPECT_EQ(sent, request.size()) << "the connection broke while the body was sent: " << std::strerror(errno);
  bool closed = false;
  const std::string reply = ReadUntilClosed(fd, std::chrono::milliseconds(10000), &closed);
  ::close(fd);
  EXPECT_EQ(reply.rfind("HTTP/1.1 413", 0), 0u) << reply.substr(0, 300);
  EXPECT_NE(reply.find("urn:ecaso:problem:payload-too-large"), std::string::npos) << reply;
  EXPECT_TRUE(closed);
}

TEST(HttpOverloadTest, ASlowBodyIsAnswered408AndClosedAtTheRequestTimeout) {
  ServeConfig config;
  config.request_timeout_s = 0.5;
  RunningService running(config);
  const int fd = ConnectTo(running.port());
  ASSERT_GE(fd, 0);
  SendAll(fd, "POST /v1/missions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100000\r\n\r\n");
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    // A byte every 50 ms: each read is quick, the body never ends.
    for (int i = 0; i < 1000 && !done; ++i) {
      if (::send(fd, " ", 1, MSG_NOSIGNAL) != 1) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  bool closed = false;
  const std::string reply = ReadUntilClosed(fd, std::chrono::milliseconds(30000), &closed);
  done = true;
  trickle.join();
  ::close(fd);
  EXPECT_EQ(reply.rfind("HTTP/1.1 408", 0), 0u) << reply.substr(0, 300);
  EXPECT_NE(reply.find("urn:ecaso:problem:request-timeout"), std::string::npos) << reply;
  EXPECT_EQ(reply.find("HTTP/1.1", 1), std::string::npos) << "the rest of the body is never read as a request";
  EXPECT_TRUE(closed) << "the connection closes at the request timeout, not one timeout later";
}

TEST(HttpOverloadTest, AnOverlongQueryOrPathIs414) {
  RunningService running(ServeConfig{});
  const std::string long_query = "GET /v1/health?q=" + std::string(200 * 1024, 'a') + " HTTP/1.1\r\nHost: x\r\n\r\n";
  const std::string long_path = "GET /v1/" + std::string(10 * 1024, 'a') + " HTTP/1.1\r\nHost: x\r\n\r\n";
  for (const std::string* request : {&long_query, &long_path}) {
    const int fd = ConnectTo(running.port());
    ASSERT_GE(fd, 0);
    std::thread sender([&] { SendAll(fd, *request); });
    const std::string reply = ReadOneResponse(fd, std::chrono::milliseconds(15000));
    ::shutdown(fd, SHUT_RDWR);
    sender.join();
    ::close(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.1 414", 0), 0u) << request->size() << " bytes: " << reply.substr(0, 300);
    EXPECT_NE(reply.find("urn:ecaso:problem:uri-too-long"), std::string::npos) << reply;
  }
}

// A zombie or gone: killed, whether or not its parent has reaped it yet.
bool HasEnded(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(stat, text)) return true;
  const std::size_t name_end = text.rfind(") ");
  return name_end != std::string::npos && name_end + 2 < text.size() && text[name_end + 2] == 'Z';
}

TEST(HttpOverloadTest, WorkersKilledWhileIdleAreReplacedBeforeTheNextMissions) {
  ServeConfig config;
  config.mission_workers = 2;
  RunningService running(config);
  std::vector<int> victims;
  for (int i = 0; i < 1000; ++i) {
    victims = running.service().WorkerPids();
    if (victims.size() == 2 && victims[0] > 0 && victims[1] > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(victims.size(), 2u);
  for (int pid : victims) {
    ASSERT_GT(pid, 0);
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
  }
  for (int pid : victims) {
    bool ended = false;
    for (int i = 0; i < 1000 && !ended; ++i) {
      ended = HasEnded(pid);
      if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_TRUE(ended) << pid;
  }
  auto client = running.Client();
  for (int i = 0; i < 2; ++i) {
    const auto flown = client.Post("/v1/missions", QuickScenario(), "application/json");
    ASSERT_TRUE(flown);
    EXPECT_EQ(flown->status, 200) << "mission " << i << ": " << flown->body;
  }
}

// K UAVs 10 m apart flying parallel tracks of `length` m, unplanned: a result of several MB
// (every UAV's track at every half-second step) in a fraction of a second.
std::string ParallelFleet(int uavs, double length) {
  Json scenario = {{"name", "parallel"}, {"epsilon", 0.01}, {"tau", 0.5}, {"seed", 1}, {"max_steps", 400},
                   {"area", {{"min", {-10.0, -10.0}}, {"max", {10.0 * uavs, length + 10.0}}}},
                   {"planner", {{"method", "none"}}}};
  for (int i = 0; i < uavs; ++i) {
    scenario["uavs"].push_back({{"id", "U" + std::to_string(i)}, {"start", {10.0 * i, 0.0}},
                                {"target", {10.0 * i, length}}, {"radius", 0.5}, {"sigma", 1.0}, {"v_max", 5.0}});
  }
  return scenario.dump();
}

TEST(HttpOverloadTest, ResultsHeldForClientsThatDoNotReadThemAreCapped) {
  ServeConfig config;
  config.mission_workers = 1;
  config.max_held_responses_mib = 1;
  config.write_timeout_s = 60;  // the unread result stays held while the test looks
  RunningService running(config);
  const std::string big = ParallelFleet(256, 375.0);  // 150 steps, about 12 MB of result
  // A client that sends its mission and never reads: with a small receive window, the kernel's
  // buffers take a few MB at most and the server holds the rest.
  const int unread = ConnectTo(running.port(), 4096);
  ASSERT_GE(unread, 0);
  SendAll(unread, "POST /v1/missions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
                      std::to_string(big.size()) + "\r\n\r\n" + big);
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_total{status=\"completed\"} 1"));

  auto client = running.Client();
  const auto refused = client.Post("/v1/missions", QuickScenario(), "application/json");
  const Json problem = ProblemOf(refused, 503);
  EXPECT_EQ(problem.value("type", ""), "urn:ecaso:problem:results-unread");
  EXPECT_NE(problem.value("detail", "").find("--max-held-responses"), std::string::npos) << problem.dump();
  EXPECT_EQ(refused->get_header_value("Retry-After"), "60") << "a held result is freed within --write-timeout";

  // Once that client is gone, its result is freed and missions fly again.
  ::close(unread);
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_held_response_bytes 0"));
  const auto flown = client.Post("/v1/missions", QuickScenario(), "application/json");
  ASSERT_TRUE(flown);
  EXPECT_EQ(flown->status, 200) << flown->body;
}

std::string Chunked(const std::string& body, std::size_t chunk) {
  std::string out;
  char size[32];
  for (std::size_t at = 0; at < body.size(); at += chunk) {
    const std::size_t n = std::min(chunk, body.size() - at);
    std::snprintf(size, sizeof size, "%zx\r\n", n);
    out += size;
    out.append(body, at, n);
    out += "\r\n";
  }
  return out + "0\r\n\r\n";
}

TEST(HttpOverloadTest, ChunkedBodiesAreHeldToTheBodyLimit) {
  ServeConfig config;
  config.max_body_bytes = 64 * 1024;
  RunningService running(config);
  const std::string head = "POST /v1/missions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                           "Transfer-Encoding: chunked\r\n\r\n";

  // 4 MiB of chunks, 64 times the limit: refused with 413, and the server stops reading early.
  {
    const int fd = ConnectTo(running.port());
    ASSERT_GE(fd, 0);
    std::thread sender([&] { SendAll(fd, head + Chunked(std::string(4 << 20, ' '), 16384)); });
    bool closed = false;
    const std::string reply = ReadUntilClosed(fd, std::chrono::milliseconds(20000), &closed);
    ::shutdown(fd, SHUT_RDWR);
    sender.join();
    ::close(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.1 413", 0), 0u) << reply.substr(0, 200);
    EXPECT_TRUE(closed) << "the rest of an oversized body is never read: the connection closes";
  }
  // Just over the limit in large chunks is still a 413: the limit counts decoded bytes.
  {
    httplib::Client client("127.0.0.1", running.port());
    client.set_read_timeout(20, 0);
    const std::string body = std::string(64 * 1024 + 1, ' ');
    const auto result = client.Post(
        "/v1/missions", body.size(),
        [&](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
          sink.write(body.data() + offset, std::min<std::size_t>(length, 8192));
          return true;
        },
        "application/json");
    ProblemOf(result, 413);
  }
  // The same limit holds on a path that does not exist and on safety-distance.
  for (const char* path : {"/v1/nowhere", "/v1/safety-distance"}) {
    const int fd = ConnectTo(running.port());
    ASSERT_GE(fd, 0);
    std::string other = head;
    other.replace(other.find("/v1/missions"), std::strlen("/v1/missions"), path);
    std::thread sender([&] { SendAll(fd, other + Chunked(std::string(1 << 20, ' '), 16384)); });
    bool closed = false;
    const std::string reply = ReadUntilClosed(fd, std::chrono::milliseconds(20000), &closed);
    ::shutdown(fd, SHUT_RDWR);
    sender.join();
    ::close(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.1 413", 0), 0u) << path << ": " << reply.substr(0, 200);
  }
  // A chunked scenario within the limit flies like any other.
  {
    const int fd = ConnectTo(running.port());
    ASSERT_GE(fd, 0);
    const std::string keep_closed = "POST /v1/missions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                                    "Connection: close\r\nTransfer-Encoding: chunked\r\n\r\n";
    SendAll(fd, keep_closed + Chunked(QuickScenario(), 100));
    const std::string reply = ReadUntilClosed(fd, std::chrono::milliseconds(60000));
    ::close(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.1 200", 0), 0u) << reply.substr(0, 300);
  }
}

// The real binary: `ecaso serve` with a long mission in flight gets SIGTERM.
TEST(ServeProcessTest, SigtermDuringALongMissionAnswersItAndExitsZero) {
  int log_pipe[2];
  ASSERT_EQ(::pipe(log_pipe), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, log_pipe[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, log_pipe[0]);
  std::vector<std::string> args = {ECASO_BINARY, "serve", "--port", "0", "--session-store", "none", "--mission-workers", "1",
                                   "--shutdown-grace", "0.5", "--kill-grace", "1", "--no-access-log"};
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  pid_t server = -1;
  ASSERT_EQ(::posix_spawn(&server, ECASO_BINARY, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(log_pipe[1]);
  struct Reaper {
    pid_t pid;
    ~Reaper() {
      if (pid > 0 && ::waitpid(pid, nullptr, WNOHANG) == 0) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, 0);
      }
    }
  } reaper{server};

  // "ecaso serve: listening on http://127.0.0.1:PORT"
  std::string log;
  int port = -1;
  const std::regex listening("listening on http://[^:]+:([0-9]+)");
  const auto give_up = Clock::now() + std::chrono::seconds(30);
  while (port < 0 && Clock::now() < give_up) {
    pollfd ready{log_pipe[0], POLLIN, 0};
    if (::poll(&ready, 1, 100) <= 0) continue;
    char buffer[512];
    const ssize_t n = ::read(log_pipe[0], buffer, sizeof buffer);
    if (n <= 0) break;
    log.append(buffer, static_cast<std::size_t>(n));
    std::smatch match;
    if (std::regex_search(log, match, listening)) port = std::stoi(match[1]);
  }
  ASSERT_GT(port, 0) << log;

  auto in_flight = std::async(std::launch::async, [port] {
    httplib::Client client("127.0.0.1", port);
    client.set_read_timeout(60, 0);
    return client.Post("/v1/missions", LongStepScenario(), "application/json");
  });
  ASSERT_TRUE(WaitForMetricsLine(port, "ecaso_missions_running 1"));
  ASSERT_EQ(::kill(server, SIGTERM), 0);

  // The drain deadline is 0.5 + 1 s; 30 s bounds the wait without making a speed claim.
  ASSERT_EQ(in_flight.wait_for(std::chrono::seconds(30)), std::future_status::ready);
  const auto answer = in_flight.get();
  ASSERT_TRUE(answer) << "the request in flight must get a response";
  if (answer->status == 200) {
    EXPECT_EQ(Json::parse(answer->body)["status"], "timeout") << "cut short at a step boundary";
  } else {
    const Json problem = ProblemOf(answer, 503);
    EXPECT_EQ(problem.value("type", ""), "urn:ecaso:problem:shutting-down");
  }
  int status = -1;
  pid_t reaped = 0;
  for (int i = 0; i < 300 && reaped == 0; ++i) {
    reaped = ::waitpid(server, &status, WNOHANG);
    if (reaped == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(reaped, server) << "the server must exit after the drain";
  reaper.pid = -1;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  ::close(log_pipe[0]);
}

}  // namespace
}  // namespace ecaso::http
