// Hostile input, the input half: hostile and degenerate input gets a named error or a correct answer,
// never a crash, a wrap, an internal error or a mission that runs for minutes. Expected values
// come from closed forms, independent quadrature and real result sizes, not from the code.
#include "ecaso/chance.h"
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/validation.h"
#include "http_problem.h"
#include "json_bounded.h"
#include "json_codec.h"
#include "result_size.h"
#include "safety_distance_request.h"

#include <boost/math/distributions/normal.hpp>
#include "shell.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <sys/wait.h>

namespace {

using ecaso::json::JsonFailure;
using ecaso::json::ParseJsonBounded;
using nlohmann::json;

std::string Nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

const char* kTwoUavs = R"({"planner": {"method": "linearized"}, "uavs": [
  {"id": "A", "start": [0, 0], "target": [20, 0]}, {"id": "B", "start": [20, 0], "target": [0, 0]}]})";

bool Names(const std::vector<ecaso::FieldError>& errors, const std::string& path) {
  for (const auto& e : errors)
    if (e.path == path) return true;
  return false;
}

// ---- 1. deep nesting -----------------------------------------------------------------------

TEST(BoundedJson, SixtyFourLevelsParseAndSixtyFiveAreRefused) {
  EXPECT_TRUE(ParseJsonBounded(Nested(64)).document);
  const auto refused = ParseJsonBounded(Nested(65));
  EXPECT_FALSE(refused.document);
  EXPECT_EQ(refused.failure, JsonFailure::kTooDeep);
  // The 65th '[' is at byte 64 (0-based), counted here without the parser.
  EXPECT_NE(refused.errors.at(0).message.find("at byte 64"), std::string::npos) << refused.errors[0].message;
}

TEST(BoundedJson, AHundredThousandNestedArraysUnderAFieldAreAShortNamedError) {
  for (const char* field : {"method", "separation", "miqp_solver"}) {
    const std::string text = std::string(R"({"planner": {")") + field + "\": " + Nested(100000) + "}, \"uavs\": []}";
    const auto parse = ecaso::json::ParseScenarioText(text);
    ASSERT_FALSE(parse.scenario);
    ASSERT_EQ(parse.errors.size(), 1u);
    EXPECT_EQ(parse.errors[0].path, std::string("planner.") + field);
    EXPECT_LT(parse.errors[0].message.size(), 200u) << "never the value itself";
    EXPECT_FALSE(parse.malformed_json) << "valid grammar: 422 over HTTP";
  }
}

TEST(BoundedJson, AnUnknownMiqpSolverIsAnErrorNamingTheFieldAndTheChoices) {
  const auto parse =
      ecaso::json::ParseScenarioText(R"({"planner": {"method": "miqp", "miqp_solver": "cplex"}, "uavs": []})");
  ASSERT_FALSE(parse.scenario);
  ASSERT_TRUE(Names(parse.errors, "planner.miqp_solver"));
  for (const auto& error : parse.errors) {
    if (error.path != "planner.miqp_solver") continue;
    EXPECT_NE(error.message.find("branch-and-bound"), std::string::npos) << error.message;
    EXPECT_NE(error.message.find("bonmin"), std::string::npos) << error.message;
  }
}

TEST(BoundedJson, BracketsInsideStringsDoNotCount) {
  const std::string text = "{\"name\": \"" + std::string(1000, '[') + "\\\"[\", \"x\": " + Nested(64) + "}";
  const auto parse = ParseJsonBounded(text);
  EXPECT_FALSE(parse.document);  // 64 arrays inside the object: 65 levels
  EXPECT_NE(parse.errors.at(0).message.find("at byte " + std::to_string(text.find(": [") + 2 + 63)),
            std::string::npos)
      << parse.errors[0].message;
}

TEST(BoundedJson, MessagesQuoteAtMostSixtyCharactersOfAValue) {
  const std::string huge(1 << 20, 'x');
  const auto parse = ecaso::json::ParseScenarioText(R"({"planner": {"method": ")" + huge + R"("}, "uavs": []})");
  ASSERT_TRUE(Names(parse.errors, "planner.method"));
  for (const auto& e : parse.errors) EXPECT_LT(e.message.size(), 300u);
  EXPECT_LE(ecaso::json::Excerpt(json(huge)).size(), ecaso::json::kMaxQuoteChars + 3);
  EXPECT_LE(ecaso::json::Excerpt(json::parse(Nested(64))).size(), ecaso::json::kMaxQuoteChars + 3);
  // An unknown key a megabyte long is named by its head only.
  const auto unknown = ecaso::json::ParseScenarioText("{\"" + huge + "\": 1, \"uavs\": []}");
  ASSERT_FALSE(unknown.errors.empty());
  EXPECT_LT(unknown.errors[0].message.size(), 300u);
}

// A megabyte of empty objects in one array, the most objects an HTTP body holds, parses whole,
// and a break in the last one is named by its index. (nlohmann's callback parser scans the
// enclosing array at each object's end, quadratic in the array's length.)
TEST(BoundedJson, AMebibyteArrayOfEmptyObjectsParsesAndABreakInTheLastIsNamed) {
  const int count = 300000;
  std::string text = "[";
  for (int i = 0; i < count; ++i) text += i ? ",{}" : "{}";
  const auto parse = ParseJsonBounded(text + "]");
  ASSERT_TRUE(parse.document);
  EXPECT_EQ(parse.document->size(), static_cast<std::size_t>(count));
  const auto broken = ParseJsonBounded(text + ",{]");
  EXPECT_EQ(broken.failure, JsonFailure::kMalformed);
  EXPECT_EQ(broken.errors.at(0).path, "[" + std::to_string(count) + "]");
  const auto overflow = ParseJsonBounded(R"({"uavs": [{}, {}, {"radius": 1e400}]})");
  EXPECT_EQ(overflow.failure, JsonFailure::kNumberOverflow);
  EXPECT_EQ(overflow.errors.at(0).path, "uavs[2].radius");
}

// ---- 2. numbers beyond range ---------------------------------------------------------------

TEST(BoundedJson, ANumberBeyondDoubleRangeNamesItsField) {
  const auto parse = ParseJsonBounded(R"({"planner": {"margin": 1e400}})");
  EXPECT_EQ(parse.failure, JsonFailure::kNumberOverflow);
  EXPECT_EQ(parse.errors.at(0).path, "planner.margin");
  EXPECT_EQ(parse.errors[0].message.find("json.exception"), std::string::npos);
}

TEST(ScenarioIntegers, TwoToTheSixtyFourIsANamedErrorNotZero) {
  const auto at = [](const std::string& key, const std::string& literal) {
    std::string text = kTwoUavs;
    text.insert(1, "\"" + key + "\": " + literal + ", ");
    return ecaso::json::ParseScenarioText(text);
  };
  const auto wrapped = at("seed", "18446744073709551616");
  EXPECT_FALSE(wrapped.scenario);
  EXPECT_TRUE(Names(wrapped.errors, "seed"));
  const auto largest = at("seed", "18446744073709551615");
  ASSERT_TRUE(largest.scenario);
  EXPECT_EQ(largest.scenario->seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_TRUE(Names(at("seed", "-1").errors, "seed"));
  EXPECT_TRUE(Names(at("seed", "1.8446744073709552e19").errors, "seed"));
  // Every int field, at 2^64, at 2^63 and at -2^63 - 1: a named error, never a wrap into range.
  for (const char* key : {"max_steps", "stall_steps"})
    for (const char* literal : {"18446744073709551616", "9223372036854775808", "-9223372036854775809", "4294967297"})
      EXPECT_TRUE(Names(at(key, literal).errors, key)) << key << " = " << literal;
  for (const char* key : {"faces", "max_iterations", "node_limit", "tree_iteration_limit"})
    for (const char* literal : {"18446744073709551616", "9223372036854775808", "-9223372036854775809", "4294967297"}) {
      std::string text = kTwoUavs;
      text.replace(text.find("\"method\""), 0, std::string("\"") + key + "\": " + literal + ", ");
      EXPECT_TRUE(Names(ecaso::json::ParseScenarioText(text).errors, std::string("planner.") + key))
          << key << " = " << literal;
    }
}

// ---- 2. tiny sigma: the flat-edge regime of the chance math ---------------------------------

// P(|z| <= d) for z ~ N((m, 0), s^2 I2), integrating over the second axis: for each y the first
// axis is inside over |x| <= sqrt(d^2 - y^2), a difference of normal CDFs. Exact for any s/d.
double DiscProbabilityBySlices(double m, double s, double d) {
  boost::math::normal normal;
  const int n = 4000;
  const double limit = std::min(d, 12.0 * s), h = 2.0 * limit / n;
  double total = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double y = -limit + i * h;
    const double half = std::sqrt(std::max(0.0, d * d - y * y));
    const double inside = boost::math::cdf(normal, (half - m) / s) - boost::math::cdf(normal, (-half - m) / s);
    const double weight = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    total += weight * inside * boost::math::pdf(normal, y / s) / s;
  }
  return total * h / 3.0;
}

TEST(TinySigma, LambdaHoldsTheRiskAtEpsilonByIndependentQuadrature) {
  const double d = 1.0;
  for (double sigma : {1e-4, 2e-5, 1e-5, 1e-6, 1e-8}) {
    const double s = std::sqrt(2.0) * sigma;
    for (double eps : {0.1, 0.01, 1e-4}) {
      const ecaso::SafetyDistance sd = ecaso::ComputeSafetyDistance(eps, s, d);
      ASSERT_TRUE(sd.has_root);
      EXPECT_DOUBLE_EQ(sd.p_at_zero, 1.0);
      EXPECT_NEAR(DiscProbabilityBySlices(sd.lambda, s, d), eps, 1e-3 * eps) << "sigma " << sigma << " eps " << eps;
      EXPECT_NEAR(ecaso::CollisionProbability(sd.lambda, s, d), eps, 1e-3 * eps);
      // The closed-form limit: lambda -> D_th + s z_{1-eps} as s -> 0.
      const double z = boost::math::quantile(boost::math::complement(boost::math::normal(), eps));
      EXPECT_NEAR(sd.lambda, d + s * z, 1e-3 * s);
    }
  }
}

TEST(TinySigma, EvenTheSmallestDoubleGivesLambdaEqualToDth) {
  const ecaso::SafetyDistance sd = ecaso::ComputeSafetyDistance(0.01, 5e-324, 1.0);
  EXPECT_TRUE(sd.has_root);
  EXPECT_EQ(sd.lambda, 1.0);
  EXPECT_EQ(ecaso::CollisionProbability(1.0 + 1e-9, 5e-324, 1.0), 0.0);
  EXPECT_EQ(ecaso::CollisionProbability(1.0 - 1e-9, 5e-324, 1.0), 1.0);
  EXPECT_EQ(ecaso::ComputeSafetyDistance(0.01, 5e-324, 1.0, ecaso::ChanceFormula::kPaperQ2).lambda, 1.0);
}

TEST(TinySigma, AScenarioWithMicrometreGpsFlies) {
  std::string text = kTwoUavs;
  const std::string sigma = "\"sigma\": 1e-6, ";
  for (std::size_t at = text.find("\"target\""); at != std::string::npos;
       at = text.find("\"target\"", at + sigma.size() + 1))
    text.insert(at, sigma);
  const auto parse = ecaso::json::ParseScenarioText(text);
  ASSERT_TRUE(parse.scenario) << parse.errors.at(0).message;
  const ecaso::MissionResult result = ecaso::RunMission(*parse.scenario);
  EXPECT_EQ(result.status, ecaso::MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  ASSERT_TRUE(result.metrics.safety_distance);
  EXPECT_NEAR(*result.metrics.safety_distance, 1.0, 1e-5);
}

// ---- 3. degenerate values --------------------------------------------------------------------

TEST(DegenerateValues, TinyEpsilonTinySpeedAndOutOfRangeValuesAreNamedUpFront) {
  const auto with = [](const std::string& insert_top, const std::string& uav_fields) {
    std::string text = kTwoUavs;
    if (!uav_fields.empty()) text.insert(text.find("\"target\""), uav_fields + ", ");
    if (!insert_top.empty()) text.insert(1, insert_top + ", ");
    return ecaso::json::ParseScenarioText(text).errors;
  };
  EXPECT_TRUE(Names(with(R"("epsilon": 1e-300)", ""), "epsilon"));
  EXPECT_TRUE(with(R"("epsilon": 1e-12)", "").empty());
  EXPECT_TRUE(Names(with("", R"("v_max": 5e-324)"), "uavs[0].target")) << "cannot reach within max_steps";
  EXPECT_TRUE(Names(with(R"("tau": 1e-300)", ""), "tau"));
  EXPECT_TRUE(Names(with(R"("tau": 1e300)", ""), "tau"));
  EXPECT_TRUE(Names(with("", R"("sigma": 1e-300)"), "uavs[0].sigma"));
  EXPECT_TRUE(Names(with("", R"("sigma": 1e300)"), "uavs[0].sigma"));
  EXPECT_TRUE(Names(with("", R"("v_max": 1e300)"), "uavs[0].v_max"));
  EXPECT_TRUE(Names(with("", R"("radius": 1e300)"), "uavs[0].radius"));
}

TEST(DegenerateValues, ReachabilityIsTheStraightLineAtVmax) {
  // 20 m at 5 m/s and tau 1 s: arrival within 0.1 m needs 19.9 / 5 = 3.98, so 4 steps.
  const auto steps = [](int max_steps) {
    std::string text = kTwoUavs;
    text.insert(1, "\"max_steps\": " + std::to_string(max_steps) + ", ");
    return ecaso::json::ParseScenarioText(text).errors;
  };
  EXPECT_TRUE(Names(steps(3), "uavs[0].target"));
  EXPECT_TRUE(Names(steps(3), "uavs[1].target"));
  EXPECT_TRUE(steps(4).empty());
}

// ---- 3/4. the result-size bound against real results ------------------------------------------

// A fleet flown side by side (1.5 m apart, tiny sigma so that the filter is exact), its targets
// `distance_steps` * v_max tau away. With max_steps = distance_steps every UAV flies every step,
// the worst case. With diagnostics it flies fixed-margin, whose pairs are in every step's problem;
// without, qp (the default planner): a result's layout does not depend on the planner, and qp's
// step costs microseconds where fixed-margin's Ipopt solve costs milliseconds.
ecaso::Scenario SideBySide(int uavs, int distance_steps, int max_steps, bool trajectories, bool diagnostics) {
  const std::string planner = diagnostics ? R"({"method": "fixed-margin", "margin": 0.2})" : R"({"method": "qp"})";
  std::string text = R"({"planner": )" + planner + R"(, "arrival_tolerance": 0.5, "max_steps": )" +
                     std::to_string(max_steps) + R"(, "output": {"trajectories": )" + (trajectories ? "true" : "false") +
                     R"(, "diagnostics": )" + (diagnostics ? "true" : "false") + R"(}, "uavs": [)";
  for (int i = 0; i < uavs; ++i) {
    if (i) text += ", ";
    text += R"({"id": "UAV-)" + std::to_string(i) + R"(", "sigma": 1e-6, "start": [0, )" + std::to_string(1.5 * i) +
            "], \"target\": [" + std::to_string(5.0 * distance_steps) + ", " + std::to_string(1.5 * i) + "]}";
  }
  const auto parse = ecaso::json::ParseScenarioText(text + "]}");
  EXPECT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors[0].message);
  return *parse.scenario;
}

ecaso::Scenario SideBySide(int uavs, int steps, bool diagnostics) { return SideBySide(uavs, steps, steps, true, diagnostics); }

ecaso::Scenario WithRules(ecaso::Scenario scenario) {
  scenario.output.rules = true;
  return scenario;
}

// K UAVs on a circle of radius 5 v_max tau, each bound for its antipode, flown straight (none):
// all of them meet in the middle at t = 5 s, so every pair collides once and the result holds the
// full kMaxCollisionEvents events, the part of the bound that does not grow with steps.
ecaso::Scenario EveryPairCollides(int uavs) {
  std::string text = R"({"planner": {"method": "none"}, "max_steps": 10, "output": {"trajectories": false}, "uavs": [)";
  for (int i = 0; i < uavs; ++i) {
    const double angle = 2.0 * M_PI * i / uavs;
    const double x = 25.0 * std::cos(angle), y = 25.0 * std::sin(angle);
    text += std::string(i ? ", " : "") + R"({"id": "C)" + std::to_string(i) + R"(", "sigma": 1e-6, "start": [)" +
            std::to_string(x) + ", " + std::to_string(y) + "], \"target\": [" + std::to_string(-x) + ", " +
            std::to_string(-y) + "]}";
  }
  const auto parse = ecaso::json::ParseScenarioText(text + "]}");
  EXPECT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors[0].message);
  return *parse.scenario;
}

// What the result's vectors hold, by capacity.
std::uint64_t MemoryOf(const ecaso::MissionResult& r) {
  std::uint64_t bytes = r.uavs.capacity() * sizeof(ecaso::UavOutcome) + r.trajectories.capacity() * sizeof(ecaso::Trajectory);
  for (const auto& t : r.trajectories)
    bytes += t.t.capacity() * sizeof(double) +
             (t.true_pos.capacity() + t.gps.capacity() + t.estimate.capacity() + t.velocity.capacity()) * sizeof(ecaso::Vec2);
  bytes += r.diagnostics.capacity() * sizeof(ecaso::PairDiagnostic) + r.collision_events.capacity() * sizeof(ecaso::CollisionEvent);
  bytes += r.metrics.solver.step_ms.capacity() * sizeof(double);
  bytes += r.step_rules.capacity() * sizeof(ecaso::StepRules);
  for (const auto& step : r.step_rules) bytes += step.stage.capacity() > 15 ? step.stage.capacity() + 1 : 0;
  return bytes;
}

struct SizeCase {
  const char* label;
  ecaso::Scenario scenario;
  bool keep_trajectories;
  // The part of the bound that dominates is flown at its worst: the bound must be within 3x of
  // the real size, as JSON and in memory.
  bool tight_json;
  bool tight_memory;
};

// Every output option on and off, with and without trajectories kept for a picture: the bound
// holds, an option that is off costs nothing per step, and where the flight is the worst case the
// bound is within 3x of what the result really takes.
TEST(ResultSize, TheBoundHoldsForEveryOutputOptionAndIsNotLoose) {
  const SizeCase cases[] = {
      {"1 UAV, trajectories", SideBySide(1, 40, 40, true, false), true, true, true},
      {"4 UAVs, trajectories", SideBySide(4, 600, 600, true, false), true, true, true},
      {"3 UAVs, trajectories and diagnostics", SideBySide(3, 30, 30, true, true), true, false, false},
      {"3 UAVs, diagnostics only", SideBySide(3, 30, 30, false, true), false, false, false},
      {"3 UAVs, diagnostics and rules", WithRules(SideBySide(3, 30, 30, false, true)), false, false, false},
      {"4 UAVs, rules only", WithRules(SideBySide(4, 600, 600, false, false)), false, false, false},
      {"4 UAVs, nothing, trajectories kept", SideBySide(4, 600, 600, false, false), true, false, true},
      {"1 UAV, nothing", SideBySide(1, 600, 600, false, false), false, true, true},
      {"4 UAVs, nothing", SideBySide(4, 600, 600, false, false), false, false, false},
      {"48 colliding UAVs, nothing", EveryPairCollides(48), false, true, true},
  };
  for (const SizeCase& c : cases) {
    ecaso::MissionControl control;
    control.keep_trajectories = c.keep_trajectories;
    const ecaso::MissionResult result = ecaso::RunMission(c.scenario, control);
    if (c.scenario.planner.method != ecaso::PlannerMethod::kNone) {
      ASSERT_GE(result.steps, c.scenario.max_steps - 1) << c.label << ": every UAV must fly (almost) all max_steps";
    }
    if (c.scenario.output.diagnostics) {
      ASSERT_GE(result.diagnostics.size(), static_cast<std::size_t>(result.steps)) << c.label << ": pairs must be in the problem";
    }
    if (c.scenario.planner.method == ecaso::PlannerMethod::kNone) {
      ASSERT_EQ(result.collision_events.size(), static_cast<std::size_t>(ecaso::kMaxCollisionEvents)) << c.label;
    }
    const bool kept = c.scenario.output.trajectories || c.keep_trajectories;
    EXPECT_EQ(result.trajectories.size(), kept ? c.scenario.uavs.size() : 0u) << c.label;
    const std::uint64_t text = ecaso::json::Dump(ecaso::json::ResultToJson(result, c.scenario)).size();
    const std::uint64_t memory = MemoryOf(result);
    const auto estimate = ecaso::json::EstimateResultSize(c.scenario, 0, c.keep_trajectories);
    EXPECT_GE(estimate.json_bytes, text) << c.label;
    EXPECT_GE(estimate.memory_bytes, memory) << c.label;
    if (c.tight_json) {
      EXPECT_LE(estimate.json_bytes, 3 * text) << c.label << ": the bound must not be loose (real " << text << " bytes)";
    }
    if (c.tight_memory) {
      EXPECT_LE(estimate.memory_bytes, 3 * memory) << c.label << ": the bound must not be loose (real " << memory << " bytes)";
    }
  }
}

TEST(ResultSize, TheCapNamesTheFieldsThatDriveIt) {
  const ecaso::Scenario scenario = SideBySide(4, 60, true);
  const auto estimate = ecaso::json::EstimateResultSize(scenario);
  EXPECT_TRUE(ecaso::json::CheckResultSize(scenario, estimate.Largest(), "--max-output").empty());
  const auto errors = ecaso::json::CheckResultSize(scenario, estimate.Largest() - 1, "--max-output");
  for (const char* path : {"max_steps", "uavs", "output.trajectories", "output.diagnostics"}) EXPECT_TRUE(Names(errors, path)) << path;
  EXPECT_NE(errors.at(0).message.find("--max-output"), std::string::npos);
  EXPECT_GT(ecaso::json::EstimateResultSize(scenario, 1024 * 1024).json_bytes, estimate.json_bytes + 4 * 1024 * 1024)
      << "an image adds its uncompressed size in base64";
}

// The largest max_steps the refusal offers is the boundary of the bound: it fits and one more
// does not. Below the fleet's time bound (here 300 steps) it is no remedy and is not offered.
TEST(ResultSize, TheRefusalSaysTheSmallestChangeThatFits) {
  const ecaso::Scenario scenario = SideBySide(4, 300, 600, true, false);
  const auto with_steps = [&](int steps, bool trajectories) {
    ecaso::Scenario changed = scenario;
    changed.max_steps = steps;
    changed.output.trajectories = trajectories;
    return ecaso::json::EstimateResultSize(changed, 0, false).Largest();
  };
  const std::uint64_t cap = with_steps(450, true);
  ASSERT_LT(with_steps(300, false), cap);
  const auto errors = ecaso::json::CheckResultSize(scenario, cap, "--max-output", 0, false);
  ASSERT_FALSE(errors.empty());
  const std::string& message = errors.front().message;
  int offered = -1;
  const std::size_t at = message.find("set max_steps <= ");
  ASSERT_NE(at, std::string::npos) << message;
  offered = std::stoi(message.substr(at + 17));
  EXPECT_LE(with_steps(offered, true), cap) << message;
  EXPECT_GT(with_steps(offered + 1, true), cap) << message;
  EXPECT_GE(offered, 450);
  EXPECT_NE(message.find("the fleet's time bound is 300 steps"), std::string::npos) << message;
  EXPECT_NE(message.find("turn off output.trajectories"), std::string::npos) << message;
  EXPECT_NE(message.find("raise --max-output to " + std::to_string(with_steps(600, true))), std::string::npos) << message;

  // A cap the trajectories exceed even at the time bound: only turning them off is offered.
  const auto below_bound = ecaso::json::CheckResultSize(scenario, with_steps(299, true), "--max-output", 0, false);
  ASSERT_FALSE(below_bound.empty());
  EXPECT_EQ(below_bound.front().message.find("set max_steps"), std::string::npos) << below_bound.front().message;
  EXPECT_NE(below_bound.front().message.find("turn off output.trajectories"), std::string::npos) << below_bound.front().message;
}

// The README's fleet, ecaso scenario random --uavs 10000 --seed 5: its generated max_steps and a
// bound that charges only what the output holds let it fly under ecaso run's default cap without
// trajectories (the CLI writes it so); with them, the refusal says to turn them off.
TEST(ResultSize, TheGeneratedTenThousandFleetFitsTheDefaultCap) {
  ecaso::GeneratorSettings settings;
  settings.uavs = 10000;
  settings.seed = 5;
  ecaso::Scenario scenario = *ecaso::GenerateScenario(settings).scenario;
  const auto with_trajectories =
      ecaso::json::CheckResultSize(scenario, ecaso::json::kDefaultMaxOutputBytes, "--max-output", 0, false);
  ASSERT_FALSE(with_trajectories.empty());
  EXPECT_NE(with_trajectories.front().message.find("turn off output.trajectories"), std::string::npos);
  scenario.output.trajectories = false;
  const auto errors = ecaso::json::CheckResultSize(scenario, ecaso::json::kDefaultMaxOutputBytes, "--max-output", 0, false);
  EXPECT_TRUE(errors.empty()) << errors.front().message;
}

// ---- the CLI end to end ---------------------------------------------------------------------

using Outcome = ecaso::test::ShellOutcome;

Outcome Shell(const std::string& command) { return ecaso::test::RunShell(command + " 2>&1"); }

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(HostileCli, EachDefectExitsTwoNamingTheField) {
  const std::string bin = ECASO_BINARY;
  const struct {
    const char* name;
    std::string text;
    const char* expected;
  } cases[] = {
      {"deep.json", R"({"planner": {"method": )" + Nested(100000) + R"(}, "uavs": []})", "planner.method nests deeper than 64"},
      {"e400.json", std::string(kTwoUavs).insert(1, "\"epsilon\": 1e400, "), "epsilon is not a finite number"},
      {"seed.json", std::string(kTwoUavs).insert(1, "\"seed\": 18446744073709551616, "), "seed must be an integer between 0 and"},
      {"eps.json", std::string(kTwoUavs).insert(1, "\"epsilon\": 1e-300, "), "epsilon must be at least"},
  };
  for (const auto& c : cases) {
    const Outcome run = Shell(bin + " run " + WriteTemp(c.name, c.text) + " -o /dev/null");
    EXPECT_EQ(run.exit_code, 2) << c.name << ": " << run.output.substr(0, 300);
    EXPECT_NE(run.output.find(c.expected), std::string::npos) << c.name << ": " << run.output.substr(0, 300);
    EXPECT_LT(run.output.size(), 1000u) << c.name;
  }
}

TEST(HostileCli, AHugeFleetIsRefusedBeforeItFliesAndTheCapIsAFlag) {
  std::string text = R"({"planner": {"method": "none"}, "max_steps": 100000, "uavs": [)";
  for (int i = 0; i < 200; ++i)
    text += std::string(i ? ", " : "") + R"({"id": "U)" + std::to_string(i) + R"(", "start": [)" + std::to_string(3 * i) +
            R"(, 0], "target": [)" + std::to_string(3 * i) + R"(, 400000]})";
  const std::string path = WriteTemp("fleet.json", text + "]}");
  const Outcome refused = Shell(std::string(ECASO_BINARY) + " run " + path + " -o /dev/null");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.output.find("--max-output"), std::string::npos) << refused.output.substr(0, 400);
  EXPECT_NE(refused.output.find("max_steps"), std::string::npos);
  const Outcome small_cap = Shell(std::string(ECASO_BINARY) + " run " + WriteTemp("pair.json", kTwoUavs) +
                                  " --max-output 2048 -o /dev/null");
  EXPECT_EQ(small_cap.exit_code, 2) << small_cap.output;
}

// Trajectories that are not written are not kept: 300 UAVs with max_steps 2000 were refused at
// a 50 MB cap for the 96 MB their unwritten trajectories would have taken in memory.
TEST(HostileCli, AFleetWithoutTrajectoriesIsNotChargedForThem) {
  std::string text = R"({"planner": {"method": "none"}, "output": {"trajectories": false}, "uavs": [)";
  for (int i = 0; i < 300; ++i)
    text += std::string(i ? ", " : "") + R"({"id": "U)" + std::to_string(i) + R"(", "start": [)" + std::to_string(3 * i) +
            R"(, 0], "target": [)" + std::to_string(3 * i) + R"(, 20]})";
  const std::string path = WriteTemp("no-trajectories.json", text + "]}");
  const std::string out = testing::TempDir() + "/no-trajectories.result.json";
  const Outcome run = Shell(std::string(ECASO_BINARY) + " run " + path + " --max-output 50000000 -o " + out);
  ASSERT_EQ(run.exit_code, 0) << run.output.substr(0, 400);
  const json result = json::parse(ecaso::test::ReadFile(out));
  EXPECT_EQ(result["status"], "completed");
  EXPECT_FALSE(result.contains("trajectories"));
  // A picture needs them, so --png charges them again.
  const Outcome with_png = Shell(std::string(ECASO_BINARY) + " run " + path + " --max-output 50000000 --png " +
                                 testing::TempDir() + "/no-trajectories.png -o /dev/null");
  EXPECT_EQ(with_png.exit_code, 2) << with_png.output.substr(0, 400);
  EXPECT_NE(with_png.output.find("trajectories kept for a picture"), std::string::npos) << with_png.output.substr(0, 400);
}

TEST(HostileCli, SafetyDistanceWithATinySigmaAnswers) {
  const Outcome run = Shell(std::string(ECASO_BINARY) + " safety-distance --epsilon 0.01 --sigma 1e-6 --d-th 1 --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const json out = json::parse(run.output);
  const double s = std::sqrt(2.0) * 1e-6;
  EXPECT_NEAR(out["lambda"].get<double>(), 1.0 + s * 2.3263478740408408, 1e-3 * s);  // z_{0.99}
  EXPECT_EQ(out["has_root"], true);
}

// ---- the safety distance's inputs: one validation for the CLI and the service ----------------

// Below about 1e-154 sigma^2 underflows and d_th^2 / sigma^2 is 0 / 0 for the root finder; the
// CLI and the service refuse such a sigma by name, with one sentence.
TEST(SafetyDistanceInputs, TheCliAndTheServiceRefuseATinySigmaWithTheSameSentence) {
  for (const std::string value : {"1e-200", "1e-300", "5e-324"}) {
    const Outcome run = Shell(std::string(ECASO_BINARY) + " safety-distance --epsilon 0.01 --sigma " + value + " --d-th " + value);
    EXPECT_EQ(run.exit_code, 2) << run.output;
    const auto http = ecaso::http::ParseSafetyDistanceRequest(
        json::parse(R"({"epsilon": 0.01, "sigma": )" + value + R"(, "d_th": )" + value + "}"));
    ASSERT_FALSE(http.request);
    ASSERT_EQ(http.errors.size(), 1u) << http.errors[0].message;
    EXPECT_EQ(http.errors[0].path, "sigma");
    EXPECT_NE(http.errors[0].message.find("sigma must be at least 1e-09 m"), std::string::npos) << http.errors[0].message;
    // The same sentence, naming the option where the service names the field.
    EXPECT_EQ(run.output, "error: --" + http.errors[0].message + "\n");
  }
  const Outcome other = Shell(std::string(ECASO_BINARY) + " safety-distance --epsilon 1e-13 --sigma 1 --sigma-other 2e6 --d-th 0");
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_EQ(other.output, "error: --epsilon must be at least 1e-12 (got 1e-13)\n"
                          "error: --sigma-other must be at most 1e+06 m (got 2e+06)\n"
                          "error: --d-th must be > 0 (got 0)\n");
}

// Inside the ranges every input has a finite answer, under both formulas; where the quadrature
// is accurate (d_th / s between 1e-3 and 1e3), lambda holds the risk at epsilon.
TEST(SafetyDistanceInputs, EveryCornerOfTheRangesHasAFiniteAnswer) {
  for (double epsilon : {1e-12, 1e-6, 0.01, 0.5, 1.0 - 1e-12})
    for (double sigma_a : {1e-9, 1e-3, 1.0, 1e6})
      for (double sigma_b : {1e-9, 1.0, 1e6})
        for (double d_th : {5e-324, 1e-300, 1e-9, 1.0, 1e6})
          for (auto formula : {ecaso::ChanceFormula::kCorrectQ1, ecaso::ChanceFormula::kPaperQ2}) {
            const std::string at = "eps " + std::to_string(epsilon) + " sigmas " + std::to_string(sigma_a) + ", " +
                                   std::to_string(sigma_b) + " d_th " + std::to_string(d_th);
            ASSERT_TRUE(ecaso::ValidateSafetyDistance({epsilon, sigma_a, sigma_b, d_th}).empty()) << at;
            const auto answer = ecaso::http::AnswerSafetyDistance({epsilon, sigma_a, sigma_b, d_th}, formula);
            ASSERT_TRUE(answer.value) << at << ": " << answer.errors.at(0).message;
            EXPECT_TRUE(std::isfinite(answer.value->lambda) && answer.value->lambda >= 0.0) << at;
            EXPECT_TRUE(answer.value->p_at_zero >= 0.0 && answer.value->p_at_zero <= 1.0) << at;
            const double s = std::hypot(sigma_a, sigma_b);
            if (formula == ecaso::ChanceFormula::kCorrectQ1 && answer.value->has_root && epsilon >= 1e-6 &&
                d_th / s >= 1e-3 && d_th / s <= 1e3) {
              EXPECT_NEAR(DiscProbabilityBySlices(answer.value->lambda, s, d_th), epsilon, 1e-3 * epsilon) << at;
            }
          }
}

// ---- overlapping starts: a bounded answer however many coincide --------------------------------

std::string StackedFleet(int uavs) {
  std::string text = R"({"uavs": [)";
  for (int i = 0; i < uavs; ++i)
    text += std::string(i ? ", " : "") + R"({"id": "U)" + std::to_string(i) + R"(", "start": [0, 0], "target": [100, 0]})";
  return text + "]}";
}

// 256 coincident UAVs are 32,640 overlapping pairs; their problem document lists 20.
TEST(StackedFleet, TheServicesProblemForTwoHundredFiftySixCoincidentUavsIsShort) {
  const auto parse = ecaso::json::ParseScenarioText(StackedFleet(256), ecaso::ValidationLimits{256, 20000});
  ASSERT_FALSE(parse.scenario);
  EXPECT_EQ(parse.errors.size(), static_cast<std::size_t>(ecaso::kMaxErrorsPerKind) + 1);
  EXPECT_EQ(parse.errors.back().message, "uavs has " + std::to_string(256 * 255 / 2 - ecaso::kMaxErrorsPerKind) +
                                             " more pairs of overlapping starts, not listed (at most 20 are)");
  EXPECT_LT(ecaso::http::ProblemJson(422, "the scenario is invalid", parse.errors).size(), 4000u);
}

TEST(StackedFleet, FiveThousandCoincidentUavsExitTwoWithAFewLines) {
  const Outcome run = Shell(std::string(ECASO_BINARY) + " run " + WriteTemp("stacked.json", StackedFleet(5000)) + " -o /dev/null");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.output.find("uavs has 12497480 more pairs of overlapping starts"), std::string::npos) << run.output.substr(0, 400);
  EXPECT_LT(run.output.size(), 4000u);
}

}  // namespace
