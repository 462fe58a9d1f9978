// The mission budget (docs/method.md, "Mission budget"): a kept budget's ledger, recounted by
// brute force from the trajectories, stays within delta; the fraction of missions with a contact
// stays within delta; a step the budget cannot cover is named; the input is checked; and the
// allocation flies less detour than a uniform split with the same guarantee.
#include "test_support.h"
#include "controller/risk_budget.h"
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "json_codec.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace ecaso {
namespace {



// At sigma 0.3 m, starts 3 m apart are told apart at the first fix (Q(2 / 0.42) ~ 1e-6); at
// 1 m they are not (StartsCloserThanTheGpsCanSeparateAreNamed).
Scenario Random(int uavs, std::uint64_t layout) {
  GeneratorSettings settings;
  settings.uavs = uavs;
  settings.seed = layout;
  settings.sigma = 0.3;
  return *GenerateScenario(settings).scenario;
}


TEST(RiskBudget, AKeptBudgetsRecountedLedgerStaysWithinDelta) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Scenario scenario = Random(10, seed);
    scenario.risk.mission = 0.01;
    const MissionResult result = RunMission(scenario);
    ASSERT_EQ(result.status, MissionStatus::kCompleted) << seed;
    ASSERT_TRUE(result.metrics.risk.budget.has_value());
    const RiskBudgetMetrics& budget = *result.metrics.risk.budget;
    const double recount = test::RecountedPairLedger(scenario, result);
    EXPECT_TRUE(budget.kept) << seed;
    EXPECT_LE(recount, 0.01) << seed;
    EXPECT_NEAR(budget.remaining, 0.01 - recount, 1e-9) << seed;
    EXPECT_LT(budget.least_step_epsilon, 0.01) << seed;
  }
}

StepRisk PairRisk(double spent) {
  StepRisk risk;
  risk.pairs = spent;
  return risk;
}

// A step's share is what is left over the steps forecast, its limit the larger of that and a
// quarter of what is left; it is charged its ledger within its limit, else its share.
TEST(RiskBudget, AStepIsChargedItsLedgerUpToItsLimit) {
  internal::RiskBudget budget(0.01);
  const StepBudget first = budget.Plan(100.0, 10);
  EXPECT_DOUBLE_EQ(first.share, 1e-4);
  EXPECT_DOUBLE_EQ(first.limit, 2.5e-3);
  budget.Spend(PairRisk(1e-3), first, false);  // over its share, within its limit: borrowed
  EXPECT_DOUBLE_EQ(budget.remaining(), 9e-3);
  const StepBudget second = budget.Plan(50.0, 10);
  EXPECT_DOUBLE_EQ(second.share, 9e-3 / 50.0);
  EXPECT_DOUBLE_EQ(second.limit, 0.25 * 9e-3);
  budget.Spend(PairRisk(0.5), second, false);  // over its limit: charged its share only
  EXPECT_DOUBLE_EQ(budget.remaining(), 9e-3 - 9e-3 / 50.0);
  const StepBudget last = budget.Plan(1.0, 10);  // one step left: its share is all that is left
  EXPECT_DOUBLE_EQ(last.share, 9e-3 - 9e-3 / 50.0);
  EXPECT_DOUBLE_EQ(last.limit, last.share);
}

// random-16 and random-32 at sigma 1 m with 4 pre-flight fixes: a first step's young filters spend
// more than its share. random-16 layout 2 borrows within its limit, so its every step is kept and
// its recounted ledger is what the budget charged; random-32 layout 2 at delta 0.001 has a start
// over its limit, yet the flight's own ledger stays within delta, and so it says kept.
TEST(RiskBudget, AStepOverItsShareBorrowsAndTheFlightKeepsItsLedgerWithinDelta) {
  struct Case { int uavs; double delta; bool within_limits; };
  for (const Case c : {Case{16, 0.01, true}, Case{32, 0.001, false}}) {
    GeneratorSettings settings;
    settings.uavs = c.uavs;
    settings.seed = 2;
    Scenario scenario = *GenerateScenario(settings).scenario;
    scenario.filter.preflight_fixes = 4;
    scenario.risk.mission = c.delta;
    const MissionResult result = RunMission(scenario);
    ASSERT_EQ(result.status, MissionStatus::kCompleted) << c.uavs;
    const RiskBudgetMetrics& budget = *result.metrics.risk.budget;
    const double recount = test::RecountedPairLedger(scenario, result);
    EXPECT_LE(recount, c.delta) << c.uavs;
    EXPECT_TRUE(budget.kept) << c.uavs;
    if (c.within_limits) {
      EXPECT_GE(budget.borrowed, 1);
      EXPECT_EQ(budget.not_kept, 0);
      EXPECT_NEAR(budget.remaining, c.delta - recount, 1e-12);
    } else {
      ASSERT_GE(budget.not_kept, 1);
      // Charged its share only: more is left than delta less the ledger.
      EXPECT_GT(budget.remaining, c.delta - recount);
    }
  }
}

// Wilson's score interval's lower end for k of n at z = 1.96.
double WilsonLow(int k, int n) {
  const double z = 1.96, p = static_cast<double>(k) / n;
  const double centre = p + z * z / (2.0 * n);
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n));
  return (centre - half) / (1.0 + z * z / n);
}

// Over noise draws of one crossing (circle-8: every UAV bound for its antipode, through the
// centre, at sigma 1 m), the fraction of missions with any contact is at most delta: Wilson's
// interval around it reaches delta.
TEST(RiskBudget, TheFractionOfMissionsWithAContactStaysWithinDelta) {
  const int missions = 200;
  const double delta = 0.1;
  int with_contact = 0, kept = 0;
  for (int m = 0; m < missions; ++m) {
    GeneratorSettings circle;
    circle.layout = GeneratedLayout::kCircle;
    circle.uavs = 8;
    Scenario scenario = *GenerateScenario(circle).scenario;
    scenario.risk.mission = delta;
    scenario.seed = 5000 + static_cast<std::uint64_t>(m);
    scenario.output.trajectories = false;
    const MissionResult result = RunMission(scenario);
    if (result.metrics.collisions > 0) ++with_contact;
    if (result.metrics.risk.budget->kept) ++kept;
  }
  EXPECT_EQ(kept, missions);
  EXPECT_LE(WilsonLow(with_contact, missions), delta) << with_contact << " of " << missions;
}

// Two UAVs 1.5 m apart (bodies 1 m), each seen to 1 m: at the first fix the pair may already be
// touching with probability about Q(0.5 / sqrt 2) = 0.36 (the estimates' offset is itself
// noisy), beyond any delta below it whatever the plan.
TEST(RiskBudget, StartsCloserThanTheGpsCanSeparateAreNamed) {
  Scenario scenario;
  scenario.max_steps = 60;
  scenario.risk.mission = 0.05;
  scenario.uavs.resize(2);
  scenario.uavs[0].id = "A";
  scenario.uavs[0].target = Vec2(30.0, 0.0);
  scenario.uavs[1].id = "B";
  scenario.uavs[1].start = Vec2(0.0, 1.5);
  scenario.uavs[1].target = Vec2(-30.0, 1.5);
  const MissionResult result = RunMission(scenario);
  const RiskBudgetMetrics& budget = *result.metrics.risk.budget;
  EXPECT_FALSE(budget.kept);
  ASSERT_GE(budget.not_kept, 1);
  ASSERT_FALSE(budget.steps_not_kept.empty());
  EXPECT_EQ(budget.steps_not_kept[0].t, 0.0);
  EXPECT_EQ(budget.steps_not_kept[0].reason, BudgetShortfall::kStartSeparation);
  EXPECT_GT(budget.steps_not_kept[0].spent, 0.05);
  EXPECT_GT(budget.overrun, 0.0);
  for (const BudgetStepNotKept& step : budget.steps_not_kept) EXPECT_EQ(step.reason, BudgetShortfall::kStartSeparation);
  // Each marked step was charged its share only: the steps after it keep theirs of what is left.
  EXPECT_GE(budget.remaining, 0.0);
}

bool NamesRiskMission(const json::ScenarioParse& parse) {
  return !parse.scenario && std::any_of(parse.errors.begin(), parse.errors.end(),
                                        [](const FieldError& e) { return e.path == "risk.mission"; });
}

TEST(RiskBudget, TheBudgetIsCheckedAndExclusiveWithEpsilon) {
  nlohmann::json document = {{"uavs", {{{"id", "A"}, {"start", {0, 0}}, {"target", {50, 0}}}}}};
  document["risk"] = {{"mission", 0.01}};
  EXPECT_TRUE(json::ParseScenario(document).scenario.has_value());
  nlohmann::json both = document;
  both["epsilon"] = 0.01;
  EXPECT_TRUE(NamesRiskMission(json::ParseScenario(both)));
  nlohmann::json obstacle = document;
  obstacle["obstacle_epsilon"] = 0.01;
  EXPECT_TRUE(NamesRiskMission(json::ParseScenario(obstacle)));
  for (const double delta : {0.0, 1.0, -0.1, 1.5, 1e-13}) {
    nlohmann::json bad = document;
    bad["risk"]["mission"] = delta;
    EXPECT_TRUE(NamesRiskMission(json::ParseScenario(bad))) << delta;
  }
  nlohmann::json unknown = document;
  unknown["risk"]["per_step"] = 0.1;
  const json::ScenarioParse parse = json::ParseScenario(unknown);
  EXPECT_FALSE(parse.scenario.has_value());
}

// The same guarantee by a uniform split: delta over every pair and every step the mission may
// take (its forecast at the start), at one epsilon for every pair-step.
TEST(RiskBudget, TheAllocationFliesLessDetourThanAUniformSplit) {
  const double delta = 0.01;
  double budget_extra = 0.0, uniform_extra = 0.0;
  for (std::uint64_t layout = 1; layout <= 3; ++layout) {
    Scenario budgeted = Random(8, layout);
    budgeted.risk.mission = delta;
    budgeted.output.trajectories = false;
    const MissionResult b = RunMission(budgeted);
    ASSERT_TRUE(b.metrics.risk.budget->kept) << layout;
    Scenario uniform = Random(8, layout);
    double longest = 0.0;
    for (const UavSpec& u : uniform.uavs) longest = std::max(longest, (u.target - u.start).norm() / u.v_max);
    const double steps = std::ceil(1.5 * longest / uniform.tau);
    const double pairs = 8.0 * 7.0 / 2.0;
    uniform.epsilon = delta / (pairs * steps);
    uniform.output.trajectories = false;
    const MissionResult u = RunMission(uniform);
    ASSERT_LE(u.steps, steps) << layout << ": the uniform split's guarantee needs its steps";
    budget_extra += b.metrics.extra_distance;
    uniform_extra += u.metrics.extra_distance;
  }
  EXPECT_LT(budget_extra, uniform_extra);
}

}  // namespace
}  // namespace ecaso
