// Whole missions: the shipped examples fly without collisions under the safe methods, the
// straight-line baseline collides, and the loop's bookkeeping matches independent recomputation.
#include "step/closest_approach.h"
#include "ecaso/enum_names.h"
#include "ecaso/mission.h"
#include "scenario_files.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

namespace {

using ecaso::PlannerMethod;

ecaso::Scenario LoadExample(const std::string& name) { return ecaso::test::ExampleScenario(name); }

struct ExampleCase {
  const char* file;
  PlannerMethod method;
};

class SafeMethodsOnExamples : public ::testing::TestWithParam<ExampleCase> {};

TEST_P(SafeMethodsOnExamples, CompleteWithoutCollisions) {
  ecaso::Scenario scenario = LoadExample(GetParam().file);
  scenario.planner.method = GetParam().method;
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  EXPECT_EQ(result.status, ecaso::MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_GT(result.metrics.min_clearance, 0.0);
  for (const auto& uav : result.uavs) EXPECT_TRUE(uav.arrived) << uav.id;
}

INSTANTIATE_TEST_SUITE_P(
    Examples, SafeMethodsOnExamples,
    ::testing::Values(ExampleCase{"paper-8uav.json", PlannerMethod::kMiqp}, ExampleCase{"paper-8uav.json", PlannerMethod::kNlp},
                      ExampleCase{"paper-8uav.json", PlannerMethod::kLinearized},
                      ExampleCase{"two-uav-head-on.json", PlannerMethod::kMiqp},
                      ExampleCase{"two-uav-head-on.json", PlannerMethod::kNlp},
                      ExampleCase{"two-uav-head-on.json", PlannerMethod::kLinearized},
                      ExampleCase{"circle-16.json", PlannerMethod::kMiqp}, ExampleCase{"circle-16.json", PlannerMethod::kNlp},
                      ExampleCase{"circle-16.json", PlannerMethod::kLinearized},
                      ExampleCase{"paper-8uav.json", PlannerMethod::kQp},
                      ExampleCase{"two-uav-head-on.json", PlannerMethod::kQp},
                      ExampleCase{"circle-16.json", PlannerMethod::kQp},
                      ExampleCase{"paper-8uav-3d.json", PlannerMethod::kQp},
                      ExampleCase{"paper-8uav-3d-cylinder.json", PlannerMethod::kQp}),
    [](const auto& test_info) {
      std::string name = std::string(test_info.param.file).substr(0, std::string(test_info.param.file).find('.')) + "_" +
                         ecaso::AsString(test_info.param.method);
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

TEST(Mission, StraightLinesCollideOnThePaperScenario) {
  ecaso::Scenario scenario = LoadExample("paper-8uav.json");
  scenario.planner.method = PlannerMethod::kNone;
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  EXPECT_GT(result.metrics.collisions, 0);
  EXPECT_EQ(static_cast<std::size_t>(result.metrics.collisions), result.collision_events.size());
}

// Everything a mission flies and measures, bit for bit, apart from the wall-clock solver timings
// (the CLI and HTTP byte-identity of whole result documents is world_regression_test's).
bool SameFlight(const ecaso::MissionResult& a, const ecaso::MissionResult& b) {
  const auto same_points = [](const std::vector<ecaso::Vec2>& p, const std::vector<ecaso::Vec2>& q) {
    if (p.size() != q.size()) return false;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p[i].x() != q[i].x() || p[i].y() != q[i].y()) return false;
    return true;
  };
  if (a.status != b.status || a.steps != b.steps || a.mission_time != b.mission_time) return false;
  if (a.trajectories.size() != b.trajectories.size()) return false;
  for (std::size_t k = 0; k < a.trajectories.size(); ++k) {
    const auto& p = a.trajectories[k];
    const auto& q = b.trajectories[k];
    if (p.id != q.id || p.t != q.t || !same_points(p.true_pos, q.true_pos) || !same_points(p.gps, q.gps) ||
        !same_points(p.estimate, q.estimate) || !same_points(p.velocity, q.velocity))
      return false;
  }
  const auto& m = a.metrics;
  const auto& n = b.metrics;
  return m.collisions == n.collisions && m.min_separation == n.min_separation && m.min_clearance == n.min_clearance &&
         m.extra_distance == n.extra_distance && m.chance_violations == n.chance_violations &&
         m.solver.solves == n.solver.solves && m.solver.failures == n.solver.failures;
}

TEST(Mission, SameScenarioAndSeedGiveIdenticalResultsApartFromTimings) {
  ecaso::Scenario scenario = LoadExample("paper-8uav.json");
  scenario.planner.method = PlannerMethod::kNlp;
  const ecaso::MissionResult first = ecaso::RunMission(scenario);
  EXPECT_TRUE(SameFlight(first, ecaso::RunMission(scenario)));
  scenario.seed = 2;
  EXPECT_FALSE(SameFlight(first, ecaso::RunMission(scenario)));
}

TEST(Mission, TrajectoryBookkeepingMatchesItsOwnDefinition) {
  ecaso::Scenario scenario = LoadExample("two-uav-head-on.json");
  scenario.planner.method = PlannerMethod::kLinearized;
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  for (std::size_t k = 0; k < result.trajectories.size(); ++k) {
    const auto& path = result.trajectories[k];
    ASSERT_EQ(path.t.size(), path.true_pos.size());
    ASSERT_EQ(path.t.size(), path.gps.size() + 1);
    ASSERT_EQ(path.gps.size(), path.velocity.size());
    ASSERT_EQ(path.gps.size(), path.estimate.size());
    double length = 0.0;
    for (std::size_t i = 0; i + 1 < path.true_pos.size(); ++i) {
      // The true motion is exactly the command times tau.
      EXPECT_NEAR((path.true_pos[i + 1] - path.true_pos[i] - path.velocity[i] * scenario.tau).norm(), 0.0, 1e-12);
      EXPECT_LE(path.velocity[i].norm(), scenario.uavs[k].v_max);
      length += (path.true_pos[i + 1] - path.true_pos[i]).norm();
    }
    EXPECT_NEAR(result.uavs[k].path_length, length, 1e-9);
    const double straight = (scenario.uavs[k].target - scenario.uavs[k].start).norm();
    EXPECT_NEAR(result.uavs[k].extra_distance, length - straight, 1e-9);
    EXPECT_NEAR(result.uavs[k].final_error, (path.true_pos.back() - scenario.uavs[k].target).norm(), 1e-12);
  }
}

// |v| <= v_max is a row of every method, but Ipopt and Bonmin meet it to their tolerance only
// (5.000000025 m/s at v_max 5) and a velocity scaled to v_max can have a norm an ulp above it.
// Every command flown keeps within v_max exactly, under every method and every miqp solver; on
// this head-on pair each of them commanded over it before the clip.
TEST(Mission, EveryMethodCommandsWithinVMaxExactly) {
  const ecaso::Scenario example = LoadExample("two-uav-head-on.json");
  for (const auto& method : ecaso::NameTable(PlannerMethod{})) {
    for (const auto& solver : ecaso::NameTable(ecaso::MiqpSolver{})) {
      if (method.value != PlannerMethod::kMiqp && solver.value != ecaso::PlannerSettings{}.miqp_solver) continue;
      ecaso::Scenario scenario = example;
      scenario.planner.method = method.value;
      scenario.planner.miqp_solver = solver.value;
      const ecaso::MissionResult result = ecaso::RunMission(scenario);
      const std::string label = std::string(method.name) + (method.value == PlannerMethod::kMiqp ? std::string(" ") + solver.name : "");
      std::size_t commands = 0, over = 0;
      double fastest = 0.0;
      for (std::size_t k = 0; k < result.trajectories.size(); ++k)
        for (const ecaso::Vec2& velocity : result.trajectories[k].velocity) {
          ++commands;
          over += velocity.norm() > scenario.uavs[k].v_max;
          fastest = std::max(fastest, velocity.norm() - scenario.uavs[k].v_max);
        }
      EXPECT_GT(commands, 0u) << label;
      EXPECT_EQ(over, 0u) << label << ": " << over << " of " << commands << " commands over v_max, by up to " << fastest
                          << " m/s";
    }
  }
}

TEST(Mission, MinSeparationMatchesDenseSamplingOfTheTruePaths) {
  ecaso::Scenario scenario = LoadExample("paper-8uav.json");
  scenario.planner.method = PlannerMethod::kNone;
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  double sampled = INFINITY;
  const int steps = result.steps;
  for (int i = 0; i < steps; ++i) {
    for (std::size_t a = 0; a < result.trajectories.size(); ++a) {
      for (std::size_t b = a + 1; b < result.trajectories.size(); ++b) {
        const auto& pa = result.trajectories[a];
        const auto& pb = result.trajectories[b];
        if (static_cast<std::size_t>(i + 1) >= pa.true_pos.size() || static_cast<std::size_t>(i + 1) >= pb.true_pos.size())
          continue;
        for (int s = 0; s <= 1000; ++s) {
          const double f = s / 1000.0;
          const ecaso::Vec2 xa = pa.true_pos[i] + (pa.true_pos[i + 1] - pa.true_pos[i]) * f;
          const ecaso::Vec2 xb = pb.true_pos[i] + (pb.true_pos[i + 1] - pb.true_pos[i]) * f;
          sampled = std::min(sampled, (xa - xb).norm());
        }
      }
    }
  }
  EXPECT_LE(result.metrics.min_separation, sampled + 1e-12);
  EXPECT_NEAR(result.metrics.min_separation, sampled, 0.01);
}

TEST(ClosestApproach, AgreesWithBruteForceOnRandomSegments) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int trial = 0; trial < 200; ++trial) {
    const ecaso::Vec2 a0(u(rng), u(rng)), va(u(rng), u(rng)), b0(u(rng), u(rng)), vb(u(rng), u(rng));
    double brute = INFINITY;
    for (int s = 0; s <= 20000; ++s) {
      const double t = s / 20000.0;
      brute = std::min(brute, ((a0 + va * t) - (b0 + vb * t)).norm());
    }
    EXPECT_NEAR(ecaso::internal::ClosestApproachOverStep(a0, va, b0, vb, 1.0).distance, brute, 1e-3);
  }
}

// Without the landing order (arrival_priority false) a shared pad jams; with it both land
// (tests/fleet_test.cpp).
TEST(Mission, UavsSharingATargetEndInDeadlockOrMaxStepsNeverColliding) {
  const ecaso::Scenario scenario = ecaso::test::ScenarioFromText(R"({"planner": {"method": "linearized"}, "max_steps": 200, "arrival_priority": false,
    "uavs": [{"id": "A", "start": [0, 0], "target": [20, 0]}, {"id": "B", "start": [40, 0], "target": [20, 0]}]})");
  ASSERT_FALSE(scenario.uavs.empty());
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  EXPECT_TRUE(result.status == ecaso::MissionStatus::kDeadlock || result.status == ecaso::MissionStatus::kMaxSteps);
  EXPECT_FALSE(result.uavs[0].arrived && result.uavs[1].arrived);
  EXPECT_EQ(result.metrics.collisions, 0);
}

TEST(Mission, StopsWithTimeoutWhenAskedAndKeepsWhatWasFlown) {
  ecaso::Scenario scenario = LoadExample("paper-8uav.json");
  scenario.planner.method = PlannerMethod::kNone;
  int polls = 0;
  ecaso::MissionControl control;
  control.should_stop = [&] { return ++polls > 5; };
  const ecaso::MissionResult result = ecaso::RunMission(scenario, control);
  EXPECT_EQ(result.status, ecaso::MissionStatus::kTimeout);
  EXPECT_EQ(result.steps, 5);
  EXPECT_EQ(result.trajectories[0].true_pos.size(), 6u);
}

TEST(Mission, FilterUncertaintyShrinksTheSafetyDistanceAsFixesAccumulate) {
  ecaso::Scenario scenario = LoadExample("two-uav-head-on.json");
  scenario.planner.method = PlannerMethod::kLinearized;
  scenario.planner.uncertainty = ecaso::UncertaintySource::kFilter;
  scenario.output.diagnostics = true;
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  ASSERT_FALSE(result.diagnostics.empty());
  EXPECT_FALSE(result.metrics.safety_distance.has_value());  // varies step to step
  // Relative sigma under q = 0 after n fixes: sqrt(2 sigma^2 / n), n = t / tau + 1.
  for (const auto& d : result.diagnostics) {
    const double n = d.t / scenario.tau + 1.0;
    EXPECT_NEAR(d.sigma, std::sqrt(2.0 * 1.0 / n), 1e-9);
  }
}

}  // namespace
