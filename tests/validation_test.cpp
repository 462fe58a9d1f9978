// Every invalid scenario gets its documented, field-named error (docs/scenario.md).
#include "ecaso/controller.h"
#include "ecaso/validation.h"
#include "json_codec.h"

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <random>
#include <regex>
#include <utility>
#include <vector>

namespace {

using nlohmann::json;

json Valid() {
  return json::parse(R"({"epsilon": 0.01, "tau": 1.0, "area": {"min": [0, 0], "max": [100, 100]},
    "uavs": [{"id": "A", "start": [0, 0], "target": [100, 100], "radius": 0.5, "sigma": 1.0, "v_max": 5.0},
             {"id": "B", "start": [100, 100], "target": [0, 0]}]})");
}

struct BadCase {
  const char* name;
  std::function<void(json&)> mutate;
  const char* path;
  const char* message_part;
};

class InvalidScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(InvalidScenario, NamesTheField) {
  json document = Valid();
  GetParam().mutate(document);
  const auto parse = ecaso::json::ParseScenario(document);
  ASSERT_FALSE(parse.scenario.has_value());
  bool found = false;
  for (const auto& e : parse.errors) {
    if (e.path == GetParam().path && e.message.find(GetParam().message_part) != std::string::npos) found = true;
    EXPECT_EQ(e.message.rfind(e.path, 0), 0u) << "message must start with its path: " << e.message;
  }
  std::string all;
  for (const auto& e : parse.errors) all += e.path + ": " + e.message + "\n";
  EXPECT_TRUE(found) << "expected " << GetParam().path << " ~ " << GetParam().message_part << ", got\n" << all;
}

INSTANTIATE_TEST_SUITE_P(
    Scenario, InvalidScenario,
    ::testing::Values(
        BadCase{"NegativeSigma", [](json& d) { d["uavs"][1]["sigma"] = -1; }, "uavs[1].sigma", "must be > 0 (got -1)"},
        BadCase{"ZeroRadius", [](json& d) { d["uavs"][0]["radius"] = 0; }, "uavs[0].radius", "must be > 0"},
        BadCase{"ZeroSpeed", [](json& d) { d["uavs"][0]["v_max"] = 0; }, "uavs[0].v_max", "must be > 0"},
        BadCase{"EpsilonZero", [](json& d) { d["epsilon"] = 0; }, "epsilon", "must be in (0, 1)"},
        BadCase{"EpsilonOne", [](json& d) { d["epsilon"] = 1; }, "epsilon", "must be in (0, 1)"},
        BadCase{"TauZero", [](json& d) { d["tau"] = 0; }, "tau", "must be > 0"},
        BadCase{"Infinite", [](json& d) { d["tau"] = std::numeric_limits<double>::infinity(); }, "tau", "finite"},
        BadCase{"WrongType", [](json& d) { d["uavs"][0]["sigma"] = "one"; }, "uavs[0].sigma", "must be a number"},
        BadCase{"DuplicateId", [](json& d) { d["uavs"][1]["id"] = "A"; }, "uavs[1].id", "must be unique"},
        BadCase{"EmptyUavs", [](json& d) { d["uavs"] = json::array(); }, "uavs", "at least one"},
        BadCase{"MissingUavs", [](json& d) { d.erase("uavs"); }, "uavs", "is required"},
        BadCase{"UnknownKey", [](json& d) { d["epsilom"] = 0.1; }, "epsilom", "not a known key"},
        BadCase{"UnknownNestedKey", [](json& d) { d["uavs"][0]["colour"] = "red"; }, "uavs[0].colour", "not a known key"},
        BadCase{"StartOutsideArea", [](json& d) { d["uavs"][0]["start"] = {-1, 0}; }, "uavs[0].start", "inside area"},
        BadCase{"TargetOutsideArea", [](json& d) { d["uavs"][1]["target"] = {0, 101}; }, "uavs[1].target", "inside area"},
        BadCase{"MaxStepsTooLarge", [](json& d) { d["max_steps"] = 100000000; }, "max_steps", "between 1 and"},
        BadCase{"MaxStepsFraction", [](json& d) { d["max_steps"] = 2.5; }, "max_steps", "integer"},
        BadCase{"BadMethod", [](json& d) { d["planner"] = {{"method", "magic"}}; }, "planner.method", "must be one of"},
        BadCase{"TooFewFaces", [](json& d) { d["planner"] = {{"faces", 2}}; }, "planner.faces", "between 3 and 64"},
        BadCase{"LookAheadTooLong", [](json& d) { d["planner"] = {{"look_ahead", 31}}; }, "planner.look_ahead", "must be in [0, 30] s"},
        BadCase{"LookAheadNegative", [](json& d) { d["planner"] = {{"look_ahead", -1}}; }, "planner.look_ahead", "must be in [0, 30] s"},
        BadCase{"NegativeNoise", [](json& d) { d["filter"] = {{"process_noise", -1}}; }, "filter.process_noise", ">= 0"},
        BadCase{"StartEqualsTarget", [](json& d) { d["uavs"][0]["target"] = {0, 0}; }, "uavs[0].target", "must differ"},
        BadCase{"OverlappingStarts", [](json& d) { d["uavs"][1]["start"] = {0.5, 0}; }, "uavs[1].start", "overlaps uavs[0]"},
        BadCase{"PointNotPair", [](json& d) { d["uavs"][0]["start"] = {1, 2, 3, 4}; }, "uavs[0].start", "[x, y] or [x, y, z]"},
        BadCase{"MissingId", [](json& d) { d["uavs"][0].erase("id"); }, "uavs[0].id", "is required"},
        BadCase{"DocumentNotObject", [](json& d) { d = json::array(); }, "(document)", "must be a JSON object"},
        BadCase{"AreaInverted", [](json& d) { d["area"]["max"] = {-5, 100}; }, "area.max", "must exceed area.min"}),
    [](const auto& test_info) { return std::string(test_info.param.name); });

TEST(ScenarioParse, ListsEveryProblemNotOnlyTheFirst) {
  json document = Valid();
  document["epsilon"] = 2;
  document["uavs"][0]["sigma"] = -1;
  document["uavs"][1]["radius"] = "big";
  const auto parse = ecaso::json::ParseScenario(document);
  EXPECT_EQ(parse.errors.size(), 3u);
}

TEST(ScenarioParse, MalformedJsonIsReportedAsSuch) {
  const auto parse = ecaso::json::ParseScenarioText("{\"uavs\": [");
  EXPECT_TRUE(parse.malformed_json);
  ASSERT_EQ(parse.errors.size(), 1u);
  EXPECT_NE(parse.errors[0].message.find("malformed JSON"), std::string::npos);
}

TEST(ScenarioParse, DefaultsFillEveryKeyButUavs) {
  const auto parse = ecaso::json::ParseScenarioText(
      R"({"uavs": [{"id": "A", "start": [0, 0], "target": [10, 0]}]})");
  ASSERT_TRUE(parse.scenario);
  EXPECT_EQ(parse.scenario->epsilon, 0.01);
  EXPECT_EQ(parse.scenario->planner.method, ecaso::PlannerMethod::kQp);
  EXPECT_EQ(parse.scenario->planner.look_ahead, 3.0);
  EXPECT_EQ(parse.scenario->planner.faces, 8);
  // 10 tau, tau = 1 s, as the scenario asks for it; the guard the controller applies is stretched
  // by a sanitizer build's documented factor (1 in a normal build).
  EXPECT_EQ(parse.scenario->StepTimeLimit(), 10.0);
  EXPECT_EQ(ecaso::ControllerSettingsOf(*parse.scenario).StepTimeLimit(), 10.0 * ecaso::StepGuardScale());
  EXPECT_EQ(parse.scenario->planner.tree_iteration_limit, 150);
  EXPECT_EQ(parse.scenario->uavs[0].sigma, 1.0);
}

// ---- overlapping starts and the cap on errors -----------------------------------------------

ecaso::Scenario FleetAt(const std::vector<std::pair<ecaso::Vec2, double>>& starts_and_radii) {
  ecaso::Scenario s;
  for (std::size_t i = 0; i < starts_and_radii.size(); ++i) {
    ecaso::UavSpec u;
    u.id = "U" + std::to_string(i);
    u.start = starts_and_radii[i].first;
    u.radius = starts_and_radii[i].second;
    u.target = u.start + ecaso::Vec2(100.0, 0.0);
    s.uavs.push_back(u);
  }
  return s;
}

struct OverlapReport {
  std::vector<std::pair<int, int>> listed;  // (i, j) from "uavs[j].start overlaps uavs[i]"
  long long more = 0;                       // from the closing "uavs has N more pairs ..."
  int closing = 0;                          // how many closing errors there were
};

OverlapReport ReadOverlaps(const std::vector<ecaso::FieldError>& errors) {
  OverlapReport report;
  const std::regex pair(R"(^uavs\[(\d+)\]\.start overlaps uavs\[(\d+)\] )");
  const std::regex more(R"(^uavs has (\d+) more pairs of overlapping starts, not listed)");
  for (const auto& e : errors) {
    std::smatch m;
    if (std::regex_search(e.message, m, pair)) report.listed.emplace_back(std::stoi(m[2]), std::stoi(m[1]));
    if (std::regex_search(e.message, m, more)) {
      report.more = std::stoll(m[1]);
      ++report.closing;
      EXPECT_EQ(e.path, "uavs");
    }
  }
  return report;
}

// A seeded crowd with exact duplicates, shared starts of other radii and one large body, against
// the double loop over every pair.
TEST(OverlappingStarts, TheCountAndTheListedPairsMatchABruteForceDoubleLoop) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(0.0, 40.0), radius(0.2, 2.0);
  std::vector<std::pair<ecaso::Vec2, double>> fleet;
  for (int i = 0; i < 400; ++i) {
    if (i % 10 == 9) fleet.push_back(fleet[static_cast<std::size_t>(rng() % fleet.size())]);  // the same start and radius
    else if (i % 10 == 8) fleet.emplace_back(fleet[static_cast<std::size_t>(rng() % fleet.size())].first, radius(rng));
    else fleet.emplace_back(ecaso::Vec2(coordinate(rng), coordinate(rng)), radius(rng));
  }
  fleet[123].second = 15.0;
  std::vector<std::pair<int, int>> brute;
  for (int i = 0; i < static_cast<int>(fleet.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(fleet.size()); ++j) {
      const auto &a = fleet[static_cast<std::size_t>(i)], &b = fleet[static_cast<std::size_t>(j)];
      if ((a.first - b.first).norm() < a.second + b.second) brute.emplace_back(i, j);
    }
  ASSERT_GT(brute.size(), 500u);

  const OverlapReport report = ReadOverlaps(ecaso::Validate(FleetAt(fleet)));
  ASSERT_EQ(report.listed.size(), static_cast<std::size_t>(ecaso::kMaxErrorsPerKind));
  const std::vector<std::pair<int, int>> first(brute.begin(), brute.begin() + ecaso::kMaxErrorsPerKind);
  EXPECT_EQ(report.listed, first);
  EXPECT_EQ(report.closing, 1);
  EXPECT_EQ(static_cast<long long>(report.listed.size()) + report.more, static_cast<long long>(brute.size()));
}

TEST(OverlappingStarts, AFewPairsAreAllListedWithoutAClosingCount) {
  // Three bodies of radius 0.5 on a line 0.6 m apart: (0, 1) and (1, 2) touch, (0, 2) do not.
  const auto errors = ecaso::Validate(FleetAt({{{0.0, 0.0}, 0.5}, {{0.6, 0.0}, 0.5}, {{1.2, 0.0}, 0.5}}));
  const OverlapReport report = ReadOverlaps(errors);
  EXPECT_EQ(report.listed, (std::vector<std::pair<int, int>>{{0, 1}, {1, 2}}));
  EXPECT_EQ(report.closing, 0);
}

// 5,000 UAVs at one point are C(5000, 2) = 12,497,500 overlapping pairs: a list of a few KB names
// the first 20 and counts the rest.
TEST(OverlappingStarts, AFleetStackedAtOnePointGetsABoundedList) {
  std::string text = R"({"uavs": [)";
  for (int i = 0; i < 5000; ++i) text += std::string(i ? ", " : "") + R"({"id": "U)" + std::to_string(i) + R"(", "start": [0, 0], "target": [100, 0]})";
  const auto parse = ecaso::json::ParseScenarioText(text + "]}");
  ASSERT_FALSE(parse.scenario);
  const OverlapReport report = ReadOverlaps(parse.errors);
  EXPECT_EQ(report.listed.size(), static_cast<std::size_t>(ecaso::kMaxErrorsPerKind));
  EXPECT_EQ(report.more, 5000LL * 4999 / 2 - ecaso::kMaxErrorsPerKind);
  EXPECT_EQ(parse.errors.size(), static_cast<std::size_t>(ecaso::kMaxErrorsPerKind) + 1);
  std::size_t bytes = 0;
  for (const auto& e : parse.errors) bytes += e.path.size() + e.message.size();
  EXPECT_LT(bytes, 4000u);
}

TEST(ErrorCap, EachKindListsItsFirstTwentyAndCountsTheRest) {
  std::vector<std::pair<ecaso::Vec2, double>> spread;
  for (int i = 0; i < 100; ++i) spread.emplace_back(ecaso::Vec2(10.0 * i, 0.0), 0.5);
  ecaso::Scenario s = FleetAt(spread);
  for (auto& u : s.uavs) u.sigma = -1.0;
  s.uavs[7].v_max = 0.0;
  const auto errors = ecaso::Validate(s);
  int sigma = 0;
  for (const auto& e : errors) sigma += e.path.rfind("uavs[", 0) == 0 && e.path.find("].sigma") != std::string::npos;
  EXPECT_EQ(sigma, ecaso::kMaxErrorsPerKind);
  EXPECT_EQ(errors.at(0).path, "uavs[0].sigma");
  ASSERT_EQ(errors.size(), static_cast<std::size_t>(ecaso::kMaxErrorsPerKind) + 2);  // + v_max, + the count
  EXPECT_EQ(errors.back().path, "uavs");
  EXPECT_EQ(errors.back().message, "uavs has 80 more errors on uavs[].sigma, not listed (at most 20 of each kind are)");
}

// The reader's own errors are capped alike, and a start it could not read is in no overlap.
TEST(ErrorCap, AThousandEmptyUavsGetABoundedList) {
  std::string text = R"({"uavs": [)";
  for (int i = 0; i < 1000; ++i) text += i ? ", {}" : "{}";
  const auto parse = ecaso::json::ParseScenarioText(text + "]}");
  ASSERT_FALSE(parse.scenario);
  EXPECT_LE(parse.errors.size(), 3u * (ecaso::kMaxErrorsPerKind + 1));
  for (const auto& e : parse.errors) EXPECT_EQ(e.message.find("overlap"), std::string::npos) << e.message;
  EXPECT_EQ(parse.errors.back().message, "uavs has 980 more errors on uavs[].target, not listed (at most 20 of each kind are)");
}

}  // namespace
