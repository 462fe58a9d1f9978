// Live control: the session logic (missing fixes, join/leave/retarget, step order) and the closed
// loop. A simulated mission's fixes, recorded with `ecaso run --record-fixes`, replayed through
// `ecaso replay` and through the HTTP session API, must give the simulation's velocities and
// estimates exactly: the world and a session drive the same Controller.
#include "ecaso/mission.h"
#include "http_service.h"
#include "live_session.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

namespace ecaso {
namespace {

using Json = nlohmann::json;
using test::ReadFile;

std::vector<Json> ReadJsonLines(const std::string& path) {
  std::vector<Json> out;
  std::istringstream lines(ReadFile(path));
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty()) out.push_back(Json::parse(line));
  return out;
}

int Shell(const std::string& command) {
  const int status = std::system((command + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

live::Session MakeSession(const std::string& document) {
  const live::SessionSpecParse parsed = live::ParseSessionSpec(Json::parse(document), 64);
  EXPECT_TRUE(parsed.spec) << (parsed.errors.empty() ? "" : parsed.errors[0].message);
  return live::Session("test", *parsed.spec, 64);
}

Json Fix(const std::string& id, double x, double y) { return {{"id", id}, {"position", {x, y}}}; }

// ---- the session logic, against closed forms ----

TEST(LiveSession, AMissingFixIsPredictedAndItsVarianceGrowsByTheProcessNoise) {
  const double q = 0.5, tau = 2.0, sigma = 1.5;
  live::Session session = MakeSession(R"({"tau": 2.0, "planner": {"method": "none"}, "filter": {"process_noise": 0.5},
      "uavs": [{"id": "A", "target": [1000, 0], "sigma": 1.5, "v_max": 3.0}]})");
  const live::StepAnswer first = session.Step({{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0)}}});
  ASSERT_EQ(first.outcome, live::StepOutcome::kAnswered);
  const Json& a0 = first.document["uavs"][0];
  EXPECT_DOUBLE_EQ(a0["covariance"][0][0].get<double>(), sigma * sigma);  // P0 = sigma^2 I
  // Straight at the far target: v = v_max along +x.
  EXPECT_DOUBLE_EQ(a0["velocity"][0].get<double>(), 3.0);
  const live::StepAnswer second = session.Step({{"step", 1}, {"fixes", Json::array()}});
  ASSERT_EQ(second.outcome, live::StepOutcome::kAnswered);
  const Json& a1 = second.document["uavs"][0];
  EXPECT_FALSE(a1["fix"].get<bool>());
  // Predicted only: x moves by v tau, and the position variance grows by q tau^4 / 4 (Q = q G G^T).
  EXPECT_DOUBLE_EQ(a1["estimate"][0].get<double>(), 3.0 * tau);
  EXPECT_NEAR(a1["covariance"][0][0].get<double>(), sigma * sigma + q * std::pow(tau, 4) / 4.0, 1e-12);
  EXPECT_NEAR(a1["covariance"][1][1].get<double>(), sigma * sigma + q * std::pow(tau, 4) / 4.0, 1e-12);
  // With the fix back, the scalar Kalman update: P = P- R / (P- + R).
  const live::StepAnswer third = session.Step({{"step", 2}, {"fixes", {Fix("A", 12.0, 0.0)}}});
  const double predicted = sigma * sigma + 2.0 * q * std::pow(tau, 4) / 4.0;
  EXPECT_NEAR(third.document["uavs"][0]["covariance"][0][0].get<double>(),
              predicted * sigma * sigma / (predicted + sigma * sigma), 1e-9);
}

TEST(LiveSession, StepsMustComeInOrderAndAnIdenticalResendGetsTheSameAnswer) {
  live::Session session = MakeSession(R"({"planner": {"method": "none"}, "uavs": [{"id": "A", "target": [50, 0]}]})");
  const Json step0 = {{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0)}}};
  const live::StepAnswer answered = session.Step(step0);
  ASSERT_EQ(answered.outcome, live::StepOutcome::kAnswered);
  const live::StepAnswer again = session.Step(step0);
  EXPECT_EQ(again.outcome, live::StepOutcome::kReplayed);
  EXPECT_EQ(again.document, answered.document);
  EXPECT_EQ(session.next_step(), 1);
  // Step 0 with another body was answered already; step 2 is out of order. Neither is applied.
  const live::StepAnswer resent = session.Step({{"step", 0}, {"fixes", {Fix("A", 1.0, 0.0)}}});
  EXPECT_EQ(resent.outcome, live::StepOutcome::kAlreadyAnswered);
  ASSERT_EQ(resent.errors.size(), 1u);
  EXPECT_EQ(resent.errors[0].path, "step");
  EXPECT_NE(resent.errors[0].message.find("already answered for a different body"), std::string::npos) << resent.errors[0].message;
  EXPECT_EQ(session.Step({{"step", 2}, {"fixes", Json::array()}}).outcome, live::StepOutcome::kOutOfOrder);
  EXPECT_EQ(session.next_step(), 1);
}

TEST(LiveSession, BadFixesAreNamedAndNothingIsApplied) {
  live::Session session = MakeSession(R"({"planner": {"method": "none"},
      "uavs": [{"id": "A", "target": [50, 0]}, {"id": "B", "target": [0, 50]}]})");
  const live::StepAnswer bad = session.Step(
      {{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0), Fix("Z", 1.0, 1.0), Fix("A", 2.0, 2.0), {{"id", "B"}, {"position", {1}}}}}});
  ASSERT_EQ(bad.outcome, live::StepOutcome::kInvalid);
  std::vector<std::string> paths;
  for (const FieldError& e : bad.errors) paths.push_back(e.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"fixes[1].id", "fixes[2].id", "fixes[3].position"}));
  EXPECT_EQ(session.next_step(), 0);
  // B has no estimate yet: its first fix is required.
  const live::StepAnswer missing = session.Step({{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0)}}});
  ASSERT_EQ(missing.outcome, live::StepOutcome::kInvalid);
  ASSERT_EQ(missing.errors.size(), 1u);
  EXPECT_EQ(missing.errors[0].path, "fixes");
  EXPECT_NE(missing.errors[0].message.find("\"B\""), std::string::npos);
}

TEST(LiveSession, UavsJoinLeaveAndChangeTargets) {
  live::Session session = MakeSession(R"({"planner": {"method": "none"},
      "uavs": [{"id": "A", "target": [100, 0], "v_max": 2.0}, {"id": "B", "target": [0, 100]}]})");
  ASSERT_EQ(session.Step({{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0), Fix("B", 0.0, 10.0)}}}).outcome,
            live::StepOutcome::kAnswered);
  // Atomic: one bad field and nothing changes.
  const live::PatchAnswer bad = session.Patch(Json::parse(R"({"leave": ["B", "Q"], "join": [{"id": "A", "target": [1, 1]}]})"));
  ASSERT_EQ(bad.errors.size(), 2u);
  EXPECT_EQ(bad.errors[0].path, "leave[1]");
  EXPECT_EQ(bad.errors[1].path, "join[0].id");
  EXPECT_EQ(session.uav_count(), 2);

  ASSERT_TRUE(session.Patch(Json::parse(R"({"leave": ["B"], "join": [{"id": "C", "target": [-50, 0]}],
      "targets": [{"id": "A", "target": [2, 0]}]})")).errors.empty());
  EXPECT_EQ(session.State()["uavs"][1]["state"], "awaiting_first_fix");
  const live::StepAnswer step = session.Step({{"step", 1}, {"fixes", {Fix("A", 0.0, 0.0), Fix("C", 0.0, 0.0)}}});
  ASSERT_EQ(step.outcome, live::StepOutcome::kAnswered);
  ASSERT_EQ(step.document["uavs"].size(), 2u);
  EXPECT_EQ(step.document["uavs"][0]["id"], "A");
  EXPECT_EQ(step.document["uavs"][1]["id"], "C");
  // A's new target is 2 m away after flying 2 m along +x (estimate: the fusion of the predicted
  // (2, 0), variance 1, and the fix (0, 0), variance 1, is (1, 0)): it reaches it in one step.
  EXPECT_DOUBLE_EQ(step.document["uavs"][0]["estimate"][0].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(step.document["uavs"][0]["velocity"][0].get<double>(), 1.0);
  EXPECT_TRUE(step.document["uavs"][0]["arrived"].get<bool>());
  // C flies towards (-50, 0) at its default 5 m/s.
  EXPECT_DOUBLE_EQ(step.document["uavs"][1]["velocity"][0].get<double>(), -5.0);
}

// A mission's stall detector, in a session: the shared-pad jam (arrival_priority false) that ends a
// mission as `deadlock` after its last step, fed to a session fix by fix, makes the answer to that
// step say "deadlock" and no earlier one. New targets are progress: the next answer flies again.
TEST(LiveSession, ObstaclesComeAtCreateAndChangeByPatch) {
  live::Session session = MakeSession(R"({"planner": {"method": "none"}, "obstacle_epsilon": 0.001,
      "obstacles": [{"name": "B1", "polygon": [[20, 10], [40, 10], [40, 30], [20, 30]]},
                    {"name": "mast", "circle": {"center": [30, -15], "radius": 3}}],
      "uavs": [{"id": "A", "target": [60, 0], "waypoints": [{"position": [30, 2]}]}]})");
  const auto names = [&] {
    std::vector<std::string> out;
    const json::Document state = session.State();
    for (const auto& o : state["obstacles"]) out.push_back(o["name"].get<std::string>());
    return out;
  };
  EXPECT_EQ(names(), (std::vector<std::string>{"B1", "mast"}));
  EXPECT_EQ(session.State()["obstacle_epsilon"], 0.001);
  const live::StepAnswer step = session.Step({{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0)}}});
  ASSERT_EQ(step.outcome, live::StepOutcome::kAnswered);
  EXPECT_TRUE(step.document["uavs"][0].contains("next_waypoint"));
  EXPECT_TRUE(step.document["uavs"][0].contains("escaping"));
  EXPECT_TRUE(step.document["uavs"][0].contains("unreachable"));

  // Remove then add, in one patch; a refused patch changes nothing, the rest of it included.
  EXPECT_TRUE(session.Patch(Json::parse(R"({"obstacles": {"remove": ["mast"],
      "add": [{"name": "TFR", "circle": {"center": [10, 40], "radius": 5}, "buffer": 2}]}})")).errors.empty());
  EXPECT_EQ(names(), (std::vector<std::string>{"B1", "TFR"}));
  const live::PatchAnswer refused = session.Patch(Json::parse(R"({"targets": [{"id": "A", "target": [0, 60]}],
      "obstacles": {"remove": ["mast"], "add": [{"name": "X", "circle": {"center": [0, 50]}}]}})"));
  std::vector<std::string> paths;
  for (const FieldError& e : refused.errors) paths.push_back(e.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"obstacles.remove[0]", "obstacles.add[0].circle.radius"}));
  EXPECT_EQ(names(), (std::vector<std::string>{"B1", "TFR"}));
  EXPECT_EQ(session.State()["uavs"][0]["target"].dump(), "[60.0,0.0]");

  // The fix log's create document reads back to the same obstacles.
  const live::SessionSpecParse parsed = live::ParseSessionSpec(Json::parse(R"({"obstacle_epsilon": 0.001,
      "obstacles": [{"name": "B1", "polygon": [[20, 10], [40, 10], [40, 30]], "holes": [[[25, 12], [30, 12], [30, 15]]], "buffer": 1}],
      "uavs": [{"id": "A", "target": [60, 0], "on_arrival": "hover"}]})"), 64);
  ASSERT_TRUE(parsed.spec);
  const live::SessionSpecParse again = live::ParseSessionSpec(Json::parse(live::SessionSpecToJson(*parsed.spec).dump()), 64);
  ASSERT_TRUE(again.spec);
  ASSERT_EQ(again.spec->settings.obstacles.size(), 1u);
  EXPECT_EQ(again.spec->settings.obstacles[0].outer, parsed.spec->settings.obstacles[0].outer);
  EXPECT_EQ(again.spec->settings.obstacles[0].holes, parsed.spec->settings.obstacles[0].holes);
  EXPECT_EQ(again.spec->settings.obstacle_epsilon, 0.001);
  EXPECT_EQ(again.spec->uavs[0].on_arrival, OnArrival::kHover);
}

// A patch is checked as a create is, from the session's own settings: a budget (exclusive with
// an obstacle_epsilon given) takes an obstacle, a UAV and a target, and its account carries on.
TEST(LiveSession, APatchOfABudgetedSessionKeepsItsBudget) {
  live::Session session = MakeSession(R"({"risk": {"mission": 0.01},
      "uavs": [{"id": "A", "target": [60, 0]}, {"id": "B", "target": [0, 2]}]})");
  const live::StepAnswer first = session.Step({{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0), Fix("B", 60.0, 2.0)}}});
  ASSERT_EQ(first.outcome, live::StepOutcome::kAnswered);
  const live::PatchAnswer patch = session.Patch(Json::parse(R"({"obstacles": {"add": [{"name": "mast", "circle": {"center": [30, 30], "radius": 2}}]},
      "join": [{"id": "C", "target": [30, -20]}], "targets": [{"id": "A", "target": [60, 4]}]})"));
  std::vector<std::string> paths;
  for (const FieldError& e : patch.errors) paths.push_back(e.path + ": " + e.message);
  EXPECT_EQ(paths, std::vector<std::string>{});
  const json::Document state = session.State();
  EXPECT_EQ(state["risk"]["budget"]["mission"], 0.01);
  EXPECT_FALSE(state.contains("epsilon"));
  ASSERT_EQ(state["obstacles"].size(), 1u);
  const live::StepAnswer second =
      session.Step({{"step", 1}, {"fixes", {Fix("A", 5.0, 0.0), Fix("B", 55.0, 2.0), Fix("C", 30.0, 20.0)}}});
  ASSERT_EQ(second.outcome, live::StepOutcome::kAnswered);
  const json::Document& budget = second.document["risk"]["budget"];
  EXPECT_EQ(budget["mission"], 0.01);
  // What is left is delta less each step's ledger, at most its share.
  double charged = 0.0;
  for (const json::Document* answer : {&first.document, &second.document})
    charged += std::min((*answer)["risk"]["step"].get<double>(), (*answer)["risk"]["budget"]["share"].get<double>());
  EXPECT_NEAR(budget["remaining"].get<double>(), 0.01 - charged, 1e-15);
  EXPECT_LE(budget["step_epsilon"].get<double>(), budget["share"].get<double>());
}

TEST(LiveSession, ASessionWithoutAirspaceAnswersAsBefore) {
  live::Session session = MakeSession(R"({"planner": {"method": "none"}, "uavs": [{"id": "A", "target": [60, 0]}]})");
  const live::StepAnswer step = session.Step({{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0)}}});
  ASSERT_EQ(step.outcome, live::StepOutcome::kAnswered);
  EXPECT_FALSE(step.document["uavs"][0].contains("next_waypoint"));
  EXPECT_FALSE(session.State().contains("obstacles"));
  EXPECT_FALSE(live::SessionSpecToJson(live::ParseSessionSpec(Json::parse(R"({"uavs": [{"id": "A", "target": [60, 0]}]})"), 64).spec.value())
                   .contains("obstacle_epsilon"));
}

TEST(LiveSession, AJamIsADeadlockAtTheStepAMissionEndsWithOne) {
  const char* const uavs = R"("uavs": [{"id": "A", "start": [0, 0], "target": [20, 0]}, {"id": "B", "start": [40, 0], "target": [20, 0]}])";
  const json::ScenarioParse mission = json::ParseScenario(Json::parse(
      std::string(R"({"max_steps": 200, "arrival_priority": false, "stall_steps": 5, "output": {"trajectories": false}, )") + uavs + "}"));
  ASSERT_TRUE(mission.scenario);
  std::vector<Json> bodies;
  MissionControl control;
  control.observe_fixes = [&](int step, const std::vector<std::optional<Vec2>>& fixes) {
    bodies.push_back(Json::parse(live::FixLogStep(step, mission.scenario->uavs, fixes).dump()));
  };
  const MissionResult result = RunMission(*mission.scenario, control);
  ASSERT_EQ(result.status, MissionStatus::kDeadlock);
  ASSERT_EQ(bodies.size(), static_cast<std::size_t>(result.steps));

  live::Session session = MakeSession(std::string(R"({"arrival_priority": false, "stall_steps": 5, )") + uavs + "}");
  Json last;
  for (std::size_t step = 0; step < bodies.size(); ++step) {
    const live::StepAnswer answer = session.Step(bodies[step]);
    ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered) << step;
    EXPECT_EQ(answer.document["status"], step + 1 == bodies.size() ? "deadlock" : "flying") << "step " << step;
    last = answer.document;
  }
  EXPECT_EQ(last["stalled_steps"], 5);
  EXPECT_EQ(session.State()["status"], "deadlock");
  EXPECT_EQ(session.State()["stall_steps"], 5);
  EXPECT_EQ(session.State()["arrival_priority"], false);

  ASSERT_TRUE(session.Patch(Json::parse(R"({"targets": [{"id": "A", "target": [-20, 0]}, {"id": "B", "target": [60, 0]}]})"))
                  .errors.empty());
  Json fixes = Json::array();
  for (const Json& uav : last["uavs"]) fixes.push_back({{"id", uav["id"]}, {"position", uav["estimate"]}});
  const live::StepAnswer moved = session.Step({{"step", bodies.size()}, {"fixes", fixes}});
  ASSERT_EQ(moved.outcome, live::StepOutcome::kAnswered);
  EXPECT_EQ(moved.document["status"], "flying");
  EXPECT_EQ(moved.document["stalled_steps"], 0);
}

TEST(LiveSession, TheCreateDocumentNamesEveryBadField) {
  const live::SessionSpecParse parsed = live::ParseSessionSpec(
      Json::parse(R"({"epsilon": 2, "seed": 4, "planner": {"method": "fast"},
                      "uavs": [{"id": "A", "target": [0, "x"], "sigma": -1}, {"id": "A", "target": [1, 1]}, {"target": [1, 1]}]})"),
      64);
  ASSERT_FALSE(parsed.spec);
  std::set<std::string> paths;
  for (const FieldError& e : parsed.errors) paths.insert(e.path);
  for (const char* path : {"seed", "epsilon", "planner.method", "uavs[0].target", "uavs[0].sigma", "uavs[1].id", "uavs[2].id"})
    EXPECT_TRUE(paths.count(path)) << path;
}

// A hostile create document: a 100,000-character unknown key and the same 100,000-character id
// twice. Each error still names its field, and quotes at most a line of the client's text.
TEST(LiveSession, ErrorsQuoteAHugeKeyOrIdInALine) {
  const std::string huge(100000, 'k');
  Json document = Json::parse(R"({"epsilon": 0.01, "uavs": [{"target": [1, 1]}, {"target": [5, 5]}]})");
  document[huge] = 1;
  document["uavs"][0]["id"] = huge;
  document["uavs"][1]["id"] = huge;
  document["uavs"][1][huge] = 2;
  const live::SessionSpecParse parsed = live::ParseSessionSpec(document, 64);
  ASSERT_FALSE(parsed.spec);
  std::set<std::string> paths;
  for (const FieldError& e : parsed.errors) {
    paths.insert(e.path.substr(0, e.path.find('k')));
    EXPECT_LT(e.message.size(), 300u) << e.path.substr(0, 80);
    EXPECT_LT(e.path.size(), 100u);
  }
  EXPECT_TRUE(paths.count("")) << "the unknown top-level key";
  EXPECT_TRUE(paths.count("uavs[1].")) << "the unknown key of uavs[1]";
  EXPECT_TRUE(paths.count("uavs[1].id")) << "the repeated id";
}

// ---- the closed loop ----

struct Recording {
  Json result;
  std::vector<Json> log;  // header, then one step body per line
};

Recording Record(const std::string& scenario, const std::string& extra, const std::string& tag) {
  const std::string dir = testing::TempDir();
  const std::string result = dir + "/live_" + tag + ".json", log = dir + "/live_" + tag + ".jsonl";
  EXPECT_EQ(Shell(std::string(ECASO_BINARY) + " run " + scenario + " " + extra + " -o " + result + " --record-fixes " + log), 0);
  return {Json::parse(ReadFile(result)), ReadJsonLines(log)};
}

// Every command the simulation flew must be in the answers, bit for bit, and nothing else.
void ExpectSameAsSimulation(const Json& result, const std::vector<Json>& answers) {
  std::map<std::string, const Json*> paths;
  std::size_t commands = 0;
  for (const Json& t : result["trajectories"]) {
    paths[t["id"]] = &t;
    commands += t["velocity"].size();
  }
  ASSERT_EQ(answers.size(), result["steps"].get<std::size_t>());
  std::size_t seen = 0;
  for (const Json& answer : answers) {
    const std::size_t step = answer["step"].get<std::size_t>();
    for (const Json& uav : answer["uavs"]) {
      const Json& path = *paths.at(uav["id"]);
      ASSERT_LT(step, path["velocity"].size());
      EXPECT_EQ(uav["velocity"][0].get<double>(), path["velocity"][step][0].get<double>()) << uav["id"] << " step " << step;
      EXPECT_EQ(uav["velocity"][1].get<double>(), path["velocity"][step][1].get<double>()) << uav["id"] << " step " << step;
      EXPECT_EQ(uav["estimate"][0].get<double>(), path["estimate"][step][0].get<double>()) << uav["id"] << " step " << step;
      EXPECT_EQ(uav["estimate"][1].get<double>(), path["estimate"][step][1].get<double>()) << uav["id"] << " step " << step;
      // The simulation marks arrival at the end of the step whose command reaches the target.
      EXPECT_EQ(uav["arrived"].get<bool>(), step + 1 == path["velocity"].size() && step + 1 < result["steps"].get<std::size_t>() + 1 &&
                                                 result["status"] == "completed")
          << uav["id"] << " step " << step;
      ++seen;
    }
  }
  EXPECT_EQ(seen, commands);
}

std::vector<Json> Replay(const std::string& log_path, const std::string& tag) {
  const std::string out = testing::TempDir() + "/live_" + tag + ".answers.jsonl";
  EXPECT_EQ(Shell(std::string(ECASO_BINARY) + " replay " + log_path + " -o " + out), 0);
  return ReadJsonLines(out);
}

const char* const kClosedLoopCases[][3] = {
    {"examples/paper-8uav.json", "--method linearized", "paper_linearized"},
    {"tests/fixtures/head-on-filter-diagnostics.scenario.json", "", "head_on_filter_miqp"},
};

TEST(ClosedLoop, ReplayGivesTheSimulatedVelocitiesAndEstimates) {
  for (const auto& c : kClosedLoopCases) {
    SCOPED_TRACE(c[2]);
    const Recording recording = Record(std::string(ECASO_SOURCE_DIR) + "/" + c[0], c[1], c[2]);
    ASSERT_EQ(recording.result["status"], "completed");
    ExpectSameAsSimulation(recording.result, Replay(testing::TempDir() + "/live_" + c[2] + ".jsonl", c[2]));
  }
}

TEST(ClosedLoop, ReplayNamesTheLineOfABadStep) {
  const std::string log = testing::TempDir() + "/live_bad.jsonl";
  {
    std::ofstream out(log);
    out << R"({"ecaso_fix_log": 1, "session": {"planner": {"method": "none"}, "uavs": [{"id": "A", "target": [9, 0]}]}})" << "\n"
        << R"({"step": 0, "fixes": [{"id": "A", "position": [0, 0]}]})" << "\n"
        << R"({"step": 2, "fixes": []})" << "\n";
  }
  const std::string err = testing::TempDir() + "/live_bad.err";
  const int status = std::system((std::string(ECASO_BINARY) + " replay " + log + " -o /dev/null 2>" + err).c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2);
  EXPECT_NE(ReadFile(err).find(log + ":3: step must be the next step, 1 (got 2)"), std::string::npos) << ReadFile(err);
}

TEST(ClosedLoop, TheHttpSessionGivesTheSimulatedVelocitiesAndEstimates) {
  http::ServeConfig config;
  config.port = 0;
  config.access_log = false;
  config.worker_executable = ECASO_BINARY;
  http::HttpService service(config);
  const int port = service.Bind();
  ASSERT_GT(port, 0);
  std::thread server([&] { service.Run(); });
  struct Stopper {
    http::HttpService& service;
    std::thread& thread;
    ~Stopper() {
      service.Stop();
      if (thread.joinable()) thread.join();
    }
  } stopper{service, server};

  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(120, 0);
  for (const auto& c : kClosedLoopCases) {
    SCOPED_TRACE(c[2]);
    const Recording recording = Record(std::string(ECASO_SOURCE_DIR) + "/" + c[0], c[1], std::string(c[2]) + "_http");
    ASSERT_GE(recording.log.size(), 2u);
    const auto created = client.Post("/v1/sessions", recording.log[0]["session"].dump(), "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    const std::string location = created->get_header_value("Location");
    ASSERT_EQ(location, "/v1/sessions/" + Json::parse(created->body)["id"].get<std::string>());
    std::vector<Json> answers;
    std::string last_body;
    for (std::size_t i = 1; i < recording.log.size(); ++i) {
      const auto stepped = client.Post(location + "/steps", recording.log[i].dump(), "application/json");
      ASSERT_TRUE(stepped);
      ASSERT_EQ(stepped->status, 200) << stepped->body;
      answers.push_back(Json::parse(stepped->body));
      last_body = stepped->body;
    }
    ExpectSameAsSimulation(recording.result, answers);
    // A retry of the last step gets the same bytes; the session then ends.
    const auto resent = client.Post(location + "/steps", recording.log.back().dump(), "application/json");
    ASSERT_TRUE(resent);
    EXPECT_EQ(resent->status, 200);
    EXPECT_EQ(resent->body, last_body);
    const auto deleted = client.Delete(location);
    ASSERT_TRUE(deleted);
    EXPECT_EQ(deleted->status, 204);
    const auto gone = client.Get(location);
    ASSERT_TRUE(gone);
    EXPECT_EQ(gone->status, 404);
  }
}

}  // namespace
}  // namespace ecaso

namespace ecaso {
namespace {

// A non-cooperative UAV in a session: its track (from fixes and a velocity report) is answered
// under `intruders`, with no command; a cooperative UAV that heads into it gets a row; a velocity
// report for a cooperative UAV, and a new target for the intruder, are refused by field.
TEST(LiveSession, ANonCooperativeUavIsTrackedAndAvoidedButNotCommanded) {
  live::Session session = MakeSession(R"({"uavs": [{"id": "A", "target": [100, 0]},
      {"id": "X", "target": [0, 0], "cooperative": false, "v_max": 5}]})");
  const live::StepAnswer first = session.Step(
      {{"step", 0}, {"fixes", {Fix("A", 0.0, 0.0), {{"id", "X"}, {"position", {30.0, 0.0}}, {"velocity", {-5.0, 0.0}}}}}});
  ASSERT_EQ(first.outcome, live::StepOutcome::kAnswered);
  ASSERT_EQ(first.document["uavs"].size(), 1u);
  EXPECT_EQ(first.document["uavs"][0]["id"], "A");
  ASSERT_EQ(first.document["intruders"].size(), 1u);
  const Json& x = first.document["intruders"][0];
  EXPECT_EQ(x["id"], "X");
  // Started from the report itself: velocity -5 m/s along x.
  EXPECT_DOUBLE_EQ(x["velocity_estimate"][0].get<double>(), -5.0);
  EXPECT_EQ(x["avoided_by"].get<int>(), 1);
  EXPECT_EQ(first.document["rules"]["intruder"].get<int>(), 1);
  // Head-on at 10 m/s closing from 30 m: A does not fly straight at it.
  const Json& a = first.document["uavs"][0];
  EXPECT_LT(a["velocity"][0].get<double>(), 5.0 - 1e-6);

  const live::StepAnswer bad = session.Step({{"step", 1},
                                             {"fixes", {{{"id", "A"}, {"position", {5.0, 0.0}}, {"velocity", {5.0, 0.0}}}}}});
  ASSERT_EQ(bad.outcome, live::StepOutcome::kInvalid);
  EXPECT_EQ(bad.errors.at(0).path, "fixes[0].velocity");
  const live::PatchAnswer patch = session.Patch({{"targets", {{{"id", "X"}, {"target", {1.0, 1.0}}}}}});
  ASSERT_FALSE(patch.errors.empty());
  EXPECT_EQ(patch.errors[0].path, "targets[0].id");
  EXPECT_EQ(session.State()["uavs"][1]["cooperative"], false);
}

}  // namespace
}  // namespace ecaso
