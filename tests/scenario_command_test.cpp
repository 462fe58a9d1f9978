// `ecaso scenario` as a user runs it: byte-identical output per seed, a document the reader
// takes back unchanged, and bad options that exit 2 naming the option.
#include "ecaso/scenario_generator.h"
#include "json_codec.h"

#include "shell.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace {

using Outcome = ecaso::test::ShellOutcome;
using ecaso::test::RunShell;

std::string Ecaso(const std::string& arguments) { return std::string(ECASO_BINARY) + " " + arguments; }

TEST(ScenarioCommand, SameSeedSameBytesOtherSeedOtherBytes) {
  const Outcome a = RunShell(Ecaso("scenario random --uavs 40 --seed 5"));
  const Outcome b = RunShell(Ecaso("scenario random --uavs 40 --seed 5"));
  const Outcome c = RunShell(Ecaso("scenario random --uavs 40 --seed 6"));
  ASSERT_EQ(a.exit_code, 0);
  EXPECT_EQ(a.output, b.output);
  EXPECT_NE(a.output, c.output);
}

TEST(ScenarioCommand, OutputRoundTripsThroughTheReader) {
  for (const std::string arguments : {"scenario random --uavs 60 --seed 11 --method linearized --sigma 0.001",
                                      "scenario circle --uavs 16 --method nlp", "scenario sphere --uavs 40 --radius 30"}) {
    const Outcome run = RunShell(Ecaso(arguments));
    ASSERT_EQ(run.exit_code, 0) << arguments;
    const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(run.output);
    ASSERT_TRUE(parse.scenario) << parse.errors.front().message;
    // Written again, the parsed scenario gives the same bytes: nothing was lost or rounded.
    EXPECT_EQ(ecaso::json::Dump(ecaso::json::ScenarioToJson(*parse.scenario)), run.output);
  }
  const Outcome random = RunShell(Ecaso("scenario random --uavs 60 --seed 11 --method linearized --sigma 0.001"));
  const ecaso::Scenario parsed = *ecaso::json::ParseScenarioText(random.output).scenario;
  ecaso::GeneratorSettings settings;
  settings.uavs = 60;
  settings.seed = 11;
  settings.sigma = 0.001;
  settings.method = ecaso::PlannerMethod::kLinearized;
  const ecaso::Scenario generated = *ecaso::GenerateScenario(settings).scenario;
  ASSERT_EQ(parsed.uavs.size(), generated.uavs.size());
  for (std::size_t i = 0; i < parsed.uavs.size(); ++i) {
    EXPECT_EQ(parsed.uavs[i].start, generated.uavs[i].start);  // exact: doubles at round-trip precision
    EXPECT_EQ(parsed.uavs[i].target, generated.uavs[i].target);
    EXPECT_EQ(parsed.uavs[i].sigma, 0.001);
  }
  EXPECT_EQ(parsed.planner.method, ecaso::PlannerMethod::kLinearized);
  EXPECT_EQ(parsed.seed, 11u);
}

TEST(ScenarioCommand, BadOptionsExitTwoNamingTheOption) {
  const std::pair<const char*, const char*> cases[] = {
      {"scenario random --uavs 0", "--uavs"},
      {"scenario random --uavs 100001", "--uavs"},
      {"scenario random --uavs many", "--uavs"},
      {"scenario random", "--uavs"},
      {"scenario circle --uavs 8 --sigma -1", "--sigma"},
      {"scenario circle --uavs 8 --sigma nan", "--sigma"},
      {"scenario random --uavs 8 --method fastest", "--method"},
      {"scenario random --uavs 8 --seed -3", "--seed"},
      {"scenario square --uavs 8", "subcommand"},
      {"scenario sphere --uavs 24 --radius 2", "--radius"},
      {"scenario sphere --uavs 24 --radius nan", "--radius"},
      {"scenario sphere --uavs 24 --radius -1", "--radius"},
      {"scenario sphere --uavs 24 --dims 2", "--dims"},
      {"scenario sphere --uavs 24 --level 50", "--level"},
      {"scenario sphere --uavs 0", "--uavs"},
      {"scenario line-swap --uavs 41", "--uavs"},
      {"scenario crossing --uavs 60", "--uavs"},
      {"scenario formation --uavs 10", "--uavs"},
      {"scenario rvo-circle --uavs 401", "--uavs"},
      {"scenario dense --sigma 0", "--sigma"},
      {"scenario dense --dims 3", "--dims"},
  };
  for (const auto& [arguments, option] : cases) {
    const Outcome run = RunShell(Ecaso(arguments) + " 2>&1");
    EXPECT_EQ(run.exit_code, 2) << arguments << ": " << run.output;
    EXPECT_NE(run.output.find(option), std::string::npos) << arguments << ": " << run.output;
  }
}

TEST(ScenarioCommand, AGeneratedFleetFliesThroughRun) {
  const Outcome run = RunShell(Ecaso("scenario circle --uavs 4 --method linearized") + " | " + Ecaso("run - 2>/dev/null"));
  ASSERT_EQ(run.exit_code, 0);
  const auto result = nlohmann::json::parse(run.output);
  EXPECT_EQ(result["status"], "completed");
  EXPECT_EQ(result["uavs"].size(), 4u);
}

// `ecaso run` with its defaults flies what `ecaso scenario` writes: random-10000's trajectories
// alone would take the worst case of its result past run's default --max-output, so they are
// written off, with a note; a fleet they fit keeps them.
TEST(ScenarioCommand, ALargeFleetIsWrittenWithoutTrajectoriesAndSaysSo) {
  const Outcome large = RunShell(Ecaso("scenario random --uavs 10000 --seed 5 2>&1 >/dev/null"));
  EXPECT_EQ(large.exit_code, 0);
  EXPECT_NE(large.output.find("note: output.trajectories is off"), std::string::npos) << large.output;
  const Outcome document = RunShell(Ecaso("scenario random --uavs 10000 --seed 5 2>/dev/null"));
  const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(document.output);
  ASSERT_TRUE(parse.scenario);
  EXPECT_FALSE(parse.scenario->output.trajectories);
  const Outcome small = RunShell(Ecaso("scenario random --uavs 60 --seed 11 2>&1"));
  EXPECT_EQ(small.output.find("note:"), std::string::npos);
  EXPECT_TRUE(ecaso::json::ParseScenarioText(small.output).scenario->output.trajectories);
}

}  // namespace
