// The one-shot CLI as a user runs it: exit codes, field-named errors, and reproducible bytes.
#include "commands.h"
#include "shell.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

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

TEST(Cli, PictureOptionsAreRefusedByNameBeforeFlying) {
  const std::string run = Binary() + " run " + Example("two-uav-head-on.json") + " -o /dev/null --png /dev/null";
  const std::pair<std::string, std::string> cases[] = {
      {" --view map", "--view"},          {" --window 5,2", "--window"},     {" --window 1", "--window"},
      {" --focus nobody", "--focus"},     {" --view detail --focus A", "--focus"},
      {" --image-size 8", "--image-size"}, {" --animation /dev/null --image-size 4000", "--image-size"},
      {" --animation /dev/null --frames 0", "--frames"}};
  for (const auto& [option, name] : cases) {
    const Outcome outcome = Shell(run + option);
    EXPECT_EQ(outcome.exit_code, 2) << option << ": " << outcome.output;
    EXPECT_NE(outcome.output.find(name), std::string::npos) << option << ": " << outcome.output;
  }
}

TEST(Cli, AnimationAndReplayPageAreWrittenBesideTheResult) {
  const std::string dir = ::testing::TempDir();
  const Outcome outcome = Shell(Binary() + " run " + Example("two-uav-head-on.json") + " -o " + dir +
                                "/cli-r.json --animation " + dir + "/cli-a.gif --image-size 64 --frames 5 --html " +
                                dir + "/cli-r.html");
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  std::ifstream gif(dir + "/cli-a.gif", std::ios::binary);
  std::string magic(6, '\0');
  gif.read(magic.data(), 6);
  EXPECT_EQ(magic, "GIF89a");
  std::ifstream html(dir + "/cli-r.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u);
  // Offline: no address to fetch anything from.
  for (const char* fetch : {"http://", "https://", " src=", "@import"}) EXPECT_EQ(page.find(fetch), std::string::npos) << fetch;
}

TEST(Cli, MalformedJsonAndMissingFilesExitTwo) {
  EXPECT_EQ(Shell("echo '{\"uavs\": [' | " + Binary() + " run -").exit_code, 2);
  EXPECT_EQ(Shell(Binary() + " run /nonexistent/scenario.json").exit_code, 2);
  EXPECT_EQ(Shell(Binary() + " run " + Example("paper-8uav.json") + " --method magic").exit_code, 2);
}

// GeoJSON's coordinates are WGS84 (RFC 7946): a geodetic scenario gets one LineString per UAV
// starting at its [lon, lat]; a scenario in metres is refused.
TEST(Cli, FormatGeojsonNeedsAGeodeticScenario) {
  const Outcome run = Shell(Binary() + " run " + Example("geodetic-8uav.json") + " --method linearized --format geojson -o - 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto geo = nlohmann::json::parse(run.output);
  const auto scenario = nlohmann::json::parse(ReadFile(Example("geodetic-8uav.json")));
  EXPECT_EQ(geo["type"], "FeatureCollection");
  ASSERT_GE(geo["features"].size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(geo["features"][i]["geometry"]["type"], "LineString");
    const auto first = geo["features"][i]["geometry"]["coordinates"][0];
    EXPECT_NEAR(first[0].get<double>(), scenario["uavs"][i]["start"][0].get<double>(), 1e-9);
    EXPECT_NEAR(first[1].get<double>(), scenario["uavs"][i]["start"][1].get<double>(), 1e-9);
  }
  const Outcome plain = Shell(Binary() + " run " + Example("two-uav-head-on.json") + " --format geojson");
  EXPECT_EQ(plain.exit_code, 2);
  EXPECT_NE(plain.output.find("--format geojson needs a geodetic scenario"), std::string::npos) << plain.output;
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

// ---- integer options ---------------------------------------------------------------------------

// Every subcommand as main() registers it. Parsing is all that runs: the app stops once its
// options are read and checked, before any subcommand's work.
struct ParsedOk {};
struct ParsedApp {
  CLI::App app;
  int exit_code = 0;
  ParsedApp() {
    ecaso::cli::RegisterAllCommands(app, exit_code);
    app.parse_complete_callback([] { throw ParsedOk{}; });
  }
};

// The leaf subcommands with what each requires, and every option CLI11 types as an integer.
std::map<std::string, std::vector<std::string>> IntegerOptions() {
  const std::map<std::string, std::string> required = {
      {"run", "run x.json"},
      {"replay", "replay x.jsonl"},
      {"safety-distance", "safety-distance --epsilon 0.01 --sigma 1 --d-th 1"},
      {"serve", "serve"},
      {"sweep", "sweep x.json --out x"},
      {"scenario random", "scenario random --uavs 4"},
      {"scenario circle", "scenario circle --uavs 4"},
      {"scenario sphere", "scenario sphere --uavs 4"},
      {"scenario line-swap", "scenario line-swap"},
      {"scenario crossing", "scenario crossing"},
      {"scenario dense", "scenario dense --uavs 4"},
      {"scenario formation", "scenario formation --uavs 4"},
      {"scenario rvo-circle", "scenario rvo-circle --uavs 4"},
      {"worker", "worker"}};
  ParsedApp parsed;
  std::map<std::string, std::vector<std::string>> options;
  std::function<void(CLI::App*, const std::string&)> walk = [&](CLI::App* command, const std::string& path) {
    const auto subs = command->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) {
      EXPECT_TRUE(required.count(path)) << "a new subcommand: add it to this table: " << path;
      for (const CLI::Option* option : command->get_options()) {
        const std::string type = option->get_type_name();
        if (type.rfind("INT", 0) == 0 || type.rfind("UINT", 0) == 0) options[path].push_back(option->get_name());
      }
    }
    for (CLI::App* sub : subs) walk(sub, path.empty() ? sub->get_name() : path + " " + sub->get_name());
  };
  walk(&parsed.app, "");
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& [path, names] : options) out[required.at(path)] = names;
  return out;
}

// The value that reaches the command, or the parse error's text.
std::string Parse(const std::string& command_line) {
  ParsedApp parsed;
  try {
    parsed.app.parse(command_line);
  } catch (const ParsedOk&) {
    return "parsed";
  } catch (const CLI::ParseError& error) {
    return std::string("error: ") + error.what();
  }
  return "the subcommand ran";
}

// CLI11 reads integers with strtoull and strtoll, which clamp 2^64 to 2^64 - 1, wrap -1 and read
// 010 as octal. Each such value is refused by the option's name, as main() then exits 2.
TEST(CliOptions, EveryIntegerOptionOfEverySubcommandRefusesANonIntegerOrOutOfRangeValueByName) {
  const auto options = IntegerOptions();
  std::size_t count = 0;
  for (const auto& [base, names] : options) {
    for (const std::string& name : names) {
      ++count;
      for (const char* value : {"18446744073709551616", "99999999999999999999999", "-1", "-18446744073709551617",
                                "1.5", "1e3", "0x10", "010", "7abc", "abc"}) {
        // An option the base already gives (--uavs) is replaced, not repeated.
        std::string line = base;
        if (const auto at = line.find(name + " "); at != std::string::npos) line.erase(at, line.find(' ', at + name.size() + 1) - at);
        const std::string outcome = Parse(line + " " + name + " " + value);
        EXPECT_NE(outcome.find("error: " + name + ": must be an integer"), std::string::npos)
            << line << " " << name << " " << value << ": " << outcome;
      }
    }
  }
  // run --seed, --max-output; scenario {random, circle} --uavs, --seed; sweep --jobs; and serve's.
  EXPECT_GE(count, 6u + 15u);
  EXPECT_EQ(Parse("run x.json --seed 18446744073709551615 --max-output 1024"), "parsed");
  EXPECT_EQ(Parse("run x.json --seed 0"), "parsed");
  EXPECT_EQ(Parse("scenario random --uavs 100000 --seed 18446744073709551615"), "parsed");
  EXPECT_EQ(Parse("serve --port 65535 --max-response 1099511627776"), "parsed");
  EXPECT_NE(Parse("run x.json --max-output 1023").find("--max-output: must be an integer between 1024 and"),
            std::string::npos);
}

TEST(Cli, OutOfRangeSeedsExitTwoAndTheLargestSeedFlies) {
  for (const char* seed : {"18446744073709551616", "-1", "99999999999999999999999"}) {
    const Outcome run = Shell(Binary() + " run " + Example("two-uav-head-on.json") + " --seed " + seed + " -o /dev/null");
    EXPECT_EQ(run.exit_code, 2) << seed << ": " << run.output;
    EXPECT_NE(run.output.find("--seed: must be an integer between 0 and 18446744073709551615"), std::string::npos)
        << run.output;
    const Outcome generated = Shell(Binary() + " scenario random --uavs 4 --seed " + seed);
    EXPECT_EQ(generated.exit_code, 2) << seed << ": " << generated.output;
    EXPECT_NE(generated.output.find("--seed"), std::string::npos) << generated.output;
  }
  const Outcome run = Shell(Binary() + " run " + Example("two-uav-head-on.json") +
                            " --method linearized --seed 18446744073709551615 -o - 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(nlohmann::json::parse(run.output)["seed"].get<std::uint64_t>(), std::numeric_limits<std::uint64_t>::max());
  const Outcome capped = Shell(Binary() + " run " + Example("two-uav-head-on.json") + " --max-output 18446744073709551616");
  EXPECT_EQ(capped.exit_code, 2) << capped.output;
  EXPECT_NE(capped.output.find("--max-output"), std::string::npos) << capped.output;
}

// ---- input files --------------------------------------------------------------------------------

TEST(Cli, ADirectoryOrAnUnreadableFileIsAnErrorNamingThePath) {
  const std::string dir = (std::filesystem::path(testing::TempDir()) / "cli_input_dir").string();
  std::filesystem::create_directories(dir);
  const std::string spec = (std::filesystem::path(testing::TempDir()) / "cli_spec_with_dir_base.json").string();
  std::ofstream(spec) << R"({"name": "d", "base": "cli_input_dir", "grid": {"epsilon": [0.1]}})";
  for (const std::string& command : {" run " + dir, " replay " + dir, " sweep " + dir + " --out " + dir + "/out",
                                     " sweep " + spec + " --out " + dir + "/out"}) {
    const Outcome run = Shell(Binary() + command);
    EXPECT_EQ(run.exit_code, 2) << command << ": " << run.output;
    EXPECT_NE(run.output.find("cannot read " + dir + ": Is a directory"), std::string::npos) << command << ": " << run.output;
    EXPECT_EQ(run.output.find("internal error"), std::string::npos) << run.output;
  }
  // Read permission does not bind root.
  if (::geteuid() != 0) {
    const std::string locked = (std::filesystem::path(testing::TempDir()) / "cli_locked.json").string();
    std::ofstream(locked) << "{}";
    std::filesystem::permissions(locked, std::filesystem::perms::none);
    const Outcome run = Shell(Binary() + " run " + locked);
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("cannot read " + locked + ": Permission denied"), std::string::npos) << run.output;
  }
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
                                " serve --session-store none --port 0 >" + log + " 2>&1 & echo $!");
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
