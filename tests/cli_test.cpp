// The one-shot CLI as a user runs it: exit codes, field-named errors, and reproducible bytes.
#include "shell.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace {

using Outcome = ecaso::test::ShellOutcome;

// Runs a shell command; its stderr joins stdout unless the command redirects it itself.
Outcome Shell(const std::string& command) {
  const bool redirects_stderr = command.find("2>") != std::string::npos;
  return ecaso::test::RunShell(redirects_stderr ? command : command + " 2>&1");
}

std::string Binary() { return ECASO_BINARY; }
std::string Example(const std::string& name) { return std::string(ECASO_SOURCE_DIR) + "/examples/" + name; }

std::string WithoutTimings(const std::string& text) {
  auto document = nlohmann::ordered_json::parse(text);
  for (const char* key : {"total_ms", "p50_ms", "max_ms"}) document["metrics"]["solver"].erase(key);
  return document.dump();
}

TEST(Cli, RunWritesTheResultAndASummary) {
  const std::string out = testing::TempDir() + "/cli_result.json";
  const Outcome run = Shell(Binary() + " run " + Example("two-uav-head-on.json") + " --method linearized -o " + out);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("completed"), std::string::npos);
  std::ifstream file(out);
  std::stringstream text;
  text << file.rdbuf();
  const auto result = nlohmann::json::parse(text.str());
  EXPECT_EQ(result["status"], "completed");
  EXPECT_EQ(result["metrics"]["collisions"], 0);
  EXPECT_EQ(result["trajectories"].size(), 2u);
}

using ecaso::test::ReadFile;

TEST(Cli, SameScenarioAndSeedGiveIdenticalBytesApartFromTimings) {
  const std::string dir = testing::TempDir();
  auto run = [&](int seed, const std::string& out) {
    return Shell(Binary() + " run " + Example("paper-8uav.json") + " --method nlp --seed " + std::to_string(seed) +
                 " -o " + dir + out).exit_code;
  };
  ASSERT_EQ(run(7, "/seed7_a.json"), 0);
  ASSERT_EQ(run(7, "/seed7_b.json"), 0);
  ASSERT_EQ(run(8, "/seed8.json"), 0);
  const std::string first = WithoutTimings(ReadFile(dir + "/seed7_a.json"));
  EXPECT_EQ(first, WithoutTimings(ReadFile(dir + "/seed7_b.json")));
  EXPECT_NE(first, WithoutTimings(ReadFile(dir + "/seed8.json")));
}

// The paper scenario under the paper's method and solver, miqp with Bonmin, with its default
// budgets, flown twice at the same time so each run competes for the CPU. Its budgets count
// work, not time, so load must not change a byte of the result (the wall-clock guard that once
// made this fail is a safety net). Bonmin, because its steps stop at the budget here; the
// branch-and-bound proves every paper step within its default node_limit.
TEST(Cli, ThePaperScenarioWithItsDefaultsIsReproducibleUnderLoad) {
  const std::string dir = testing::TempDir();
  const std::string run =
      Binary() + " run " + std::string(ECASO_SOURCE_DIR) + "/tests/fixtures/paper-8uav.bonmin.scenario.json -o ";
  const Outcome both = Shell("( " + run + dir + "/paper_a.json >/dev/null & " + run + dir +
                             "/paper_b.json >/dev/null; wait )");
  ASSERT_EQ(both.exit_code, 0) << both.output;
  const std::string first = WithoutTimings(ReadFile(dir + "/paper_a.json"));
  EXPECT_EQ(first, WithoutTimings(ReadFile(dir + "/paper_b.json")));
  const auto result = nlohmann::json::parse(first);
  EXPECT_EQ(result["planner"]["method"], "miqp");
  EXPECT_EQ(result["metrics"]["solver"]["wall_clock_hits"], 0);
  EXPECT_GT(result["metrics"]["solver"]["budget_hits"], 0) << "the scenario must exercise the budget";
}

TEST(Cli, DashWritesTheJsonToStdoutAndTheSummaryToStderr) {
  const Outcome run = Shell(Binary() + " run " + Example("two-uav-head-on.json") + " --method linearized -o - 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(run.output)["status"], "completed");
}

TEST(Cli, InvalidScenarioExitsTwoNamingTheField) {
  const Outcome run = Shell("echo '{\"uavs\": [{\"id\": \"A\", \"start\": [0, 0], \"target\": [5, 0], \"sigma\": -1}]}' | " +
                            Binary() + " run -");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.output.find("uavs[0].sigma must be > 0 (got -1)"), std::string::npos) << run.output;
}

TEST(Cli, MalformedJsonAndMissingFilesExitTwo) {
  EXPECT_EQ(Shell("echo '{\"uavs\": [' | " + Binary() + " run -").exit_code, 2);
  EXPECT_EQ(Shell(Binary() + " run /nonexistent/scenario.json").exit_code, 2);
  EXPECT_EQ(Shell(Binary() + " run " + Example("paper-8uav.json") + " --method magic").exit_code, 2);
}

TEST(Cli, SafetyDistanceMatchesTheErrataValue) {
  const Outcome run = Shell(Binary() + " safety-distance --epsilon 0.01 --sigma 1 --d-th 1 --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto out = nlohmann::json::parse(run.output);
  EXPECT_NEAR(out["lambda"].get<double>(), 3.7363, 1e-3);          // errata section 1, last row
  EXPECT_NEAR(out["sigma_rel"].get<double>(), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(out["p_at_zero"].get<double>(), 1.0 - std::exp(-0.25), 1e-12);  // 1 - exp(-D^2 / (2 s^2))
  EXPECT_EQ(Shell(Binary() + " safety-distance --epsilon 1 --sigma 1 --d-th 1").exit_code, 2);
}

}  // namespace

// In a container `ecaso serve` is pid 1, so a worker's parent is pid 1 even while the parent
// lives. A PID namespace reproduces that without a container; where namespaces are not
// permitted (an unprivileged sandbox) there is nothing to check.
TEST(Cli, ServeAsPidOneFliesAMissionThroughItsWorker) {
  if (Shell("unshare --pid --fork --mount-proc true").exit_code != 0)
    GTEST_SKIP() << "PID namespaces are not permitted here";
  const std::string log = testing::TempDir() + "/serve_pid1.log";
  const Outcome started = Shell("unshare --pid --kill-child=SIGTERM --mount-proc " + Binary() +
                                " serve --port 0 >" + log + " 2>&1 & echo $!");
  const std::string unshare_pid = started.output.substr(0, started.output.find('\n'));
  // unshare --fork ignores SIGTERM while it waits for its child, so a plain kill left the server
  // running after every run; SIGKILL it, and --kill-child hands the server its SIGTERM.
  struct StopOnExit {
    std::string pid;
    ~StopOnExit() { Shell("kill -KILL " + pid + " 2>/dev/null"); }
  } stop{unshare_pid};

  int port = 0;
  for (int attempt = 0; attempt < 200 && port == 0; ++attempt) {
    const std::string text = ReadFile(log);
    const auto at = text.find("listening on http://127.0.0.1:");
    if (at != std::string::npos) port = std::stoi(text.substr(at + std::string("listening on http://127.0.0.1:").size()));
    else Shell("sleep 0.05");
  }
  ASSERT_GT(port, 0) << ReadFile(log);
  const Outcome posted = Shell("curl -s -o /dev/null -w '%{http_code}' -H 'Content-Type: application/json' "
                               "--data-binary @" + Example("two-uav-head-on.json") + " http://127.0.0.1:" +
                               std::to_string(port) + "/v1/missions");
  EXPECT_EQ(posted.output, "200") << ReadFile(log);
}
