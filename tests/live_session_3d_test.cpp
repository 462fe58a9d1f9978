// Live sessions in 3D: a 3D mission's own fixes, fed to a session, give the mission's climbs,
// velocities and estimates bit for bit (in process, and through `ecaso run --record-fixes` and
// `ecaso replay`); fixes and targets take three coordinates, and a wrong count is named; PATCH
// joins, leaves and retargets in 3D; a session cut by its step deadline is rebuilt from its
// step records byte for byte.
#include "controller/clock_for_testing.h"
#include "ecaso/mission.h"
#include "json_codec.h"
#include "live_session.h"
#include "step_record.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ecaso {
namespace {

using Json = nlohmann::json;

live::Session MakeSession(const Json& document) {
  const live::SessionSpecParse parsed = live::ParseSessionSpec(document, 64);
  EXPECT_TRUE(parsed.spec) << (parsed.errors.empty() ? "" : parsed.errors[0].path + ": " + parsed.errors[0].message);
  return live::Session("3d", parsed.spec.value(), 64);
}

Json Plain(const json::Document& document) { return Json::parse(json::Dump(document)); }

// A mission plans without a wall clock. A session's first step in which a pair of UAV classes
// meets computes their ball (about 0.2 s of CPU), which a loaded machine can push past the default
// deadline of tau / 2, and that step would hover: the largest deadline keeps the clock out.
Json Unclocked(Json create) {
  create["step_deadline"] = kMaxStepDeadline;
  return create;
}

std::vector<std::string> Paths(const std::vector<FieldError>& errors) {
  std::vector<std::string> out;
  for (const FieldError& e : errors) out.push_back(e.path);
  return out;
}

// Four UAVs crossing at the centre at different heights under qp, sigma 1 m and 1.5 m, four pad
// fixes each: the pairs meet, so the commands are the planner's, not the straight line.
constexpr const char* kCrossing = R"({"name": "cross-3d", "seed": 7, "max_steps": 200, "altitude": {"min": 10, "max": 60},
    "filter": {"preflight_fixes": 4}, "output": {"trajectories": true},
    "uavs": [{"id": "A", "start": [0, 0, 20], "target": [40, 40, 40]},
             {"id": "B", "start": [40, 0, 40], "target": [0, 40, 20], "sigma_vertical": 2},
             {"id": "C", "start": [0, 40, 30], "target": [40, 0, 30], "v_max_vertical": 1},
             {"id": "D", "start": [40, 40, 25], "target": [0, 0, 35]}]})";

struct Flown {
  Scenario scenario;
  MissionResult result;
  std::vector<Json> steps;  // the fix log's step bodies
};

// Flown once, for the tests that replay it.
const Flown& FlyCrossing() {
  static const Flown flown = [] {
    const json::ScenarioParse parsed = json::ParseScenario(Json::parse(kCrossing));
    EXPECT_TRUE(parsed.scenario) << (parsed.errors.empty() ? "" : parsed.errors[0].message);
    Flown out{parsed.scenario.value(), {}, {}};
    MissionControl control;
    control.observe_fixes_3d = [&](int step, const std::vector<std::optional<Vec2>>& fixes, const std::vector<std::optional<double>>& fixes_z) {
      out.steps.push_back(Plain(live::FixLogStep(step, out.scenario.uavs, fixes, &fixes_z)));
    };
    out.result = RunMission(out.scenario, control);
    return out;
  }();
  return flown;
}

// Every command and estimate the mission flew, bit for bit, and nothing else; the altitude
// variance is the q = 0 filter's closed form, sigma_v^2 / (pad fixes + fixes since).
void ExpectSameAsMission(const Flown& flown, const std::vector<Json>& answers) {
  ASSERT_EQ(answers.size(), static_cast<std::size_t>(flown.result.steps));
  std::size_t seen = 0, commands = 0;
  for (const Trajectory& t : flown.result.trajectories) commands += t.velocity.size();
  for (const Json& answer : answers) {
    const std::size_t step = answer["step"].get<std::size_t>();
    for (const Json& uav : answer["uavs"]) {
      std::size_t k = 0;
      while (flown.scenario.uavs[k].id != uav["id"]) ++k;
      const Trajectory& path = flown.result.trajectories[k];
      ASSERT_LT(step, path.velocity.size());
      ASSERT_EQ(uav["velocity"].size(), 3u);
      ASSERT_EQ(uav["estimate"].size(), 3u);
      const std::string at = uav["id"].get<std::string>() + " step " + std::to_string(step);
      EXPECT_EQ(uav["velocity"][0].get<double>(), path.velocity[step].x()) << at;
      EXPECT_EQ(uav["velocity"][1].get<double>(), path.velocity[step].y()) << at;
      EXPECT_EQ(uav["velocity"][2].get<double>(), path.velocity_z[step]) << at;
      EXPECT_EQ(uav["estimate"][0].get<double>(), path.estimate[step].x()) << at;
      EXPECT_EQ(uav["estimate"][1].get<double>(), path.estimate[step].y()) << at;
      EXPECT_EQ(uav["estimate"][2].get<double>(), path.estimate_z[step]) << at;
      const double sv = flown.scenario.uavs[k].SigmaVertical();
      EXPECT_NEAR(uav["altitude_variance"].get<double>(), sv * sv / (4.0 + static_cast<double>(step)), 1e-12 * sv * sv) << at;
      ++seen;
    }
  }
  EXPECT_EQ(seen, commands);
}

TEST(LiveSession3d, AMissionsFixesGiveItsClimbsVelocitiesAndEstimatesBitForBit) {
  const Flown& flown = FlyCrossing();
  ASSERT_EQ(flown.result.status, MissionStatus::kCompleted);
  // The mission's own session document, through its text, is the session's create.
  live::Session session = MakeSession(Unclocked(Plain(live::SessionSpecToJson(live::SessionSpecOf(flown.scenario)))));
  EXPECT_EQ(session.State()["dimensions"], 3);
  EXPECT_EQ(session.State()["uavs"][1]["sigma_vertical"], 2.0);
  EXPECT_EQ(session.State()["uavs"][2]["v_max_vertical"], 1.0);
  std::vector<Json> answers;
  bool climbed = false, planned = false;
  for (const Json& body : flown.steps) {
    const live::StepAnswer answer = session.Step(body);
    ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered) << (answer.errors.empty() ? "" : answer.errors[0].message);
    answers.push_back(Plain(answer.document));
    for (const Json& uav : answers.back()["uavs"]) climbed = climbed || uav["velocity"][2].get<double>() != 0.0;
    planned = planned || answers.back()["pairs_total"].get<int>() > 0;
  }
  EXPECT_TRUE(climbed);
  EXPECT_TRUE(planned) << "no pair met: the crossing tests only the straight line";
  ExpectSameAsMission(flown, answers);
  EXPECT_EQ(answers.back()["status"], "completed");
  EXPECT_EQ(session.State()["status"], "completed");
}

std::vector<Json> ReadJsonLines(const std::string& path) {
  std::vector<Json> out;
  std::istringstream lines(test::ReadFile(path));
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty()) out.push_back(Json::parse(line));
  return out;
}

int Shell(const std::string& command) {
  const int status = std::system((command + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The same through the CLI: `ecaso run --record-fixes` logs [x, y, z] fixes, `ecaso replay`
// answers them, and the mission's result file holds what it flew.
TEST(LiveSession3d, TheCliFixLogReplaysToTheMissionsCommands) {
  const std::string dir = testing::TempDir();
  const std::string scenario = dir + "/live3d.scenario.json", result = dir + "/live3d.json", log = dir + "/live3d.jsonl",
                    out = dir + "/live3d.answers.jsonl";
  std::ofstream(scenario) << kCrossing;
  ASSERT_EQ(Shell(std::string(ECASO_BINARY) + " run " + scenario + " -o " + result + " --record-fixes " + log), 0);
  std::vector<Json> lines = ReadJsonLines(log);
  ASSERT_GE(lines.size(), 2u);
  ASSERT_EQ(lines[0]["session"]["dimensions"], 3);
  lines[0]["session"] = Unclocked(lines[0]["session"]);
  {
    std::ofstream rewritten(log);
    for (const Json& line : lines) rewritten << line.dump() << "\n";
  }
  ASSERT_EQ(Shell(std::string(ECASO_BINARY) + " replay " + log + " -o " + out), 0);
  EXPECT_EQ(lines[1]["fixes"][0]["position"].size(), 3u);
  const Json mission = Json::parse(test::ReadFile(result));
  const std::vector<Json> answers = ReadJsonLines(out);
  ASSERT_EQ(answers.size(), mission["steps"].get<std::size_t>());
  std::size_t seen = 0;
  for (const Json& answer : answers)
    for (const Json& uav : answer["uavs"]) {
      const std::size_t step = answer["step"].get<std::size_t>();
      for (const Json& t : mission["trajectories"])
        if (t["id"] == uav["id"]) {
          EXPECT_EQ(uav["velocity"], t["velocity"][step]) << uav["id"] << " step " << step;
          EXPECT_EQ(uav["estimate"], t["estimate"][step]) << uav["id"] << " step " << step;
          ++seen;
        }
    }
  std::size_t commands = 0;
  for (const Json& t : mission["trajectories"]) commands += t["velocity"].size();
  EXPECT_EQ(seen, commands);
}

constexpr const char* kPair = R"({"planner": {"method": "none"}, "altitude": {"min": 10, "max": 60},
    "uavs": [{"id": "A", "target": [50, 0, 30]}, {"id": "B", "target": [0, 50, 20], "sigma": 0.5}]})";

Json Fix(const std::string& id, double x, double y, double z) { return {{"id", id}, {"position", {x, y, z}}}; }

TEST(LiveSession3d, FixesAndTargetsTakeThreeCoordinatesAndAWrongCountIsNamed) {
  live::Session session = MakeSession(Json::parse(kPair));
  const live::StepAnswer flat = session.Step({{"step", 0}, {"fixes", {Fix("A", 0, 0, 20), {{"id", "B"}, {"position", {0, 0}}}}}});
  ASSERT_EQ(flat.outcome, live::StepOutcome::kInvalid);
  EXPECT_EQ(Paths(flat.errors), std::vector<std::string>{"fixes[1].position"});
  EXPECT_NE(flat.errors[0].message.find("three numbers [x, y, z]"), std::string::npos) << flat.errors[0].message;
  EXPECT_EQ(session.next_step(), 0);
  const live::StepAnswer far = session.Step({{"step", 0}, {"fixes", {Fix("A", 0, 0, 2e7), Fix("B", 0, 5, 20)}}});
  EXPECT_EQ(Paths(far.errors), std::vector<std::string>{"fixes[0].position"});

  const live::StepAnswer first = session.Step({{"step", 0}, {"fixes", {Fix("A", 0, 0, 20), Fix("B", 0, 5, 20)}}});
  ASSERT_EQ(first.outcome, live::StepOutcome::kAnswered);
  const Json a = Plain(first.document)["uavs"][0];
  // One fix: the estimate is the fix, its altitude variance sigma_v^2 = (1.5 sigma)^2.
  EXPECT_EQ(a["estimate"], Json::parse("[0.0, 0.0, 20.0]"));
  EXPECT_DOUBLE_EQ(a["altitude_variance"].get<double>(), 2.25);
  // none flies the 3D straight line: 50 m at 5 m/s (10 s) and 10 m at 2 m/s (5 s) arrive together.
  EXPECT_DOUBLE_EQ(a["velocity"][0].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(a["velocity"][2].get<double>(), 1.0);

  // A 2D session takes two: three is named.
  live::Session flat_session = MakeSession(Json::parse(R"({"planner": {"method": "none"}, "uavs": [{"id": "A", "target": [50, 0]}]})"));
  EXPECT_EQ(Paths(flat_session.Step({{"step", 0}, {"fixes", {Fix("A", 0, 0, 20)}}}).errors), std::vector<std::string>{"fixes[0].position"});
  // A create that mixes counts names the position that differs.
  const live::SessionSpecParse mixed = live::ParseSessionSpec(
      Json::parse(R"({"altitude": {"min": 10, "max": 60}, "uavs": [{"id": "A", "target": [5, 0, 30]}, {"id": "B", "target": [0, 5]}]})"), 64);
  EXPECT_EQ(Paths(mixed.errors), std::vector<std::string>{"uavs[1].target"});
  // A 3D create takes what 3D flies, by the one validation missions use.
  const live::SessionSpecParse refused = live::ParseSessionSpec(
      Json::parse(R"({"planner": {"method": "miqp"}, "uavs": [{"id": "A", "target": [5, 0, 30]}]})"), 64);
  EXPECT_EQ(Paths(refused.errors), (std::vector<std::string>{"altitude", "planner.method"}));
}

TEST(LiveSession3d, UavsJoinLeaveAndChangeTargetsInThreeDimensions) {
  live::Session session = MakeSession(Json::parse(kPair));
  ASSERT_EQ(session.Step({{"step", 0}, {"fixes", {Fix("A", 0, 0, 20), Fix("B", 0, 5, 20)}}}).outcome, live::StepOutcome::kAnswered);
  // All or nothing: each bad field named, nothing applied.
  const live::PatchAnswer bad = session.Patch(Json::parse(R"({"leave": ["B"],
      "join": [{"id": "C", "target": [10, 10]}, {"id": "D", "target": [10, 10, 90]}, {"id": "E", "target": [9, 9, 30], "cooperative": false}],
      "targets": [{"id": "A", "target": [10, 0]}], "obstacles": {"add": [{"name": "mast", "circle": {"center": [30, 30], "radius": 2}}]}})"));
  EXPECT_EQ(Paths(bad.errors), (std::vector<std::string>{"join[0].target", "join[1].target[2]", "join[2].cooperative", "targets[0].target"}));
  EXPECT_EQ(session.uav_count(), 2);

  ASSERT_EQ(Paths(session.Patch(Json::parse(R"({"leave": ["B"], "join": [{"id": "C", "target": [0, 0, 55], "v_max_vertical": 3}],
      "targets": [{"id": "A", "target": [0, 0, 40]}]})")).errors),
            std::vector<std::string>{});
  const Json state = Plain(session.State());
  EXPECT_EQ(state["uavs"][0]["target"], Json::parse("[0.0, 0.0, 40.0]"));
  EXPECT_EQ(state["uavs"][1]["state"], "awaiting_first_fix");
  EXPECT_TRUE(state["uavs"][1]["altitude_variance"].is_null());
  EXPECT_EQ(Paths(session.Step({{"step", 1}, {"fixes", {Fix("A", 5, 0, 21)}}}).errors), std::vector<std::string>{"fixes"});
  const live::StepAnswer step = session.Step({{"step", 1}, {"fixes", {Fix("A", 5, 0, 21), Fix("C", 0, 20, 40)}}});
  ASSERT_EQ(step.outcome, live::StepOutcome::kAnswered);
  const Json answer = Plain(step.document);
  ASSERT_EQ(answer["uavs"].size(), 2u);
  // A: predicted (5, 0, 21) fused with the fix (5, 0, 21), straight up at its 2 m/s toward 40 m
  // (19 m up at 2 m/s outlasts 5 m across at 5 m/s: the horizontal part slows to arrive together).
  EXPECT_DOUBLE_EQ(answer["uavs"][0]["velocity"][2].get<double>(), 2.0);
  EXPECT_NEAR(answer["uavs"][0]["velocity"][0].get<double>(), -5.0 / 9.5, 1e-12);
  // C climbs at its own 3 m/s: 15 m up takes 5 s, 20 m across at 4 m/s.
  EXPECT_DOUBLE_EQ(answer["uavs"][1]["velocity"][2].get<double>(), 3.0);
  EXPECT_NEAR(answer["uavs"][1]["velocity"][1].get<double>(), -4.0, 1e-12);
}

// A geodetic 3D session: [lon, lat, altitude] in and out, the altitude passed through.
TEST(LiveSession3d, AGeodeticSessionTakesLonLatAltitude) {
  live::Session session = MakeSession(Json::parse(R"({"frame": {"origin": [8.54, 47.37]}, "planner": {"method": "none"},
      "altitude": {"min": 400, "max": 700}, "uavs": [{"id": "A", "target": [8.541, 47.3705, 600.25]}]})"));
  EXPECT_EQ(Paths(session.Step({{"step", 0}, {"fixes", {{{"id", "A"}, {"position", {8.54, 47.37}}}}}}).errors),
            std::vector<std::string>{"fixes[0].position"});
  const live::StepAnswer step = session.Step({{"step", 0}, {"fixes", {Fix("A", 8.5401, 47.3701, 512.5)}}});
  ASSERT_EQ(step.outcome, live::StepOutcome::kAnswered);
  const Json estimate = Plain(step.document)["uavs"][0]["estimate"];
  EXPECT_NEAR(estimate[0].get<double>(), 8.5401, 1e-12);
  EXPECT_NEAR(estimate[1].get<double>(), 47.3701, 1e-12);
  EXPECT_EQ(estimate[2].get<double>(), 512.5);
  EXPECT_EQ(Plain(session.State())["uavs"][0]["target"][2], 600.25);
}

// Every step of a 3D session cut by its clock (the engine's test hook: no timing race) hovers
// the clusters it could not plan and says so; rebuilt from its step bodies and their records,
// as the store keeps them, it answers every step again byte for byte, wall-clock fields included.
TEST(LiveSession3d, StepsCutByTheClockAreRebuiltFromTheirRecordsByteForByte) {
  const Flown& flown = FlyCrossing();
  const Json create = Plain(live::SessionSpecToJson(live::SessionSpecOf(flown.scenario)));
  std::vector<std::string> answers, records;
  int cut = 0;
  {
    live::Session live = MakeSession(create);
    struct ClockOut {
      ClockOut() { internal::clock_out_at_solve = 0; }
      ~ClockOut() { internal::clock_out_at_solve = -1; }
    } const clock_out;
    for (std::size_t k = 0; k < 12 && k < flown.steps.size(); ++k) {
      const live::StepAnswer answer = live.Step(flown.steps[k]);
      ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered);
      answers.push_back(live::JsonLine(answer.document));
      records.push_back(live::EncodeStepRecord(live.last_record()));
      if (answer.document["solver"]["deadline_hit"].get<bool>()) {
        ++cut;
        EXPECT_EQ(answer.document["solver"]["deadline_fallback"], "hover");
        for (const auto& uav : answer.document["uavs"]) EXPECT_EQ(uav["velocity"].size(), 3u);
      }
    }
  }
  EXPECT_GT(cut, 0) << "the clock cut no step";
  live::Session rebuilt = MakeSession(create);
  for (std::size_t k = 0; k < answers.size(); ++k) {
    const std::optional<RecordedStep> record = live::DecodeStepRecord(records[k]);
    ASSERT_TRUE(record);
    const live::StepAnswer answer = rebuilt.Step(flown.steps[k], &*record);
    ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered);
    EXPECT_EQ(live::JsonLine(answer.document), answers[k]) << "step " << k;
  }
}

}  // namespace
}  // namespace ecaso
