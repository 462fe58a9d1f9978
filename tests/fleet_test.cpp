// Fleet-scale mission behaviour (issue 9): landing order for pads closer than the required
// separation, a stall detector that sees a jam through GPS noise, grid-based pair building and
// collision counting that agree with brute force, and the generated-fleet regressions.
#include "closest_approach.h"
#include "ecaso/chance.h"
#include "ecaso/controller.h"
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "json_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

using ecaso::MissionStatus;
using ecaso::PlannerMethod;
using ecaso::Scenario;
using ecaso::Vec2;

Scenario Parse(const std::string& text) {
  auto parse = ecaso::json::ParseScenarioText(text);
  EXPECT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors[0].message);
  return *parse.scenario;
}

Scenario Generated(ecaso::GeneratedLayout layout, int uavs, std::uint64_t seed, PlannerMethod method, double sigma = 1.0) {
  ecaso::GeneratorSettings settings;
  settings.layout = layout;
  settings.uavs = uavs;
  settings.seed = seed;
  settings.method = method;
  settings.sigma = sigma;
  return *ecaso::GenerateScenario(settings).scenario;
}

// Two UAVs that arrive together at pads `gap` m apart, under `method`.
Scenario PadsApart(double gap, PlannerMethod method) {
  Scenario s = Parse(R"({"max_steps": 300, "uavs": [
      {"id": "A", "start": [0, 0], "target": [30, 0]},
      {"id": "B", "start": [0, 10], "target": [30, 0]}]})");
  s.uavs[1].target = Vec2(30.0, gap);
  s.uavs[1].start = Vec2(0.0, gap + 10.0);
  s.planner.method = method;
  return s;
}

class CloseLandingPads : public ::testing::TestWithParam<std::tuple<double, PlannerMethod>> {};

// The jam of issue 9: pads 3 m apart (the generator allows it) against a required 3.74 m. With
// the landing order the first UAV lands and leaves, then the second lands on its own pad.
TEST_P(CloseLandingPads, EveryUavLandsOnItsOwnPadWithoutCollision) {
  const auto [gap, method] = GetParam();
  const Scenario s = PadsApart(gap, method);
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted) << ecaso::AsString(result.status) << " after " << result.steps;
  for (const auto& uav : result.uavs) {
    EXPECT_TRUE(uav.arrived) << uav.id;
    EXPECT_LT(uav.final_error, 1.0) << uav.id;  // true distance to its own pad: tolerance plus filter error
  }
  EXPECT_EQ(result.metrics.collisions, 0);
  // The lower index has priority: A lands no later than B.
  ASSERT_TRUE(result.uavs[0].arrival_time && result.uavs[1].arrival_time);
  EXPECT_LE(*result.uavs[0].arrival_time, *result.uavs[1].arrival_time);
  // Holding costs at most a few steps over the straight flight (30 m at 5 m/s: 6 steps).
  EXPECT_LE(result.steps, 6 + 10);
}

INSTANTIATE_TEST_SUITE_P(Gaps, CloseLandingPads,
                         ::testing::Combine(::testing::Values(0.0, 1.5, 3.0, 3.6),
                                            ::testing::Values(PlannerMethod::kLinearized, PlannerMethod::kNlp)));

// Without the landing order the same pair hovers short of both pads. The stall detector must
// see that jam through the noise and end the mission as a deadlock, long before max_steps; the
// old detector (no UAV moved over 1 cm) never fired, because GPS noise moves a hovering UAV more.
TEST(StallDetector, SeesAJamThroughGpsNoise) {
  Scenario s = PadsApart(3.0, PlannerMethod::kLinearized);
  s.arrival_priority = false;
  s.max_steps = 400;
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kDeadlock) << ecaso::AsString(result.status) << " after " << result.steps;
  EXPECT_LT(result.steps, 100);
  EXPECT_FALSE(result.uavs[0].arrived && result.uavs[1].arrived);
  // The jam was real and noisy: in the last stall_steps steps some UAV moved more than 1 cm in a step.
  double largest_move = 0.0;
  for (const auto& path : result.trajectories) {
    const std::size_t n = path.true_pos.size();
    for (std::size_t i = n - static_cast<std::size_t>(s.stall_steps); i < n; ++i)
      largest_move = std::max(largest_move, (path.true_pos[i] - path.true_pos[i - 1]).norm());
  }
  EXPECT_GT(largest_move, 0.01);
}

// A fleet that keeps making progress is never called stalled, even when it is slow: 0.2 m a step.
TEST(StallDetector, SlowSteadyProgressIsNotAStall) {
  Scenario s = Parse(R"({"max_steps": 400, "planner": {"method": "linearized"},
      "uavs": [{"id": "A", "start": [0, 0], "target": [40, 0], "v_max": 0.2, "sigma": 0.05}]})");
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted) << ecaso::AsString(result.status);
  EXPECT_GE(result.steps, 200);
}

// Pair building on a uniform grid keeps exactly the pairs of the double loop, in its order:
// every (a, b) with |estimate_a - estimate_b| <= required + (v_a + v_b) tau, where required is
// max(lambda, D_th) from the closed-form safety distance (gps uncertainty).
TEST(PairBuilding, GridCandidatesMatchTheDoubleLoopOnARandomFleet) {
  const Scenario s = Generated(ecaso::GeneratedLayout::kRandom, 200, 3, PlannerMethod::kLinearized);
  ecaso::Controller controller(ecaso::ControllerSettingsOf(s), s.uavs);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Vec2> truth;
  for (const auto& u : s.uavs) truth.push_back(u.start);
  const double lambda = ecaso::ComputeSafetyDistance(s.epsilon, std::sqrt(2.0), 1.0).lambda;
  int checked = 0;
  for (int step = 0; step < 6; ++step) {
    std::vector<std::optional<Vec2>> fixes(truth.size());
    for (std::size_t k = 0; k < truth.size(); ++k)
      if (controller.uavs()[k].active) fixes[k] = truth[k] + Vec2(noise(rng), noise(rng));
    const ecaso::StepReport& report = controller.Step(fixes);
    std::vector<std::pair<int, int>> expected, actual;
    const int n = static_cast<int>(report.commands.size());
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        if ((report.commands[a].estimate - report.commands[b].estimate).norm() <= std::max(lambda, 1.0) + 10.0)
          expected.emplace_back(a, b);
    for (const auto& pair : report.pairs) {
      actual.emplace_back(pair.a, pair.b);
      EXPECT_NEAR(pair.required, lambda, 1e-9);
    }
    EXPECT_EQ(actual, expected) << "step " << step;
    checked += static_cast<int>(expected.size());
    for (const auto& command : report.commands) truth[command.slot] += command.velocity * s.tau;
  }
  EXPECT_GT(checked, 50);  // the fleet is dense enough to test something
}

// Collision counting on a grid against a brute-force recount from the flown trajectories: every
// pair, every step, closest approach of the linear true motion.
TEST(CollisionCounting, GridCountMatchesABruteForceRecountOfTheTrajectories) {
  for (PlannerMethod method : {PlannerMethod::kNone, PlannerMethod::kLinearized}) {
    Scenario s = Generated(ecaso::GeneratedLayout::kRandom, 60, 5, method);
    const ecaso::MissionResult result = ecaso::RunMission(s);
    int collisions = 0;
    double least = INFINITY, least_clearance = INFINITY;
    const std::size_t k_count = s.uavs.size();
    for (int step = 0; step < result.steps; ++step) {
      for (std::size_t a = 0; a < k_count; ++a) {
        const auto& pa = result.trajectories[a];
        if (static_cast<int>(pa.velocity.size()) <= step) continue;  // arrived earlier
        for (std::size_t b = a + 1; b < k_count; ++b) {
          const auto& pb = result.trajectories[b];
          if (static_cast<int>(pb.velocity.size()) <= step) continue;
          const double distance = ecaso::internal::ClosestApproachOverStep(pa.true_pos[step], pa.velocity[step],
                                                                            pb.true_pos[step], pb.velocity[step], s.tau)
                                      .distance;
          least = std::min(least, distance);
          least_clearance = std::min(least_clearance, distance - 1.0);
          collisions += distance < 1.0;
        }
      }
    }
    EXPECT_EQ(result.metrics.collisions, collisions) << ecaso::AsString(method);
    EXPECT_EQ(result.metrics.min_separation, least) << ecaso::AsString(method);
    EXPECT_EQ(result.metrics.min_clearance, least_clearance) << ecaso::AsString(method);
    if (method == PlannerMethod::kNone) EXPECT_GT(collisions, 0);  // the recount had something to find
  }
}

// Two UAVs far apart: the grid must widen until it finds the one pair, whatever its distance.
TEST(CollisionCounting, FarApartPairStillGivesItsClosestApproach) {
  const Scenario s = Parse(R"({"planner": {"method": "linearized"}, "uavs": [
      {"id": "A", "start": [0, 0], "target": [100, 0]}, {"id": "B", "start": [0, 500], "target": [100, 500]}]})");
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_NEAR(result.metrics.min_separation, 500.0, 1.0);
  ASSERT_TRUE(result.closest_approach);
}

}  // namespace
