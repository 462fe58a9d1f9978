// The HTTP service in process: a real server on an ephemeral port, real sockets, httplib's client.
#include "ecaso/chance.h"
#include "ecaso/mission.h"
#include "http_guarded_server.h"
#include "http_mission_queue.h"
#include "base64.h"
#include "content_negotiation.h"
#include "json_body.h"
#include "mission_query.h"
#include "safety_distance_request.h"
#include "http_service.h"
#include "loopback_socket.h"
#include "shell.h"
#include "running_service.h"
#include "test_files.h"
#include "json_codec.h"

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <future>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

namespace ecaso::http {
namespace {

using Json = nlohmann::json;
using test::ConnectTo;
using test::ReadExample;
using test::WaitForMetricsLine;
using test::ReadFile;
using test::RunningService;

// Parses a problem document and checks the RFC 9457 members every error must carry.
Json ExpectProblem(const httplib::Result& result, int status) {
  EXPECT_TRUE(result) << "no response";
  if (!result) return Json();
  EXPECT_EQ(result->status, status) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/problem+json");
  const Json problem = Json::parse(result->body, nullptr, false);
  EXPECT_TRUE(problem.is_object()) << result->body;
  if (!problem.is_object()) return Json();
  EXPECT_EQ(problem.value("status", 0), status);
  EXPECT_TRUE(problem.contains("type") && problem["type"].is_string());
  EXPECT_TRUE(problem.contains("title") && problem["title"].is_string());
  EXPECT_TRUE(problem.contains("detail") && problem["detail"].is_string());
  EXPECT_TRUE(problem.contains("errors") && problem["errors"].is_array());
  return problem;
}

std::vector<std::string> ErrorPaths(const Json& problem) {
  std::vector<std::string> paths;
  if (problem.contains("errors"))
    for (const auto& error : problem["errors"]) paths.push_back(error.value("path", ""));
  return paths;
}

bool Contains(const std::vector<std::string>& haystack, const std::string& needle) {
  return std::find(haystack.begin(), haystack.end(), needle) != haystack.end();
}

// An example with a per-step wall-clock guard far above any step's solve time, so only the
// deterministic node and iteration budgets act and the result cannot depend on machine load.
std::string DeterministicExample(const std::string& name) {
  Json scenario = Json::parse(ReadExample(name));
  scenario["planner"]["step_time_limit"] = 30.0;
  return scenario.dump();
}

// The only fields that may differ between two runs of one scenario and seed.
Json WithoutWallClock(Json result) {
  for (const char* key : {"total_ms", "p50_ms", "max_ms"}) result["metrics"]["solver"].erase(key);
  return result;
}

// Sixteen UAVs on a 40 m circle flying to their antipodes under miqp with Bonmin: seconds of
// solver work, long enough to still be flying while a test probes the service.
std::string SlowScenario() {
  Json scenario = Json::parse(ReadExample("circle-16.json"));
  scenario["planner"]["method"] = "miqp";
  scenario["planner"]["miqp_solver"] = "bonmin";
  scenario["max_steps"] = 20000;
  return scenario.dump();
}

TEST(HttpServiceTest, BindsAnEphemeralPortAndAnswersHealth) {
  RunningService running({});
  ASSERT_GT(running.port(), 0);
  auto client = running.Client();
  const auto result = client.Get("/v1/health");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 200);
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/json");
  const Json body = Json::parse(result->body);
  EXPECT_EQ(body, (Json{{"status", "ok"}, {"version", ECASO_VERSION}}));
}

TEST(HttpServiceTest, TwoServicesGetDifferentPorts) {
  RunningService first({});
  RunningService second({});
  ASSERT_GT(first.port(), 0);
  ASSERT_GT(second.port(), 0);
  EXPECT_NE(first.port(), second.port());
}

std::string Lowercase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

TEST(HttpServiceTest, ASecondServerOnATakenPortFailsNamingThePort) {
  ServeConfig config;
  config.mission_workers = 1;
  RunningService first(config);
  ASSERT_GT(first.port(), 0);
  const std::string port = std::to_string(first.port());

  config.port = first.port();
  config.worker_executable = ECASO_BINARY;
  config.access_log = false;
  HttpService second(config);
  EXPECT_EQ(second.Bind(), -1) << "a port another server listens on must be refused";
  EXPECT_NE(second.bind_error().find("127.0.0.1:" + port), std::string::npos) << second.bind_error();
  EXPECT_NE(Lowercase(second.bind_error()).find("address already in use"), std::string::npos) << second.bind_error();

  // The binary exits non-zero with that message instead of saying it listens (`timeout` bounds
  // the wait if it did listen).
  const test::ShellOutcome outcome =
      test::RunShell("timeout 20 " + test::EcasoBinary() + " serve --session-store none --mission-workers 1 --no-access-log --port " +
                     port + " 2>&1");
  EXPECT_EQ(outcome.exit_code, 1) << outcome.output;
  EXPECT_NE(Lowercase(outcome.output).find("address already in use"), std::string::npos) << outcome.output;
  EXPECT_NE(outcome.output.find(":" + port), std::string::npos) << outcome.output;
  EXPECT_EQ(outcome.output.find("listening"), std::string::npos) << outcome.output;
  // The first server still answers.
  const auto health = first.Client().Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(HttpServiceTest, MissionBodyIsTheCliDocumentApartFromWallClock) {
  RunningService running({});
  const std::string scenario_text = DeterministicExample("two-uav-head-on.json");
  auto client = running.Client();
  const auto result = client.Post("/v1/missions", scenario_text, "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/json");

  const auto parsed = json::ParseScenarioText(scenario_text);
  ASSERT_TRUE(parsed.scenario);
  const std::string direct = json::Dump(json::ResultToJson(RunMission(*parsed.scenario), *parsed.scenario));
  EXPECT_EQ(WithoutWallClock(Json::parse(result->body)).dump(), WithoutWallClock(Json::parse(direct)).dump());
  // Same layout too: only the three timing numbers may change the text.
  const std::regex timing("\"(total_ms|p50_ms|max_ms)\": [0-9.eE+-]+");
  EXPECT_EQ(std::regex_replace(result->body, timing, "\"$1\": 0"), std::regex_replace(direct, timing, "\"$1\": 0"));
}

TEST(HttpServiceTest, MatchesTheEcasoRunBinaryByteForByte) {
  RunningService running({});
  const std::string scenario_path = ::testing::TempDir() + "http_server_test_head_on.json";
  std::ofstream(scenario_path) << DeterministicExample("two-uav-head-on.json");
  const std::string output_path = ::testing::TempDir() + "http_server_test_run_output.json";
  const std::string command = std::string("\"") + ECASO_BINARY + "\" run \"" + scenario_path + "\" -o \"" +
                              output_path + "\" > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const std::string cli_text = ReadFile(output_path);
  std::remove(output_path.c_str());
  const std::string scenario_text = ReadFile(scenario_path);
  std::remove(scenario_path.c_str());

  auto client = running.Client();
  const auto result = client.Post("/v1/missions", scenario_text, "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200);
  const std::regex timing("\"(total_ms|p50_ms|max_ms)\": [0-9.eE+-]+");
  EXPECT_EQ(std::regex_replace(result->body, timing, "\"$1\": 0"), std::regex_replace(cli_text, timing, "\"$1\": 0"));
}

// Two mission workers put two missions' solves in one process at once: the engine's solver lock
// must keep Ipopt and Bonmin from crashing, and a seeded mission must not notice the other.
TEST(HttpServiceTest, EightConcurrentMissionsAllSucceedWithIdenticalResults) {
  ServeConfig config;
  config.mission_workers = 2;
  config.queue_capacity = 8;
  config.threads = 16;
  RunningService running(config);
  const std::string scenario_text = DeterministicExample("two-uav-head-on.json");

  constexpr int kClients = 8;
  std::vector<std::future<std::pair<int, std::string>>> replies;
  std::atomic<int> ready{0};
  for (int i = 0; i < kClients; ++i) {
    replies.push_back(std::async(std::launch::async, [&] {
      auto client = running.Client();
      ++ready;
      while (ready < kClients) std::this_thread::yield();  // release all at once
      const auto result = client.Post("/v1/missions", scenario_text, "application/json");
      return result ? std::make_pair(result->status, result->body) : std::make_pair(0, std::string());
    }));
  }
  std::string first;
  for (auto& reply : replies) {
    const auto [status, body] = reply.get();
    ASSERT_EQ(status, 200) << body;
    const std::string comparable = WithoutWallClock(Json::parse(body)).dump();
    if (first.empty()) first = comparable;
    // Concurrency must not change a seeded mission: every client gets the same flight.
    EXPECT_EQ(comparable, first);
  }
  EXPECT_EQ(Json::parse(first)["status"], "completed");
  auto client = running.Client();
  const auto health = client.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(HttpServiceTest, FullQueueAnswers503WithRetryAfterWhileHealthStaysUp) {
  ServeConfig config;
  config.mission_workers = 1;
  config.queue_capacity = 1;
  config.mission_timeout_s = 3.0;
  config.kill_grace_s = 600.0;  // pins the between-steps timeout: a slow step under load must not turn into a 504
  RunningService running(config);
  const std::string slow = SlowScenario();

  auto first = std::async(std::launch::async, [&] {
    auto client = running.Client();
    const auto result = client.Post("/v1/missions", slow, "application/json");
    return result ? result->status : 0;
  });
  // Wait until the first mission is flying, as the service itself reports it.
  auto probe = running.Client();
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_running 1"));

  const auto rejected = probe.Post("/v1/missions", slow, "application/json");
  const Json problem = ExpectProblem(rejected, 503);
  ASSERT_TRUE(rejected);
  const std::string retry_after = rejected->get_header_value("Retry-After");
  ASSERT_FALSE(retry_after.empty());
  EXPECT_GE(std::stoi(retry_after), 1);
  EXPECT_LE(std::stoi(retry_after), 120);

  const auto health = probe.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(first.get(), 200);
  const auto metrics = probe.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_NE(metrics->body.find("\necaso_missions_rejected_total 1\n"), std::string::npos) << metrics->body;
}

// Sends a mission request on a raw connection; the caller closes it without reading the answer.
int PostOnRawConnection(int port, const std::string& body) {
  const int sock = ConnectTo(port);
  if (sock < 0) return -1;
  const std::string request = "POST /v1/missions HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                              "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  if (::send(sock, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) {
    ::close(sock);
    return -1;
  }
  return sock;
}

// A client that hangs up must not keep a mission worker busy for nobody: a mission in flight
// is stopped, one still queued is never started, and the next client is served.
TEST(HttpServiceTest, MissionsOfClientsThatHangUpAreDropped) {
  ServeConfig config;
  config.mission_workers = 1;
  config.queue_capacity = 4;
  config.mission_timeout_s = 600.0;
  RunningService running(config);

  const int flying = PostOnRawConnection(running.port(), SlowScenario());
  ASSERT_GE(flying, 0);
  const bool started = WaitForMetricsLine(running.port(), "ecaso_missions_running 1");
  ::close(flying);
  ASSERT_TRUE(started);
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_mission_worker_replacements_total{reason=\"abandoned\"} 1"));
  EXPECT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_abandoned_total 1"));

  // Queued behind a wanted mission, then the client leaves: it is never started.
  const int blocker = PostOnRawConnection(running.port(), SlowScenario());
  ASSERT_GE(blocker, 0);
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_running 1"));
  const int queued = PostOnRawConnection(running.port(), SlowScenario());
  ASSERT_GE(queued, 0);
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_queued 1"));
  ::close(queued);
  ::close(blocker);
  EXPECT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_abandoned_total 3"));
  // Only the flying ones cost a worker.
  EXPECT_TRUE(WaitForMetricsLine(running.port(), "ecaso_mission_worker_replacements_total{reason=\"abandoned\"} 2"));

  auto client = running.Client();
  const auto after = client.Post("/v1/missions", ReadExample("two-uav-head-on.json"), "application/json");
  ASSERT_TRUE(after);
  EXPECT_EQ(after->status, 200);
}

// The Keep-Alive header must not promise more idle time than the server allows: clients (Node's
// undici, for one) reuse a connection until the advertised timeout, and a POST written on a
// connection the server has already closed is lost.
TEST(HttpServiceTest, AdvertisedKeepAliveIsTheConfiguredOne) {
  for (const int seconds : {2, 7}) {
    ServeConfig config;
    config.keep_alive_timeout_s = seconds;
    RunningService running(config);
    auto client = running.Client();
    client.set_keep_alive(true);
    const auto result = client.Get("/v1/health");
    ASSERT_TRUE(result);
    EXPECT_EQ(result->get_header_value("Keep-Alive"), "timeout=" + std::to_string(seconds) + ", max=1000");
  }
}

// httplib writes a response's headers and its body in two sends. Under Nagle the body waits for
// the ACK of the headers, which the client delays (40 ms on Linux) on every request after a
// kept-open connection's first: each accepted connection must have Nagle off.
TEST(HttpServiceTest, KeptOpenConnectionsSendWithoutNagle) {
  GuardedServer server(ConnectionLimits{});
  server.Get("/nodelay", [](const httplib::Request&, httplib::Response& response) {
    int on = 0;
    socklen_t length = sizeof on;
    const bool read = ::getsockopt(GuardedServer::CurrentSocket(), IPPROTO_TCP, TCP_NODELAY, &on, &length) == 0;
    response.set_content(!read ? "unknown" : on ? "on" : "off", "text/plain");
  });
  std::string error;
  const int port = server.BindAndListen("127.0.0.1", 0, 16, error);
  ASSERT_GT(port, 0) << error;
  std::thread serving([&] { server.listen_after_bind(); });
  httplib::Client client("127.0.0.1", port);
  client.set_keep_alive(true);
  for (int request = 0; request < 2; ++request) {
    const auto result = client.Get("/nodelay");
    ASSERT_TRUE(result);
    EXPECT_EQ(result->body, "on") << "request " << request << " of one connection";
  }
  server.stop();
  serving.join();
}

TEST(HttpServiceTest, WallTimeBudgetGives200WithStatusTimeout) {
  ServeConfig config;
  config.mission_timeout_s = 0.3;
  config.kill_grace_s = 60.0;  // the step in flight at the deadline always ends: the between-steps check answers
  RunningService running(config);
  auto client = running.Client();
  const auto started = std::chrono::steady_clock::now();
  const auto result = client.Post("/v1/missions", SlowScenario(), "application/json");
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const Json body = Json::parse(result->body);
  EXPECT_EQ(body["status"], "timeout");
  EXPECT_GT(body["steps"].get<int>(), 0);  // it carries what was flown
  EXPECT_LT(elapsed_s, 10.0);
}

TEST(HttpServiceTest, GracefulStopFinishesTheMissionInFlight) {
  ServeConfig config;
  config.shutdown_grace_s = 0.2;
  config.kill_grace_s = 60.0;  // the worker always reaches its step boundary: answered 200 "timeout"
  RunningService running(config);
  auto in_flight = std::async(std::launch::async, [&] {
    auto client = running.Client();
    const auto result = client.Post("/v1/missions", SlowScenario(), "application/json");
    return result ? std::make_pair(result->status, result->body) : std::make_pair(0, std::string());
  });
  ASSERT_TRUE(WaitForMetricsLine(running.port(), "ecaso_missions_running 1"));

  const auto stop_started = std::chrono::steady_clock::now();
  running.StopAndJoin();
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - stop_started).count();
  EXPECT_TRUE(running.served());
  const auto [status, body] = in_flight.get();
  ASSERT_EQ(status, 200) << "the request in flight must be answered: " << body;
  EXPECT_EQ(Json::parse(body)["status"], "timeout");
  EXPECT_LT(stop_s, 5.0);

  // No longer accepting.
  httplib::Client late("127.0.0.1", running.port());
  late.set_connection_timeout(1, 0);
  EXPECT_FALSE(late.Get("/v1/health"));
}

TEST(HttpServiceTest, StopBeforeRunReturnsAtOnce) {
  HttpService service([] {
    ServeConfig config;
    config.port = 0;
    return config;
  }());
  ASSERT_GT(service.Bind(), 0);
  service.Stop();
  EXPECT_TRUE(service.Run());
}

TEST(HttpServiceTest, SafetyDistanceMatchesClosedFormAndEngine) {
  RunningService running({});
  auto client = running.Client();
  const auto result = client.Post("/v1/safety-distance", R"({"epsilon": 0.01, "sigma": [1.0, 1.0], "d_th": 1.0})",
                                  "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const Json body = Json::parse(result->body);
  const double sigma_rel = std::sqrt(2.0);
  EXPECT_NEAR(body["sigma_rel"].get<double>(), sigma_rel, 1e-15);
  // With the means together |z|^2 / s^2 is chi-square with 2 dof: P = 1 - exp(-D^2 / (2 s^2)).
  EXPECT_NEAR(body["p_at_zero"].get<double>(), 1.0 - std::exp(-1.0 / (2.0 * 2.0)), 1e-12);
  EXPECT_TRUE(body["has_root"].get<bool>());
  const double lambda = body["lambda"].get<double>();
  // At lambda the collision probability is epsilon, by the engine's own law.
  EXPECT_NEAR(CollisionProbability(lambda, sigma_rel, 1.0), 0.01, 1e-9);

  const auto single = client.Post("/v1/safety-distance", R"({"epsilon": 0.01, "sigma": 1.0, "d_th": 1.0})",
                                  "application/json");
  ASSERT_TRUE(single);
  EXPECT_EQ(Json::parse(single->body), body) << "one sigma means both UAVs have it";

  const auto no_root = client.Post("/v1/safety-distance", R"({"epsilon": 0.5, "sigma": 1.0, "d_th": 1.0})",
                                   "application/json");
  ASSERT_TRUE(no_root);
  const Json no_root_body = Json::parse(no_root->body);
  EXPECT_FALSE(no_root_body["has_root"].get<bool>());
  EXPECT_EQ(no_root_body["lambda"].get<double>(), 0.0);
}

TEST(HttpServiceTest, ErrorsAreProblemDocumentsNamingEveryField) {
  ServeConfig config;
  config.max_body_bytes = 4096;
  config.max_uavs = 4;
  RunningService running(config);
  auto client = running.Client();

  const Json malformed = ExpectProblem(client.Post("/v1/missions", R"({"uavs": [)", "application/json"), 400);
  EXPECT_EQ(ErrorPaths(malformed), std::vector<std::string>{"uavs[0]"}) << "where the missing element belongs";

  const Json overflow = ExpectProblem(
      client.Post("/v1/missions", R"({"uavs": [{"id": "A", "start": [0, 0], "target": [1, 1], "sigma": 1e999}]})",
                  "application/json"),
      422);
  EXPECT_EQ(ErrorPaths(overflow), std::vector<std::string>{"uavs[0].sigma"});

  const Json invalid = ExpectProblem(client.Post("/v1/missions",
                                                 R"({"epsilon": 1, "bogus": 3, "uavs": [
      {"id": "A", "start": [0, 0], "target": [10, 0], "sigma": -1},
      {"id": "A", "start": [5, 0], "target": [5, 5], "radius": 0}]})",
                                                 "application/json"),
                                     422);
  const auto paths = ErrorPaths(invalid);
  for (const char* expected : {"epsilon", "bogus", "uavs[0].sigma", "uavs[1].id", "uavs[1].radius"})
    EXPECT_TRUE(Contains(paths, expected)) << expected << " missing from " << invalid.dump();

  Json too_many = Json::parse(ReadExample("paper-8uav.json"));
  EXPECT_TRUE(Contains(ErrorPaths(ExpectProblem(client.Post("/v1/missions", too_many.dump(), "application/json"), 422)),
                       "uavs"));

  const Json wrong_type = ExpectProblem(client.Post("/v1/missions", "{}", "text/plain"), 415);
  EXPECT_EQ(ErrorPaths(wrong_type), std::vector<std::string>{"Content-Type"});

  ExpectProblem(client.Post("/v1/missions", std::string(5000, ' '), "application/json"), 413);
  ExpectProblem(client.Get("/v1/nothing-here"), 404);

  const auto not_allowed = client.Get("/v1/missions");
  ExpectProblem(not_allowed, 405);
  ASSERT_TRUE(not_allowed);
  EXPECT_EQ(not_allowed->get_header_value("Allow"), "POST");

  const Json bad_query = ExpectProblem(
      client.Post("/v1/missions?include=video&width=0&colour=red", ReadExample("two-uav-head-on.json"), "application/json"),
      422);
  for (const char* expected : {"include", "width", "colour"})
    EXPECT_TRUE(Contains(ErrorPaths(bad_query), expected)) << bad_query.dump();

  const Json safety = ExpectProblem(
      client.Post("/v1/safety-distance", R"({"epsilon": 0, "sigma": [1, -2], "extra": true})", "application/json"), 422);
  for (const char* expected : {"epsilon", "sigma[1]", "d_th", "extra"})
    EXPECT_TRUE(Contains(ErrorPaths(safety), expected)) << safety.dump();

  const auto health = client.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(HttpServiceTest, MetricsCountRequestsByRouteAndStatus) {
  RunningService running({});
  auto client = running.Client();
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(client.Get("/v1/health"));
  ASSERT_TRUE(client.Get("/nope"));
  ASSERT_TRUE(client.Post("/v1/missions", ReadExample("two-uav-head-on.json"), "application/json"));
  const auto metrics = client.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const std::string& text = metrics->body;
  EXPECT_NE(text.find("ecaso_http_requests_total{route=\"/v1/health\",method=\"GET\",status=\"200\"} 3\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("ecaso_http_requests_total{route=\"unmatched\",method=\"GET\",status=\"404\"} 1\n"),
            std::string::npos);
  EXPECT_NE(text.find("ecaso_http_request_duration_seconds_count{route=\"/v1/health\"} 3\n"), std::string::npos);
  EXPECT_NE(text.find("ecaso_http_request_duration_seconds_bucket{route=\"/v1/health\",le=\"+Inf\"} 3\n"),
            std::string::npos);
  EXPECT_NE(text.find("ecaso_missions_total{status=\"completed\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# TYPE ecaso_solver_seconds_total counter\n"), std::string::npos);
  EXPECT_NE(text.find("\necaso_solver_failures_total "), std::string::npos);
}

TEST(HttpServiceTest, PngOnAcceptAndBase64OnInclude) {
  RunningService running({});
  auto client = running.Client();
  const httplib::Headers accept_png = {{"Accept", "image/png"}};
  const auto png = client.Post("/v1/missions?width=320&height=200", accept_png, ReadExample("two-uav-head-on.json"),
                               "application/json");
  ASSERT_TRUE(png);
  ASSERT_EQ(png->status, 200) << png->body;
  EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
  ASSERT_GE(png->body.size(), 24u);
  EXPECT_EQ(png->body.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // IHDR: big-endian width then height at bytes 16..23.
  const auto be32 = [&](std::size_t at) {
    const auto* b = reinterpret_cast<const unsigned char*>(png->body.data() + at);
    return (b[0] << 24) | (b[1] << 16) | (b[2] << 8) | b[3];
  };
  EXPECT_EQ(be32(16), 320);
  EXPECT_EQ(be32(20), 200);

  const auto with_image = client.Post("/v1/missions?include=image&width=320&height=200",
                                      ReadExample("two-uav-head-on.json"), "application/json");
  ASSERT_TRUE(with_image);
  ASSERT_EQ(with_image->status, 200);
  const Json body = Json::parse(with_image->body);
  const std::vector<unsigned char> bytes(png->body.begin(), png->body.end());
  EXPECT_EQ(body["image_png_base64"].get<std::string>(), Base64Encode(bytes)) << "same picture, same bytes";
}

TEST(HttpServiceTest, GifAndReplayPageOnAcceptAndRenderOptionsNamedIn422) {
  RunningService running({});
  auto client = running.Client();
  const std::string text = ReadExample("two-uav-head-on.json");
  const auto gif = client.Post("/v1/missions?width=96&height=64&frames=5", {{"Accept", "image/gif"}}, text,
                               "application/json");
  ASSERT_TRUE(gif);
  ASSERT_EQ(gif->status, 200) << gif->body;
  EXPECT_EQ(gif->get_header_value("Content-Type"), "image/gif");
  ASSERT_GE(gif->body.size(), 10u);
  EXPECT_EQ(gif->body.substr(0, 6), "GIF89a");
  // The logical screen: little-endian width then height at bytes 6..9.
  const auto le16 = [&](std::size_t at) {
    const auto* b = reinterpret_cast<const unsigned char*>(gif->body.data() + at);
    return b[0] | (b[1] << 8);
  };
  EXPECT_EQ(le16(6), 96);
  EXPECT_EQ(le16(8), 64);

  const auto html = client.Post("/v1/missions", {{"Accept", "text/html"}}, text, "application/json");
  ASSERT_TRUE(html);
  ASSERT_EQ(html->status, 200) << html->body;
  EXPECT_EQ(html->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(html->body.rfind("<!DOCTYPE html>", 0), 0u);

  const std::pair<std::string, std::string> bad[] = {
      {"/v1/missions?view=map", "view"},        {"/v1/missions?window=4,1", "window"},
      {"/v1/missions?focus=nobody", "focus"},   {"/v1/missions?view=detail&focus=A", "focus"},
      {"/v1/missions?frames=0", "frames"},      {"/v1/missions?width=3000", "width"}};
  for (const auto& [target, field] : bad) {
    const auto response = client.Post(target, {{"Accept", "image/gif"}}, text, "application/json");
    ASSERT_TRUE(response) << target;
    EXPECT_EQ(response->status, 422) << target << ": " << response->body;
    EXPECT_TRUE(Contains(ErrorPaths(Json::parse(response->body)), field)) << target << ": " << response->body;
  }
}

TEST(HttpServiceTest, GifWithoutFramesFitsTheResponseCapAndExplicitFramesAreNamed) {
  // 600 frames of 96 x 64 at 12 bits a pixel are over 4 MB in the worst case, so a 2 MB cap
  // lowers the default frame count and refuses an explicit one.
  ServeConfig config;
  config.max_response_bytes = 2'000'000;
  RunningService running(config);
  auto client = running.Client();
  const std::string text = ReadExample("two-uav-head-on.json");
  const auto fitted = client.Post("/v1/missions?width=96&height=64", {{"Accept", "image/gif"}}, text,
                                  "application/json");
  ASSERT_TRUE(fitted);
  ASSERT_EQ(fitted->status, 200) << fitted->body;
  EXPECT_EQ(fitted->body.substr(0, 6), "GIF89a");
  EXPECT_LE(fitted->body.size(), config.max_response_bytes);
  const auto explicit_frames = client.Post("/v1/missions?width=96&height=64&frames=600", {{"Accept", "image/gif"}},
                                           text, "application/json");
  ASSERT_TRUE(explicit_frames);
  EXPECT_EQ(explicit_frames->status, 422) << explicit_frames->body;
  EXPECT_TRUE(Contains(ErrorPaths(Json::parse(explicit_frames->body)), "frames")) << explicit_frames->body;
}

TEST(HttpServiceTest, GeodeticScenarioPngIsRenderedAsGeodetic) {
  RunningService running({});
  auto client = running.Client();
  const std::string text = ReadExample("geodetic-8uav.json");
  const auto png = client.Post("/v1/missions?width=320&height=240", {{"Accept", "image/png"}}, text, "application/json");
  ASSERT_TRUE(png);
  ASSERT_EQ(png->status, 200) << png->body;
  // The same mission flown and drawn here: only the geodetic picture (north arrow) matches.
  const json::ScenarioParse parse = json::ParseScenarioText(text);
  ASSERT_TRUE(parse.scenario && parse.frame);
  MissionControl control;
  control.keep_trajectories = true;
  const MissionResult result = RunMission(*parse.scenario, control);
  render::RenderOptions options;
  options.width = 320;
  options.height = 240;
  const auto as_string = [](const std::vector<unsigned char>& bytes) { return std::string(bytes.begin(), bytes.end()); };
  EXPECT_NE(png->body, as_string(render::RenderMissionPng(*parse.scenario, result, options)));
  options.geodetic = true;
  EXPECT_EQ(png->body, as_string(render::RenderMissionPng(*parse.scenario, result, options)));
}

TEST(HttpRequestsTest, Base64MatchesRfc4648Vectors) {
  const auto encode = [](const std::string& text) {
    return Base64Encode(std::vector<unsigned char>(text.begin(), text.end()));
  };
  EXPECT_EQ(encode(""), "");
  EXPECT_EQ(encode("f"), "Zg==");
  EXPECT_EQ(encode("fo"), "Zm8=");
  EXPECT_EQ(encode("foo"), "Zm9v");
  EXPECT_EQ(encode("foob"), "Zm9vYg==");
  EXPECT_EQ(encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64Encode({0xff, 0xfe, 0x00}), "//4A");
}

// RFC 9112, 6.3: a body length two parsers could read differently is refused (400), never
// guessed; a length over the limit is refused (413) before the body is read.
TEST(HttpRequestsTest, AmbiguousBodyLengthsAre400) {
  ServeConfig config;
  config.mission_workers = 1;
  config.max_body_bytes = 4096;
  config.worker_executable = ECASO_BINARY;
  config.access_log = false;
  HttpService service(config);
  const std::string head = "POST /v1/safety-distance HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n";
  const std::string body = R"({"epsilon": 0.01, "sigma": 1, "d_th": 1})";
  const std::string length = std::to_string(body.size());
  const auto status_of = [&](const std::string& headers) {
    const std::string response = service.ProcessRawRequest(head + headers + "\r\n" + body);
    return response.size() >= 12 ? std::stoi(response.substr(9, 3)) : -1;
  };
  EXPECT_EQ(status_of("Content-Length: " + length + "\r\n"), 200);
  EXPECT_EQ(status_of("Content-Length: " + length + "\r\nContent-Length: " + length + "\r\n"), 200) << "copies agree";
  EXPECT_EQ(status_of("Content-Length: " + length + ", " + length + "\r\n"), 200) << "a list of one value";
  EXPECT_EQ(status_of("Content-Length: " + length + "\r\nContent-Length: 2\r\n"), 400);
  EXPECT_EQ(status_of("Content-Length: 2\r\nContent-Length: " + length + "\r\n"), 400);
  EXPECT_EQ(status_of("Content-Length: " + length + ", 7\r\n"), 400);
  EXPECT_EQ(status_of("Content-Length: " + length + "\r\nTransfer-Encoding: chunked\r\n"), 400);
  EXPECT_EQ(status_of("Content-Length: -1\r\n"), 400);
  EXPECT_EQ(status_of("Content-Length: 4x\r\n"), 400);
  EXPECT_EQ(status_of("Content-Length: 99999999999999999999999\r\n"), 413);
  EXPECT_EQ(status_of("Content-Length: 4097\r\n"), 413);

  const std::string response =
      service.ProcessRawRequest(head + "Content-Length: " + length + "\r\nContent-Length: 2\r\n\r\n" + body);
  const std::size_t body_at = response.find("\r\n\r\n");
  ASSERT_NE(body_at, std::string::npos) << response;
  const Json problem = Json::parse(response.substr(body_at + 4), nullptr, false);
  ASSERT_TRUE(problem.is_object()) << response;
  EXPECT_EQ(problem.value("type", ""), "urn:ecaso:problem:malformed-request");
  EXPECT_EQ(ErrorPaths(problem), std::vector<std::string>{"Content-Length"}) << problem.dump();
  EXPECT_NE(response.find("Connection: close"), std::string::npos) << "the body left unread ends the connection";
}

TEST(HttpRequestsTest, AcceptNegotiation) {
  EXPECT_EQ(NegotiateMissionRepresentation(""), MissionRepresentation::kJson);
  EXPECT_EQ(NegotiateMissionRepresentation("*/*"), MissionRepresentation::kJson);
  EXPECT_EQ(NegotiateMissionRepresentation("image/png"), MissionRepresentation::kPng);
  EXPECT_EQ(NegotiateMissionRepresentation("image/*"), MissionRepresentation::kPng);
  EXPECT_EQ(NegotiateMissionRepresentation("image/png, */*;q=0.8"), MissionRepresentation::kPng);
  EXPECT_EQ(NegotiateMissionRepresentation("application/json, image/png"), MissionRepresentation::kJson);
  EXPECT_EQ(NegotiateMissionRepresentation("application/json;q=0.5, image/png"), MissionRepresentation::kPng);
  EXPECT_EQ(NegotiateMissionRepresentation("image/png;q=0, */*"), MissionRepresentation::kJson);
  EXPECT_EQ(NegotiateMissionRepresentation("text/html"), MissionRepresentation::kHtml);
  EXPECT_EQ(NegotiateMissionRepresentation("image/gif"), MissionRepresentation::kGif);
  EXPECT_EQ(NegotiateMissionRepresentation("image/gif, image/*"), MissionRepresentation::kGif);
  EXPECT_EQ(NegotiateMissionRepresentation("image/*, text/html;q=0.5"), MissionRepresentation::kPng);
  EXPECT_EQ(NegotiateMissionRepresentation("text/plain"), MissionRepresentation::kNotAcceptable);
  EXPECT_EQ(NegotiateMissionRepresentation("application/json;q=0"), MissionRepresentation::kNotAcceptable);
  EXPECT_EQ(NegotiateMissionRepresentation("application/geo+json"), MissionRepresentation::kGeoJson);
  EXPECT_EQ(NegotiateMissionRepresentation("application/*"), MissionRepresentation::kJson);
  EXPECT_EQ(NegotiateMissionRepresentation("application/geo+json, application/*"), MissionRepresentation::kGeoJson);
  EXPECT_EQ(NegotiateMissionRepresentation("application/json;q=0.5, application/geo+json"), MissionRepresentation::kGeoJson);
  EXPECT_EQ(NegotiateMissionRepresentation("application/geo+json, application/json"), MissionRepresentation::kJson);
}

TEST(HttpRequestsTest, JsonMediaTypes) {
  EXPECT_TRUE(IsJsonMediaType("application/json"));
  EXPECT_TRUE(IsJsonMediaType("Application/JSON; charset=utf-8"));
  EXPECT_TRUE(IsJsonMediaType("application/vnd.ecaso+json"));
  EXPECT_FALSE(IsJsonMediaType(""));
  EXPECT_FALSE(IsJsonMediaType("text/plain"));
  EXPECT_FALSE(IsJsonMediaType("application/jsonx"));
  EXPECT_FALSE(IsJsonMediaType("application/+json"));
}

TEST(HttpRequestsTest, JsonBodyErrorsNameWhereTheyHappened) {
  const JsonBody overflow = ParseJsonBody(R"({"uavs": [{"id": "A"}, {"id": "B", "start": [0, -1e999]}]})");
  ASSERT_FALSE(overflow.document);
  EXPECT_EQ(overflow.status, 422);
  ASSERT_EQ(overflow.errors.size(), 1u);
  EXPECT_EQ(overflow.errors[0].path, "uavs[1].start[1]");

  const JsonBody truncated = ParseJsonBody(R"({"planner": {"method": )");
  ASSERT_FALSE(truncated.document);
  EXPECT_EQ(truncated.status, 400);
  EXPECT_EQ(truncated.errors[0].path, "planner.method");
  EXPECT_EQ(truncated.errors[0].message.find("[json.exception"), std::string::npos);

  EXPECT_EQ(ParseJsonBody("NaN").status, 400);
  EXPECT_EQ(ParseJsonBody("").status, 400);
  EXPECT_TRUE(ParseJsonBody(R"({"a": [1, 2, {"b": null}]})").document);
}

TEST(HttpRequestsTest, SafetyDistanceRequestValidation) {
  const auto ok = ParseSafetyDistanceRequest(Json::parse(R"({"epsilon": 0.01, "sigma": [1, 2], "d_th": 1})"));
  ASSERT_TRUE(ok.request);
  EXPECT_DOUBLE_EQ(ok.request->SigmaRel(), std::sqrt(5.0));

  const auto bad = ParseSafetyDistanceRequest(Json::parse(R"({"epsilon": 1, "sigma": [1, 2, 3], "d_th": "1"})"));
  EXPECT_FALSE(bad.request);
  std::vector<std::string> paths;
  for (const auto& e : bad.errors) paths.push_back(e.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"epsilon", "sigma", "d_th"}));

  EXPECT_FALSE(ParseSafetyDistanceRequest(Json::parse("[]")).request);
  EXPECT_FALSE(ParseSafetyDistanceRequest(Json::parse(R"({"epsilon": 0.1, "sigma": 2e6, "d_th": 1})")).request);
}

TEST(HttpRequestsTest, ExtremeSafetyInputsGiveFieldErrorsNotExceptions) {
  for (const auto& [epsilon, sigma, d_th] : std::vector<std::tuple<double, double, double>>{
           {1e-300, 1e-300, 1e6}, {0.999999, 1e6, 1e-300}, {1e-12, 1e-9, 1e6}, {0.5, 1e6, 1e6}}) {
    SafetyDistanceRequest request{epsilon, sigma, sigma, d_th};
    const SafetyDistanceAnswer answer = AnswerSafetyDistance(request);
    if (answer.value) {
      EXPECT_TRUE(std::isfinite(answer.value->lambda));
      EXPECT_GE(answer.value->lambda, 0.0);
    } else {
      ASSERT_FALSE(answer.errors.empty());
      EXPECT_EQ(answer.errors[0].path, "sigma");
    }
  }
}

TEST(HttpRequestsTest, MissionQueryParameters) {
  const auto good = ParseMissionQuery({{"include", "image"}, {"width", "640"}, {"show_gps", "false"}, {"background", "dark"}});
  EXPECT_TRUE(good.errors.empty());
  EXPECT_TRUE(good.query.include_image);
  EXPECT_EQ(good.query.render.width, 640);
  EXPECT_FALSE(good.query.render.show_gps);
  EXPECT_EQ(good.query.render.background, render::Background::kDark);

  const auto bad = ParseMissionQuery({{"width", "-3"}, {"height", "99999"}, {"show_safety", "yes"}, {"w", "1"},
                                      {"include", "image"}, {"include", "image"}});
  std::vector<std::string> paths;
  for (const auto& e : bad.errors) paths.push_back(e.path);
  for (const char* expected : {"width", "height", "show_safety", "w", "include"})
    EXPECT_TRUE(Contains(paths, expected)) << expected;

  const auto fleet = ParseMissionQuery({{"view", "fleet"}, {"focus", "u3"}, {"window", "2.5,40"}, {"frames", "50"}});
  EXPECT_TRUE(fleet.errors.empty());
  EXPECT_EQ(fleet.query.render.view, render::View::kFleet);
  EXPECT_EQ(fleet.query.render.focus, "u3");
  ASSERT_TRUE(fleet.query.render.window);
  EXPECT_EQ((*fleet.query.render.window)[0], 2.5);
  EXPECT_EQ(fleet.query.animation.max_frames, 50);
  const auto wrong = ParseMissionQuery({{"view", "map"}, {"window", "9,3"}, {"focus", ""}, {"frames", "x"}});
  std::vector<std::string> wrong_paths;
  for (const auto& e : wrong.errors) wrong_paths.push_back(e.path);
  for (const char* expected : {"view", "window", "focus", "frames"})
    EXPECT_TRUE(Contains(wrong_paths, expected)) << expected;
  const auto gif = ParseMissionQuery({{"frames", "0"}, {"width", "3000"}});
  std::vector<std::string> gif_paths;
  for (const auto& e : AnimationErrors(gif.query)) gif_paths.push_back(e.path);
  EXPECT_EQ(gif_paths, (std::vector<std::string>{"width", "frames"}));
}

TEST(MissionQueueTest, RefusesBeyondCapacityAndRunsEveryAdmittedJob) {
  std::mutex mutex;
  std::condition_variable changed;
  bool release = false;
  int started = 0;
  std::atomic<int> finished{0};
  MissionQueue queue(1, 2);
  const auto blocking_job = [&](int) -> MissionQueue::Publish {
    {
      std::unique_lock lock(mutex);
      ++started;
      changed.notify_all();
      changed.wait(lock, [&] { return release; });
    }
    return [&] { ++finished; };
  };
  ASSERT_TRUE(queue.TrySubmit(blocking_job));
  ASSERT_TRUE(queue.TrySubmit(blocking_job));  // waits behind the first
  EXPECT_FALSE(queue.TrySubmit(blocking_job)) << "capacity 2 counts running and waiting jobs";
  {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return started == 1; });
    release = true;
  }
  changed.notify_all();
  queue.Shutdown();
  EXPECT_EQ(finished.load(), 2);
  EXPECT_FALSE(queue.TrySubmit(blocking_job)) << "no work after shutdown";
}

TEST(MissionQueueTest, SlotIsFreeBeforeTheResultIsPublished) {
  MissionQueue queue(1, 1);
  std::promise<bool> resubmitted;
  auto outcome = resubmitted.get_future();
  ASSERT_TRUE(queue.TrySubmit([&](int) -> MissionQueue::Publish {
    // A client woken by the publish step submits its next mission straight away.
    return [&] { resubmitted.set_value(queue.TrySubmit([](int) { return MissionQueue::Publish(); })); };
  }));
  EXPECT_TRUE(outcome.get()) << "the finished job's slot must be free when its client hears back";
  queue.Shutdown();
}

TEST(ServeConfigTest, DefaultsAreValidAndEachBadOptionIsNamed) {
  ServeConfig good;
  good.worker_executable = ECASO_BINARY;
  EXPECT_TRUE(ValidateServeConfig(good).empty());
  ServeConfig bad = good;
  bad.port = 70000;
  bad.mission_timeout_s = 0.0;
  bad.threads = 16;
  bad.queue_capacity = 64;  // not below --threads
  bad.max_node_limit = 0;
  const auto errors = ValidateServeConfig(bad);
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_NE(errors[0].find("--port must be in [0, 65535] (got 70000)"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("--max-node-limit"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("--timeout"), std::string::npos) << errors[2];
  EXPECT_NE(errors[3].find("--queue must be less than --threads"), std::string::npos) << errors[3];
  ServeConfig unset = good;
  unset.worker_executable.clear();
  EXPECT_EQ(ValidateServeConfig(unset).size(), 1u) << "a service without a worker binary cannot fly missions";
}

TEST(ServeConfigTest, ObstacleCapsAreNamedWithTheirRanges) {
  ServeConfig config;
  config.worker_executable = ECASO_BINARY;
  EXPECT_EQ(config.max_obstacles, 2000);
  EXPECT_EQ(config.max_obstacle_vertices, 200000);
  config.max_obstacles = -1;
  config.max_obstacle_vertices = 1000001;
  const auto errors = ValidateServeConfig(config);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("--max-obstacles must be in [0, 100000] (got -1)"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("--max-obstacle-vertices must be in [0, 1000000] (got 1000001)"), std::string::npos) << errors[1];
}

}  // namespace
}  // namespace ecaso::http
