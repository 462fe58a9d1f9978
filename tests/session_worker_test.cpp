// Live sessions in worker processes: each session's controller and solvers live in a process of
// its own, so a DELETE racing another session's step cannot touch a solver in use, and a step
// that overruns its time or memory is stopped with its process while the service stays well.
#include "ecaso/scenario.h"
#include "ecaso/scenario_generator.h"
#include "live_session.h"
#include "running_service.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace ecaso {
namespace {

using Json = nlohmann::json;

// This process's children, read from /proc (the service under test runs in it): a worker is the
// child of the thread that spawned it, so every thread's list counts.
std::set<int> Children() {
  std::set<int> out;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream children(task.path() / "children");
    int pid = 0;
    while (children >> pid) out.insert(pid);
  }
  return out;
}

// The children that are not mission workers, once every mission slot has its worker (they start
// in the background, so one may be a child before its slot lists it).
std::set<int> SessionWorkers(test::RunningService& running) {
  for (int attempt = 0; attempt < 3000; ++attempt) {
    const std::vector<int> missions = running.service().WorkerPids();
    std::set<int> out = Children();
    bool all_up = true;
    for (const int pid : missions) all_up = all_up && out.erase(pid) == 1;
    if (all_up) return out;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "the mission workers did not start";
  return {};
}

// VmRSS from /proc/PID/status, bytes.
std::uint64_t ResidentBytes(int pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
  return 0;
}

// The page faults PID has taken: minflt, field 10 of /proc/PID/stat (after the command's ")").
long MinorFaults(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  const std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string field;
  for (int k = 3; k < 10; ++k) fields >> field;
  long faults = -1;
  fields >> faults;
  return faults;
}

// `count` UAVs on a ring of radius `ring` m swapping to the opposite side.
Json Ring(int count, double ring, const std::string& method, double step_time_limit = 0.0) {
  Json uavs = Json::array();
  for (int k = 0; k < count; ++k) {
    const double a = 2.0 * M_PI * k / count;
    uavs.push_back({{"id", "U" + std::to_string(k)}, {"target", {-ring * std::cos(a), -ring * std::sin(a)}}, {"sigma", 0.5}});
  }
  Json planner = {{"method", method}};
  if (step_time_limit > 0.0) planner["step_time_limit"] = step_time_limit;
  return {{"planner", planner}, {"uavs", uavs}};
}

Json RingFixes(int step, int count, double ring, double shrink) {
  Json fixes = Json::array();
  for (int k = 0; k < count; ++k) {
    const double a = 2.0 * M_PI * k / count;
    const double r = ring * (1.0 - shrink * step);
    fixes.push_back({{"id", "U" + std::to_string(k)}, {"position", {r * std::cos(a), r * std::sin(a)}}});
  }
  return {{"step", step}, {"fixes", fixes}};
}

void ExpectHealthy(httplib::Client& client) {
  const auto health = client.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

std::string Create(httplib::Client& client, const Json& document) {
  const auto created = client.Post("/v1/sessions", document.dump(), "application/json");
  EXPECT_TRUE(created);
  if (!created) return {};
  EXPECT_EQ(created->status, 201) << created->body;
  return created->status == 201 ? created->get_header_value("Location") : std::string();
}

TEST(SessionWorkers, EachSessionLivesInItsOwnProcessUntilItIsDeleted) {
  test::RunningService running({});
  ASSERT_GT(running.port(), 0);
  httplib::Client client = running.Client();
  const std::set<int> before = SessionWorkers(running);
  std::vector<std::string> sessions;
  for (int i = 0; i < 3; ++i) sessions.push_back(Create(client, Ring(4, 20.0, "qp")));
  const std::set<int> with_three = SessionWorkers(running);
  EXPECT_EQ(with_three.size(), before.size() + 3);
  for (const int pid : with_three) EXPECT_NE(pid, ::getpid());
  const auto deleted = client.Delete(sessions[1]);
  ASSERT_TRUE(deleted);
  EXPECT_EQ(deleted->status, 204);
  EXPECT_EQ(SessionWorkers(running).size(), before.size() + 2);
  // The others still answer, each from its own worker.
  for (const std::string& s : {sessions[0], sessions[2]}) {
    const auto step = client.Post(s + "/steps", RingFixes(0, 4, 20.0, 0.0).dump(), "application/json");
    ASSERT_TRUE(step);
    EXPECT_EQ(step->status, 200) << step->body;
  }
}

// The race that crashed the service when sessions shared its process: one client steps a crowded
// linearized session while another creates, steps and deletes linearized sessions.
TEST(SessionWorkers, DeletesRacingStepsOfLinearizedSessionsLeaveTheServiceWell) {
  test::RunningService running({});
  ASSERT_GT(running.port(), 0);
  std::atomic<bool> churn_done{false};
  std::atomic<int> churn_failures{0}, churned{0};
  std::thread churn([&] {
    httplib::Client client = running.Client();
    for (int i = 0; i < 12; ++i) {
      const std::string s = Create(client, Ring(8, 12.0, "linearized"));
      if (s.empty()) {
        ++churn_failures;
        continue;
      }
      const auto step = client.Post(s + "/steps", RingFixes(0, 8, 12.0, 0.0).dump(), "application/json");
      if (!step || step->status != 200) ++churn_failures;
      const auto deleted = client.Delete(s);
      if (!deleted || deleted->status != 204) ++churn_failures;
      ++churned;
    }
    churn_done = true;
  });
  httplib::Client client = running.Client();
  const std::string crowded = Create(client, Ring(16, 10.0, "linearized"));
  int steps = 0;
  for (; !crowded.empty() && (!churn_done || steps < 4) && steps < 400; ++steps) {
    const auto step = client.Post(crowded + "/steps", RingFixes(steps, 16, 10.0, 0.01).dump(), "application/json");
    ASSERT_TRUE(step);
    ASSERT_EQ(step->status, 200) << step->body;
  }
  churn.join();
  EXPECT_EQ(churn_failures, 0);
  EXPECT_EQ(churned, 12);
  EXPECT_GE(steps, 4);
  ExpectHealthy(client);
}

// A worker that cannot answer (stopped here, as a runaway solve would be busy) is killed at the
// session's step_time_limit plus --kill-grace; the step is 504 and the session ends.
TEST(SessionWorkers, AStepPastItsTimeLimitIs504AndTheSessionEnds) {
  http::ServeConfig config;
  config.kill_grace_s = 0.1;
  test::RunningService running(config);
  ASSERT_GT(running.port(), 0);
  httplib::Client client = running.Client();
  const std::set<int> before = SessionWorkers(running);
  const std::string s = Create(client, Ring(4, 20.0, "qp", 0.2));
  std::set<int> after = SessionWorkers(running);
  std::vector<int> added;
  std::set_difference(after.begin(), after.end(), before.begin(), before.end(), std::back_inserter(added));
  ASSERT_EQ(added.size(), 1u);
  ASSERT_EQ(::kill(added[0], SIGSTOP), 0);
  const auto step = client.Post(s + "/steps", RingFixes(0, 4, 20.0, 0.0).dump(), "application/json");
  ASSERT_TRUE(step);
  EXPECT_EQ(step->status, 504) << step->body;
  EXPECT_NE(step->body.find("step_time_limit"), std::string::npos) << step->body;
  const auto gone = client.Get(s);
  ASSERT_TRUE(gone);
  EXPECT_EQ(gone->status, 404);
  EXPECT_EQ(SessionWorkers(running), before);  // killed and reaped
  EXPECT_TRUE(test::WaitForMetricsLine(running.port(), "ecaso_sessions_ended_total{reason=\"lost\"} 1"));
  // The service goes on: a new session steps.
  const std::string next = Create(client, Ring(4, 20.0, "qp"));
  const auto stepped = client.Post(next + "/steps", RingFixes(0, 4, 20.0, 0.0).dump(), "application/json");
  ASSERT_TRUE(stepped);
  EXPECT_EQ(stepped->status, 200) << stepped->body;
}

// The memory cap, against the worker's resident size as /proc reports it: a cap below it kills
// the worker at its first call that lasts past one poll (a stopped worker's lasts forever).
TEST(SessionWorkers, AWorkerOverTheMemoryCapIsKilledAnd503) {
  std::uint64_t idle_bytes = 0;
  {
    test::RunningService probe({});
    httplib::Client client = probe.Client();
    const std::set<int> before = SessionWorkers(probe);
    Create(client, Ring(4, 20.0, "qp"));
    for (const int pid : SessionWorkers(probe))
      if (!before.count(pid)) idle_bytes = ResidentBytes(pid);
  }
  ASSERT_GT(idle_bytes, 2u << 20);
  http::ServeConfig config;
  config.max_worker_memory_mib = static_cast<int>(idle_bytes / 2 >> 20);
  test::RunningService running(config);
  ASSERT_GT(running.port(), 0);
  httplib::Client client = running.Client();
  const std::set<int> before = SessionWorkers(running);
  const auto created = client.Post("/v1/sessions", Ring(4, 20.0, "qp").dump(), "application/json");
  ASSERT_TRUE(created);
  std::string location;
  if (created->status == 201) {
    // The create answered within one poll: stop the worker so that the next call must be watched.
    location = created->get_header_value("Location");
    for (const int pid : SessionWorkers(running))
      if (!before.count(pid)) ::kill(pid, SIGSTOP);
    const auto step = client.Post(location + "/steps", RingFixes(0, 4, 20.0, 0.0).dump(), "application/json");
    ASSERT_TRUE(step);
    EXPECT_EQ(step->status, 503) << step->body;
    EXPECT_NE(step->body.find("urn:ecaso:problem:memory-limit"), std::string::npos) << step->body;
    EXPECT_NE(step->body.find("--max-worker-memory"), std::string::npos) << step->body;
  } else {
    EXPECT_EQ(created->status, 503) << created->body;
    EXPECT_NE(created->body.find("urn:ecaso:problem:memory-limit"), std::string::npos) << created->body;
  }
  EXPECT_EQ(SessionWorkers(running), before);
  ExpectHealthy(client);
}

// A fresh worker's first step would touch most of its working memory for the first time, a page
// fault each (the first step's extra time); the worker touches that memory at create instead. The
// answer is the one a session in this process, whose heap was never prepared, gives.
TEST(SessionWorkers, TheFirstStepFindsItsMemoryTouchedAtCreateAndAnswersAsAnUnpreparedSession) {
  // A sanitizer build (GCC or clang) scales the step guards.
  if (ecaso::StepGuardScale() > 1.0)
    GTEST_SKIP() << "the sanitizer's allocator neither keeps nor reuses freed memory as glibc's does";
  GeneratorSettings generator;
  generator.uavs = 100;
  generator.seed = 1;
  const Scenario fleet = GenerateScenario(generator).scenario.value();
  Json uavs = Json::array(), fixes = Json::array();
  for (const UavSpec& u : fleet.uavs) {
    uavs.push_back({{"id", u.id}, {"target", {u.target.x(), u.target.y()}}});
    fixes.push_back({{"id", u.id}, {"position", {u.start.x(), u.start.y()}}});
  }
  const Json create = {{"planner", {{"method", "qp"}}}, {"uavs", uavs}};
  const Json step = {{"step", 0}, {"fixes", fixes}};

  test::RunningService running({});
  ASSERT_GT(running.port(), 0);
  httplib::Client client = running.Client();
  const std::set<int> before = SessionWorkers(running);
  const std::string location = Create(client, create);
  ASSERT_FALSE(location.empty());
  int worker = 0;
  for (const int pid : SessionWorkers(running))
    if (!before.count(pid)) worker = pid;
  ASSERT_GT(worker, 0);
  const long faults_before = MinorFaults(worker);
  const auto answered = client.Post(location + "/steps", step.dump(), "application/json");
  const long faults = MinorFaults(worker) - faults_before;
  ASSERT_TRUE(answered);
  ASSERT_EQ(answered->status, 200) << answered->body;
  // Unprepared, this step takes about 250 faults (a 4 KiB page each); prepared, a handful.
  EXPECT_LT(faults, 40);

  const live::SessionSpecParse spec = live::ParseSessionSpec(create, 256);
  ASSERT_TRUE(spec.spec);
  live::Session unprepared("id", *spec.spec, 256);
  const live::StepAnswer in_process = unprepared.Step(step);
  ASSERT_EQ(in_process.outcome, live::StepOutcome::kAnswered);
  // Byte for byte but the clock's reading, the step's solve time.
  const std::regex solve_ms("\"solve_ms\":[^,}]*");
  EXPECT_EQ(std::regex_replace(answered->body, solve_ms, "\"solve_ms\""),
            std::regex_replace(live::JsonLine(in_process.document), solve_ms, "\"solve_ms\""));
}

TEST(SessionWorkers, SessionBudgetsBeyondTheServiceCapsAre422) {
  http::ServeConfig config;
  config.max_step_time_limit_s = 1.0;
  test::RunningService running(config);
  ASSERT_GT(running.port(), 0);
  httplib::Client client = running.Client();
  const auto created = client.Post("/v1/sessions", Ring(4, 20.0, "qp", 5.0).dump(), "application/json");
  ASSERT_TRUE(created);
  EXPECT_EQ(created->status, 422) << created->body;
  EXPECT_NE(created->body.find("planner.step_time_limit must be at most 1 on this service"), std::string::npos)
      << created->body;
  // Unset, it defaults to 10 tau = 10 s, also over the cap.
  const auto defaulted = client.Post("/v1/sessions", Ring(4, 20.0, "qp").dump(), "application/json");
  ASSERT_TRUE(defaulted);
  EXPECT_EQ(defaulted->status, 422) << defaulted->body;
}

}  // namespace
}  // namespace ecaso
