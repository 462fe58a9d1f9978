// Generated bases in a sweep spec: one base per K, a new layout per run seed (the same fleet
// `ecaso scenario random --uavs K --seed S` writes), field-named errors, and the fleet columns.
#include "ecaso/scenario_generator.h"
#include "sweep_metrics.h"
#include "sweep_spec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using nlohmann::json;

ecaso::sweep::SpecParse ParseSpec(const std::string& text) { return ecaso::sweep::ParseSweepSpec(json::parse(text), "."); }

TEST(SweepGenerated, OneBasePerSizeAndEachRunFliesItsOwnSeededLayout) {
  const auto parse = ParseSpec(R"({"seeds": 3, "base": [
      {"generate": {"layout": "random", "uavs": [8, 20]}, "max_steps": 50},
      {"generate": {"layout": "circle", "uavs": 6}}],
    "grid": {"planner.method": ["linearized"], "sigma": [1.0, 0.001]}})");
  ASSERT_TRUE(parse.spec) << parse.errors.front().message;
  ecaso::sweep::SweepPlan plan;
  ASSERT_TRUE(ecaso::sweep::ExpandSweep(*parse.spec, plan).empty());
  ASSERT_EQ(plan.points.size(), 6u);  // 3 bases x 2 sigmas
  EXPECT_EQ(plan.points[0].parameters[0], "random-8");
  EXPECT_EQ(plan.points[2].parameters[0], "random-20");
  EXPECT_EQ(plan.points[4].parameters[0], "circle-6");
  for (const auto& run : plan.runs) {
    const auto& point = plan.points[static_cast<std::size_t>(run.point)];
    const ecaso::Scenario scenario = ecaso::sweep::RunScenario(point, run.seed);
    ecaso::GeneratorSettings settings;
    settings.layout = point.generator->layout;
    settings.uavs = static_cast<int>(point.scenario.uavs.size());
    settings.seed = run.seed;
    const ecaso::Scenario expected = *ecaso::GenerateScenario(settings).scenario;
    ASSERT_EQ(scenario.uavs.size(), expected.uavs.size());
    for (std::size_t k = 0; k < scenario.uavs.size(); ++k) {
      ASSERT_EQ(scenario.uavs[k].start, expected.uavs[k].start);
      ASSERT_EQ(scenario.uavs[k].target, expected.uavs[k].target);
      ASSERT_EQ(scenario.uavs[k].sigma, point.scenario.uavs[k].sigma);  // the grid's sigma survives
    }
    EXPECT_EQ(scenario.seed, run.seed);
    EXPECT_EQ(scenario.planner.method, ecaso::PlannerMethod::kLinearized);
    if (point.generator->layout == ecaso::GeneratedLayout::kRandom) {
      EXPECT_EQ(scenario.max_steps, 50);
    }
  }
  // Two replicates of one point fly different random fleets.
  const auto& first = plan.runs[0];
  const auto& second = *std::find_if(plan.runs.begin(), plan.runs.end(),
                                     [&](const auto& r) { return r.point == first.point && r.replicate == 1; });
  EXPECT_NE(ecaso::sweep::RunScenario(plan.points[0], first.seed).uavs[0].start,
            ecaso::sweep::RunScenario(plan.points[0], second.seed).uavs[0].start);
}

TEST(SweepGenerated, BadGeneratedBasesNameTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"base": [{"generate": {"layout": "square", "uavs": 8}}]})", "base[0].generate.layout"},
      {R"({"base": [{"generate": {"layout": "random", "uavs": [8, 0]}}]})", "base[0].generate.uavs[1]"},
      {R"({"base": [{"generate": {"layout": "random"}}]})", "base[0].generate.uavs"},
      {R"({"base": [{"generate": {"layout": "random", "uavs": 8, "k": 1}}]})", "base[0].generate.k"},
      {R"({"base": [{"generate": {"layout": "random", "uavs": 8}}], "grid": {"K": [4]}})", "grid.K"},
      {R"({"base": [{"generate": {"layout": "random", "uavs": 8}, "epsilon": 2}]})", "epsilon"},
  };
  for (const auto& [text, field] : cases) {
    const auto parse = ParseSpec(text);
    ASSERT_FALSE(parse.spec) << text;
    bool named = false;
    for (const auto& error : parse.errors) named = named || error.message.find(field) != std::string::npos;
    EXPECT_TRUE(named) << text << ": " << parse.errors.front().message;
  }
}

// The fleet columns against their definitions, on a hand-made result.
TEST(SweepGenerated, FleetColumnsFollowTheirDefinitions) {
  ecaso::Scenario scenario;
  scenario.tau = 1.0;
  scenario.uavs.resize(2);
  scenario.uavs[0].target = ecaso::Vec2(23.0, 0.0);  // 23 m at 5 m/s: 4.6 -> 5 whole steps
  scenario.uavs[1].target = ecaso::Vec2(0.0, 10.0);  // exactly 2 steps
  ecaso::MissionResult result;
  result.status = ecaso::MissionStatus::kCompleted;
  result.mission_time = 6.0;
  result.uavs.resize(2);
  result.uavs[0].arrived = result.uavs[1].arrived = true;
  result.metrics.extra_distance = 1.65;
  result.metrics.straight_distance = 33.0;
  const auto cells = ecaso::sweep::RunMetricCells(result, scenario);
  const auto& names = ecaso::sweep::RunMetricNames();
  auto cell = [&](const std::string& name) {
    return cells[static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin())];
  };
  EXPECT_EQ(cell("completed"), "1");
  EXPECT_EQ(cell("all_arrived"), "1");
  EXPECT_EQ(cell("time_lower_bound"), "5");
  EXPECT_EQ(std::stod(cell("time_ratio")), 1.2);
  EXPECT_NEAR(std::stod(cell("extra_percent")), 5.0, 1e-12);
}

}  // namespace
