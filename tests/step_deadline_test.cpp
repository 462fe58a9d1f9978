// A live session's step_deadline: a step that cannot fit still answers a plan that keeps the
// chance constraint, and says how it was cut. Safety is checked here from the answer alone:
// every pair of UAVs, brute force, the least distance of the estimates' linear motion over the
// step, and the Rice-law collision probability integrated numerically.
#include "controller/clock_for_testing.h"
#include "ecaso/validation.h"
#include "json_codec.h"
#include "live_session.h"
#include "step_record.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <string>

namespace ecaso {
namespace {

using Json = nlohmann::json;

constexpr double kTau = 1.0;
constexpr double kEpsilon = 0.01;
constexpr double kBodies = 1.0;  // r_a + r_b at the default radius 0.5 m

// Every pair listed (`pairs: "all"`), so that ExpectSafe knows each unlisted pair is out of the plan.
live::Session MakeSession(Json document, int max_uavs = 1024) {
  document["pairs"] = "all";
  const live::SessionSpecParse parsed = live::ParseSessionSpec(document, max_uavs);
  EXPECT_TRUE(parsed.spec) << (parsed.errors.empty() ? "" : parsed.errors[0].message);
  return live::Session("deadline", parsed.spec.value(), max_uavs);
}

// The answer as the client reads it.
Json Plain(const json::Document& document) { return Json::parse(json::Dump(document)); }

Vec2 At(const Json& point) { return {point[0].get<double>(), point[1].get<double>()}; }

// P(|mu + N(0, s^2 I)| < D): the Rice CDF, by Simpson's rule over its density.
double CollisionProbability(double mu, double s, double d) {
  const int n = 2000;
  const double h = d / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double r = i * h;
    const double density = r / (s * s) * std::exp(-(r * r + mu * mu) / (2 * s * s)) * std::cyl_bessel_i(0.0, r * mu / (s * s));
    sum += density * (i == 0 || i == n ? 1 : i % 2 ? 4 : 2);
  }
  return sum * h / 3.0;
}

// The distance at which that probability is epsilon (it falls as mu grows), by bisection; one per
// relative sigma of the answer.
double ProbabilityBound(double s, std::map<double, double>& cache) {
  const auto it = cache.find(s);
  if (it != cache.end()) return it->second;
  double low = 0.0, high = kBodies + 20.0 * s;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (low + high);
    (CollisionProbability(mid, s, kBodies) > kEpsilon ? low : high) = mid;
  }
  return cache[s] = high;
}

// Least |d + f w| over f in [0, 1].
double LeastDistance(const Vec2& d, const Vec2& w) {
  const double f = w.squaredNorm() > 0 ? std::clamp(-d.dot(w) / w.squaredNorm(), 0.0, 1.0) : 0.0;
  return (d + f * w).norm();
}

// Every pair of the answer, brute force over all UAVs: a listed pair that starts outside its
// required distance stays outside it over the whole step, with its collision probability at
// the step's end and midpoint within epsilon; one inside does not close; an unlisted pair stays
// farther apart than any listed requirement. Every speed is within v_max.
void ExpectSafe(const Json& answer, double v_max) {
  const Json& uavs = answer["uavs"];
  std::map<std::string, std::size_t> index;
  for (std::size_t k = 0; k < uavs.size(); ++k) {
    index[uavs[k]["id"].get<std::string>()] = k;
    EXPECT_LE(At(uavs[k]["velocity"]).norm(), v_max) << uavs[k]["id"];
  }
  std::map<std::pair<std::size_t, std::size_t>, Json> listed;
  double largest_required = kBodies;
  for (const Json& p : answer["pairs"]) {
    std::size_t a = index.at(p["a"].get<std::string>()), b = index.at(p["b"].get<std::string>());
    listed[{std::min(a, b), std::max(a, b)}] = p;
    largest_required = std::max(largest_required, p["required"].get<double>());
  }
  int checked = 0;
  std::map<double, double> bounds;
  for (std::size_t a = 0; a < uavs.size(); ++a) {
    for (std::size_t b = a + 1; b < uavs.size(); ++b) {
      const Vec2 d = At(uavs[a]["estimate"]) - At(uavs[b]["estimate"]);
      const Vec2 w = (At(uavs[a]["velocity"]) - At(uavs[b]["velocity"])) * kTau;
      const auto it = listed.find({a, b});
      if (it == listed.end()) {
        EXPECT_GE(LeastDistance(d, w), largest_required) << uavs[a]["id"] << " " << uavs[b]["id"] << " (not listed)";
        continue;
      }
      const double required = it->second["required"].get<double>();
      const double s = it->second["sigma"].get<double>();
      if (d.norm() < required) {
        EXPECT_GE(d.dot(w), -1e-9) << uavs[a]["id"] << " " << uavs[b]["id"] << " closes inside its circle";
        continue;
      }
      EXPECT_GE(LeastDistance(d, w), required - 1e-6) << uavs[a]["id"] << " " << uavs[b]["id"];
      // P(collision) <= epsilon over the whole step: the least distance is past the bound.
      EXPECT_GE(LeastDistance(d, w), ProbabilityBound(s, bounds) - 1e-6) << uavs[a]["id"] << " " << uavs[b]["id"];
      ++checked;
    }
  }
  EXPECT_GT(checked + static_cast<int>(listed.size()), 0);
}

Json Ring(int count, double spacing) {
  Json uavs = Json::array();
  const double radius = spacing * count / (2 * M_PI);
  for (int k = 0; k < count; ++k) {
    const double a = 2 * M_PI * k / count;
    const Vec2 start(radius * std::cos(a), radius * std::sin(a));
    uavs.push_back({{"id", "R" + std::to_string(k)}, {"start", {start.x(), start.y()}}, {"target", {-start.x(), -start.y()}}});
  }
  return uavs;
}

// A crowded swap (circle-64, whose swap plan's search alone takes far longer than a millisecond)
// under the least step_deadline: every step is cut, and every answer keeps the rows.
TEST(StepDeadline, ACrowdedSwapUnderATinyDeadlineAnswersSafePlansAndSaysItWasCut) {
  const Json uavs = Ring(64, 6.0);
  live::Session session = MakeSession({{"tau", kTau}, {"epsilon", kEpsilon}, {"step_deadline", kMinStepDeadline}, {"uavs", uavs}});
  EXPECT_EQ(Plain(session.State())["step_deadline"], kMinStepDeadline);
  std::mt19937_64 rng(4242);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Vec2> truth;
  for (const Json& u : uavs) truth.push_back(At(u["start"]));
  for (int step = 0; step < 4; ++step) {
    Json fixes = Json::array();
    for (std::size_t k = 0; k < truth.size(); ++k)
      fixes.push_back({{"id", uavs[k]["id"]}, {"position", {truth[k].x() + noise(rng), truth[k].y() + noise(rng)}}});
    const live::StepAnswer step_answer = session.Step({{"step", step}, {"fixes", fixes}});
    ASSERT_EQ(step_answer.outcome, live::StepOutcome::kAnswered);
    const Json answer = Plain(step_answer.document);
    const Json& solver = answer["solver"];
    SCOPED_TRACE("step " + std::to_string(step) + ": " + solver.dump());
    if (step == 0) {
      EXPECT_TRUE(solver["deadline_hit"].get<bool>());
      EXPECT_TRUE(solver["deadline_fallback"].is_string());
    }
    EXPECT_EQ(solver["deadline_hit"].get<bool>(), solver["deadline_fallback"].is_string());
    ExpectSafe(answer, 5.0);
    for (std::size_t k = 0; k < truth.size(); ++k) truth[k] += At(answer["uavs"][k]["velocity"]) * kTau;
  }
}

// A session flown on fixes of its truth plus seeded unit noise, each UAV moved by its answer.
struct Flight {
  std::vector<Json> bodies;
  std::vector<std::string> answers, records;
  int cut = 0;  // steps whose answer says the deadline was hit
};

Flight FlyWithNoise(live::Session& live, const Json& uavs, int steps, std::uint64_t seed) {
  Flight f;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Vec2> truth;
  for (const Json& u : uavs) truth.push_back(At(u["start"]));
  for (int step = 0; step < steps; ++step) {
    Json fixes = Json::array();
    for (std::size_t k = 0; k < truth.size(); ++k)
      fixes.push_back({{"id", uavs[k]["id"]}, {"position", {truth[k].x() + noise(rng), truth[k].y() + noise(rng)}}});
    f.bodies.push_back({{"step", step}, {"fixes", fixes}});
    const live::StepAnswer answer = live.Step(f.bodies.back());
    EXPECT_EQ(answer.outcome, live::StepOutcome::kAnswered);
    if (answer.outcome != live::StepOutcome::kAnswered) return f;
    f.answers.push_back(live::JsonLine(answer.document));
    f.records.push_back(live::EncodeStepRecord(live.last_record()));
    const Json plain = Plain(answer.document);
    f.cut += plain["solver"]["deadline_hit"].get<bool>();
    // By id: an answer lists only the UAVs still flying.
    for (const Json& u : plain["uavs"])
      for (std::size_t k = 0; k < truth.size(); ++k)
        if (uavs[k]["id"] == u["id"]) truth[k] += At(u["velocity"]) * kTau;
  }
  return f;
}

// Feeds the flight's bodies and records (through their text, as the store keeps them) to a new
// session: each answer must be the one given, byte for byte, and so, if asked, each new record.
void ExpectReplayed(live::Session& rebuilt, const Flight& f, bool same_records) {
  ASSERT_EQ(f.answers.size(), f.bodies.size());
  for (std::size_t k = 0; k < f.bodies.size(); ++k) {
    const std::optional<RecordedStep> record = live::DecodeStepRecord(f.records[k]);
    ASSERT_TRUE(record) << f.records[k];
    const live::StepAnswer answer = rebuilt.Step(f.bodies[k], &*record);
    ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered);
    EXPECT_EQ(live::JsonLine(answer.document), f.answers[k]) << "step " << k;
    if (same_records) {
      EXPECT_EQ(live::EncodeStepRecord(rebuilt.last_record()), f.records[k]) << "step " << k;
    }
  }
}

// A session rebuilt from its step bodies and their records (as the store keeps them, through
// their text) is the one that answered, although the clock cut its steps: every answer again
// byte for byte, wall-clock fields included, and the same state after.
TEST(StepDeadline, StepsCutByTheClockAreReplayedFromTheirRecordsAsTheyWereAnswered) {
  const Json uavs = Ring(64, 6.0);
  const Json create = {{"tau", kTau}, {"epsilon", kEpsilon}, {"step_deadline", kMinStepDeadline}, {"uavs", uavs}};
  live::Session live = MakeSession(create);
  const Flight flight = FlyWithNoise(live, uavs, 6, 77);
  EXPECT_GT(flight.cut, 0) << "the clock cut no step";
  live::Session rebuilt = MakeSession(create);
  ExpectReplayed(rebuilt, flight, true);
  EXPECT_EQ(json::Dump(rebuilt.State()), json::Dump(live.State()));
}

// Under a mission budget a step over its share is planned again; a re-plan the clock cuts (here
// the first, by the engine's test hook: no timing race) follows a first plan made in time. The
// rebuilt session plans that first one again and takes the cut one from the record: every
// answer byte for byte, each step's epsilon included, and the same state after.
TEST(StepDeadline, AStepWhoseBudgetReplanTheClockCutIsReplayedAsItWasAnswered) {
  // circle-8 (radius 5 K / (2 pi) + 20 m), planned at the filter's sigma: its ledger then comes
  // close to each step's share, and some steps are planned again. Under the largest deadline
  // only the hook cuts.
  const Json create = {{"tau", kTau},
                       {"step_deadline", kMaxStepDeadline},
                       {"risk", {{"mission", 0.3}}},
                       {"planner", {{"uncertainty", "filter"}}},
                       {"uavs", Ring(8, 5.0 + 5.0 * M_PI)}};
  Flight flight;
  std::string state;
  {
    live::Session live = MakeSession(create);
    // Reset on leaving the block, a failed assertion's return included.
    struct ClockOut {
      ClockOut() { internal::clock_out_at_solve = 1; }
      ~ClockOut() { internal::clock_out_at_solve = -1; }
    } const clock_out;
    flight = FlyWithNoise(live, create["uavs"], 12, 91);
    state = json::Dump(live.State());
  }
  EXPECT_GT(flight.cut, 0) << "no step was planned again";
  live::Session rebuilt = MakeSession(create);
  ExpectReplayed(rebuilt, flight, false);
  EXPECT_EQ(json::Dump(rebuilt.State()), state);
}

// A record reads back to the same bits, non-finite values included; other text is refused.
TEST(StepDeadline, AStepRecordReadsBackBitForBit) {
  RecordedStep record;
  record.solve_ms = 0.1 + 0.2;
  record.swap_plan_rungs = 2;
  StepSolution solution;
  solution.status = SolveStatus::kFallback;
  solution.detail = {7, "qp: stopped", "previous velocities"};
  solution.velocities = {Vec2(1.0 / 3.0, -0.0), Vec2(5e-324, -1.7976931348623157e308)};
  solution.objective = std::numeric_limits<double>::infinity();
  solution.gap = std::nan("");
  solution.nodes = 3;
  solution.iterations = 41;
  solution.clusters = 2;
  solution.largest_cluster = 9;
  solution.wall_clock_hit = true;
  solution.clock_previous = 4;
  solution.clock_hovering = 5;
  record.solution = solution;
  record.solution_replan = 2;
  const std::optional<RecordedStep> back = live::DecodeStepRecord(live::EncodeStepRecord(record));
  ASSERT_TRUE(back);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(back->solve_ms), std::bit_cast<std::uint64_t>(record.solve_ms));
  EXPECT_EQ(back->swap_plan_rungs, 2);
  ASSERT_TRUE(back->solution);
  const StepSolution& s = *back->solution;
  EXPECT_EQ(s.status, SolveStatus::kFallback);
  EXPECT_EQ(s.detail.code, 7);
  EXPECT_EQ(s.detail.message, "qp: stopped");
  EXPECT_EQ(s.detail.stage, "previous velocities");
  ASSERT_EQ(s.velocities.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k)
    for (int axis = 0; axis < 2; ++axis)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(s.velocities[k][axis]), std::bit_cast<std::uint64_t>(solution.velocities[k][axis]));
  EXPECT_TRUE(std::isinf(s.objective) && s.objective > 0);
  EXPECT_TRUE(std::isnan(s.gap));
  EXPECT_EQ(s.nodes, 3);
  EXPECT_EQ(s.iterations, 41);
  EXPECT_EQ(s.clusters, 2);
  EXPECT_EQ(s.largest_cluster, 9);
  EXPECT_TRUE(s.wall_clock_hit);
  EXPECT_FALSE(s.budget_hit);
  EXPECT_EQ(s.clock_previous, 4);
  EXPECT_EQ(s.clock_hovering, 5);
  EXPECT_EQ(back->solution_replan, 2);
  EXPECT_FALSE(live::DecodeStepRecord("{}"));
  EXPECT_FALSE(live::DecodeStepRecord("not json"));
  EXPECT_FALSE(live::DecodeStepRecord(R"({"solve_ms": 1, "solution": {"status": "fine"}})"));
}

// Two UAVs fly side by side, planned in time; then a crowd joins within reach of them, so that
// one cluster holds all and cannot be planned within the deadline. The pair keeps its previous
// commands, which hold every row of the step (the crowd hovers: its previous commands are none).
TEST(StepDeadline, AClusterThatCannotFitFliesItsPreviousCommandsWhenTheyKeepTheRows) {
  const Json pair = Json::array({{{"id", "A"}, {"start", {0.0, 0.0}}, {"target", {400.0, 0.0}}},
                                 {{"id", "B"}, {"start", {0.0, 8.0}}, {"target", {400.0, 8.0}}}});
  live::Session session = MakeSession({{"tau", kTau}, {"epsilon", kEpsilon}, {"step_deadline", 0.005}, {"uavs", pair}});
  std::vector<Vec2> truth = {{0.0, 0.0}, {0.0, 8.0}};
  const live::StepAnswer first_answer = session.Step({{"step", 0}, {"fixes", {{{"id", "A"}, {"position", {0.0, 0.0}}}, {{"id", "B"}, {"position", {0.0, 8.0}}}}}});
  ASSERT_EQ(first_answer.outcome, live::StepOutcome::kAnswered);
  const Json first = Plain(first_answer.document);
  if (first["solver"]["deadline_hit"].get<bool>()) GTEST_SKIP() << "the machine could not plan two UAVs within 5 ms";
  ASSERT_GT(At(first["uavs"][0]["velocity"]).norm(), 1.0);
  for (std::size_t k = 0; k < 2; ++k) truth[k] += At(first["uavs"][k]["velocity"]) * kTau;
  // 20 x 20 UAVs 4 m apart, 18 m below the pair's line, each bound for the far side of the block.
  Json join = Json::array();
  Json fixes = Json::array({{{"id", "A"}, {"position", {truth[0].x(), truth[0].y()}}}, {{"id", "B"}, {"position", {truth[1].x(), truth[1].y()}}}});
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const std::string id = "C" + std::to_string(i * 20 + j);
      const Vec2 p(-38.0 + 4.0 * i, -18.0 - 4.0 * j);
      join.push_back({{"id", id}, {"target", {p.x(), -96.0 - p.y()}}});
      fixes.push_back({{"id", id}, {"position", {p.x(), p.y()}}});
    }
  ASSERT_TRUE(session.Patch({{"join", join}}).errors.empty());
  const live::StepAnswer cut_answer = session.Step({{"step", 1}, {"fixes", fixes}});
  ASSERT_EQ(cut_answer.outcome, live::StepOutcome::kAnswered);
  const Json cut = Plain(cut_answer.document);
  const Json& solver = cut["solver"];
  SCOPED_TRACE(solver.dump());
  ASSERT_TRUE(solver["deadline_hit"].get<bool>());
  EXPECT_EQ(solver["deadline_fallback"], "previous_velocities");
  EXPECT_EQ(solver["deadline_hovering"], 0);
  // The commands as sent the step before: the same numbers, unchanged.
  EXPECT_EQ(cut["uavs"][0]["velocity"], first["uavs"][0]["velocity"]);
  EXPECT_EQ(cut["uavs"][1]["velocity"], first["uavs"][1]["velocity"]);
  for (std::size_t k = 2; k < cut["uavs"].size(); ++k) EXPECT_EQ(cut["uavs"][k]["velocity"], Json::array({0.0, 0.0})) << k;
  ExpectSafe(cut, 5.0);
}

TEST(StepDeadline, DefaultsToHalfTauAndAnUncutStepSaysSo) {
  live::Session session = MakeSession({{"tau", 0.8}, {"uavs", Json::array({{{"id", "A"}, {"target", {10.0, 0.0}}}})}});
  EXPECT_DOUBLE_EQ(Plain(session.State())["step_deadline"].get<double>(), 0.4);
  const live::StepAnswer step_answer = session.Step({{"step", 0}, {"fixes", {{{"id", "A"}, {"position", {0.0, 0.0}}}}}});
  ASSERT_EQ(step_answer.outcome, live::StepOutcome::kAnswered);
  const Json answer = Plain(step_answer.document);
  EXPECT_FALSE(answer["solver"]["deadline_hit"].get<bool>());
  EXPECT_TRUE(answer["solver"]["deadline_fallback"].is_null());
  EXPECT_EQ(answer["solver"]["deadline_hovering"], 0);
}

// The one validation: bounds and types named by the field; a mission refuses the key.
TEST(StepDeadline, BoundsAreCheckedByFieldAndAMissionRefusesIt) {
  const Json uav = Json::array({{{"id", "A"}, {"target", {10.0, 0.0}}}});
  const auto session_error = [&](const Json& value) {
    const live::SessionSpecParse parsed = live::ParseSessionSpec({{"step_deadline", value}, {"uavs", uav}}, 8);
    for (const FieldError& e : parsed.errors)
      if (e.path == "step_deadline") return e.message;
    return std::string();
  };
  EXPECT_EQ(session_error(kMinStepDeadline), "");
  EXPECT_EQ(session_error(kMaxStepDeadline), "");
  EXPECT_NE(session_error(0.0), "");
  EXPECT_NE(session_error(-1.0), "");
  EXPECT_NE(session_error(std::nextafter(kMinStepDeadline, 0.0)), "");
  EXPECT_NE(session_error(std::nextafter(kMaxStepDeadline, 1e9)), "");
  EXPECT_NE(session_error("fast"), "");
  const json::ScenarioParse mission =
      json::ParseScenario({{"step_deadline", 0.5}, {"uavs", Json::array({{{"id", "A"}, {"start", {0.0, 0.0}}, {"target", {10.0, 0.0}}}})}});
  ASSERT_FALSE(mission.errors.empty());
  EXPECT_EQ(mission.errors[0].path, "step_deadline");
  Scenario direct;
  UavSpec a;
  a.id = "A";
  a.target = {10.0, 0.0};
  direct.uavs = {a};
  direct.step_deadline = 0.5;
  const std::vector<FieldError> errors = Validate(direct, ValidationLimits{});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "step_deadline");
}

}  // namespace
}  // namespace ecaso
