// Fleet-scale mission behaviour: landing order for pads closer than the required
// separation, a stall detector that sees a jam through GPS noise, grid-based pair building and
// collision counting that agree with brute force, and the generated-fleet regressions.
#include "step/closest_approach.h"
#include "ecaso/chance.h"
#include "ecaso/controller.h"
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/enum_names.h"
#include "ecaso/validation.h"
#include "scenario_files.h"

#include <boost/math/distributions/normal.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

namespace {

using ecaso::MissionStatus;
using ecaso::PlannerMethod;
using ecaso::Scenario;
using ecaso::Vec2;

// Scenario text through the test support library (the JSON room stays out of this engine test).
Scenario Parse(const std::string& text) { return ecaso::test::ScenarioFromText(text); }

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

// A jam: pads 3 m apart (the generator allows it) against a required 3.74 m. With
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
  ASSERT_TRUE(result.uavs[0].arrival_time && result.uavs[1].arrival_time);
  // Holding costs at most a few steps over the straight flight (30 m at 5 m/s: 6 steps).
  EXPECT_LE(result.steps, 6 + 10);
}

INSTANTIATE_TEST_SUITE_P(Gaps, CloseLandingPads,
                         ::testing::Combine(::testing::Values(0.0, 1.5, 3.0, 3.6),
                                            ::testing::Values(PlannerMethod::kLinearized, PlannerMethod::kNlp)));

class DueFirstLandsFirst : public ::testing::TestWithParam<PlannerMethod> {};

// Pads 3.4 m apart (inside the required 3.74 m). A is listed first but has 60 m to fly (12 s);
// B has 40.5 m (8.1 s). Ranked by the scenario's order, B held off its pad until A had landed
// (random-16 seed 10's U05: 6 s late). The UAV due first lands first, so each lands within a
// step of its own straight flight at v_max, and the mission takes its lower bound.
TEST_P(DueFirstLandsFirst, EvenWhenListedSecond) {
  Scenario s = Parse(R"({"max_steps": 300, "uavs": [
      {"id": "A", "start": [0, 0], "target": [60, 0]},
      {"id": "B", "start": [20, 10], "target": [60, 3.4]}]})");
  s.planner.method = GetParam();
  const ecaso::MissionResult result = ecaso::RunMission(s);
  ASSERT_EQ(result.status, MissionStatus::kCompleted) << ecaso::AsString(result.status) << " after " << result.steps;
  EXPECT_EQ(result.metrics.collisions, 0);
  for (std::size_t k = 0; k < 2; ++k) {
    const double straight_flight = (s.uavs[k].target - s.uavs[k].start).norm() / s.uavs[k].v_max;
    ASSERT_TRUE(result.uavs[k].arrival_time) << s.uavs[k].id;
    EXPECT_LE(*result.uavs[k].arrival_time, std::ceil(straight_flight) * s.tau + s.tau) << s.uavs[k].id;
  }
  EXPECT_LT(*result.uavs[1].arrival_time, *result.uavs[0].arrival_time);
}

std::string MethodName(const ::testing::TestParamInfo<PlannerMethod>& method) { return ecaso::AsString(method.param); }

INSTANTIATE_TEST_SUITE_P(Methods, DueFirstLandsFirst, ::testing::Values(PlannerMethod::kQp, PlannerMethod::kLinearized),
                         MethodName);

// Three pads within the required distance of each other on random-64 (the fleet-quick.json seed
// 8452801434837984): U06 lands first, U07 and U62 hold. With the hold points straight out from
// the pads, U07 held on U06's approach, 8 m out; constraint (5) forbids U06 any step away from
// its pad, so it could not get round and the mission ended `deadlock` with 61 of 64 landed.
TEST(LandingOrder, HoldersStayOffTheApproachOfTheUavTheyWaitFor) {
  const Scenario s = Generated(ecaso::GeneratedLayout::kRandom, 64, 8452801434837984ULL, PlannerMethod::kLinearized);
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted) << ecaso::AsString(result.status) << " after " << result.steps;
  for (const auto& uav : result.uavs) EXPECT_TRUE(uav.arrived) << uav.id;
  EXPECT_EQ(result.metrics.collisions, 0);
}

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

// The jam of QpPlanner.TheStallRuleOpensAWedge inside its fleet: random-1000 seed 3 ended in
// `deadlock` after 186 steps with 997 of 1000 landed, before the stall rule.
TEST(RandomFleetRegression, Random1000Seed3LandsEveryUavUnderQp) {
  const Scenario s = Generated(ecaso::GeneratedLayout::kRandom, 1000, 3, PlannerMethod::kQp);
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted) << ecaso::AsString(result.status) << " after " << result.steps;
  EXPECT_EQ(std::count_if(result.uavs.begin(), result.uavs.end(), [](const auto& u) { return u.arrived; }), 1000);
}

// random-512 seed 2 (step-0 collisions): U275 and U452 start 3.16 m apart, and their
// first fixes put them 0.87 m apart the wrong way round. Parting them along the estimated
// direction drove them through each other (contact at t = 0.36 s, at eps = 0.01 and 1e-4 alike).
// Here the controller gets those first fixes, then exact ones; the true chords (closed form) must
// stay clear of D_th every step, the pair must move as one while its sides are unknown, and both
// must land.
TEST(SidesUnknown, FirstFixesTheWrongWayRoundDoNotDriveAPairThroughItself) {
  const Scenario s = Parse(R"({"max_steps": 80, "uavs": [
      {"id": "A", "start": [0, 0], "target": [-40, 150]},
      {"id": "B", "start": [0, 3.16], "target": [-40, -150]}]})");
  ecaso::Controller controller(ecaso::ControllerSettingsOf(s), s.uavs);
  std::vector<Vec2> truth = {s.uavs[0].start, s.uavs[1].start};
  double least = INFINITY;
  int steps = 0;
  for (; steps < s.max_steps && !controller.AllArrived(); ++steps) {
    std::vector<std::optional<Vec2>> fixes(2);
    for (int k = 0; k < 2; ++k)
      if (controller.uavs()[k].active) fixes[k] = truth[k];
    if (steps == 0) fixes = {Vec2(0.0, 0.87), Vec2(0.0, 0.0)};
    const ecaso::StepReport& report = controller.Step(fixes);
    std::vector<Vec2> velocity(2, Vec2::Zero());
    for (const ecaso::UavCommand& command : report.commands) velocity[command.slot] = command.velocity;
    if (report.commands.size() == 2) {
      least = std::min(least, ecaso::internal::ClosestApproachOverStep(truth[0], velocity[0], truth[1], velocity[1], s.tau).distance);
      if (steps == 0) {
        EXPECT_LE((velocity[0] - velocity[1]).norm() * s.tau, 0.05 * std::sqrt(2.0) + 1e-9);
      }
    }
    for (int k = 0; k < 2; ++k) truth[k] += velocity[k] * s.tau;
  }
  EXPECT_TRUE(controller.AllArrived()) << "after " << steps << " steps";
  EXPECT_GT(least, 1.0);
}

// circle-256 at eps 1e-5 under `filter` (noise seeds 8914192399394972 and 3120114399609104):
// ring neighbours whose estimates came within Phi^-1(1 - eps) s_est of each other moved as one
// for 40 steps, each step drifting 0.05 m per axis towards each other, the way their straight
// lines converge, until they touched (0.002 m at t = 57 s). Here A and B fly side by side 1.6 m
// apart on crossing lines, with exact fixes, so their estimated sides stay unknown for about 14
// steps at eps 1e-5 while their straight-line velocities close at 0.19 m/s. The true chords
// (closed form) must stay clear of D_th, and both must land.
TEST(SidesUnknown, APairThatMovesAsOneDoesNotDriftTogether) {
  const Scenario s = Parse(R"({"epsilon": 1e-5, "max_steps": 300, "uavs": [
      {"id": "A", "start": [0, 0.8], "target": [200, -3]},
      {"id": "B", "start": [0, -0.8], "target": [200, 3]}]})");
  ecaso::Controller controller(ecaso::ControllerSettingsOf(s), s.uavs);
  std::vector<Vec2> truth = {s.uavs[0].start, s.uavs[1].start};
  double least = INFINITY;
  int steps = 0, as_one_steps = 0;
  for (; steps < s.max_steps && !controller.AllArrived(); ++steps) {
    std::vector<std::optional<Vec2>> fixes(2);
    for (int k = 0; k < 2; ++k)
      if (controller.uavs()[k].active) fixes[k] = truth[k];
    const ecaso::StepReport& report = controller.Step(fixes);
    std::vector<Vec2> velocity(2, Vec2::Zero());
    for (const ecaso::UavCommand& command : report.commands) velocity[command.slot] = command.velocity;
    if (report.commands.size() == 2) {
      least = std::min(least, ecaso::internal::ClosestApproachOverStep(truth[0], velocity[0], truth[1], velocity[1], s.tau).distance);
      // The controller's own sides-unknown test, recomputed: |d| < Phi^-1(1 - eps) s_est.
      const double s_est = std::sqrt(report.commands[0].covariance.diagonal().maxCoeff() +
                                     report.commands[1].covariance.diagonal().maxCoeff());
      const double quantile = boost::math::quantile(boost::math::normal(), 1.0 - s.epsilon);
      as_one_steps += (report.commands[0].estimate - report.commands[1].estimate).norm() < quantile * s_est;
    }
    for (int k = 0; k < 2; ++k) truth[k] += velocity[k] * s.tau;
  }
  EXPECT_GE(as_one_steps, 5);
  EXPECT_TRUE(controller.AllArrived()) << "after " << steps << " steps";
  EXPECT_GT(least, 1.0);
}

// Pair building on a uniform grid keeps exactly the pairs of the double loop, in its order:
// every (a, b) with |estimate_a - estimate_b| <= required + (v_a + v_b) tau, where required is
// max(lambda, D_th) from the closed-form safety distance (gps uncertainty), and at the first
// fix the direction-free D_th + s sqrt(2 ln(1/eps)) (no margin over the estimate's error yet).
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
    const double required =
        step == 0 ? 1.0 + std::sqrt(2.0) * std::sqrt(2.0 * std::log(1.0 / s.epsilon)) : std::max(lambda, 1.0);
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        if ((report.commands[a].estimate - report.commands[b].estimate).norm() <= required + 10.0)
          expected.emplace_back(a, b);
    for (const auto& pair : report.pairs) {
      actual.emplace_back(pair.a, pair.b);
      ASSERT_NEAR(pair.required, required, 1e-9) << "step " << step;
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
          // One contact, one collision: a pair in contact at a step's start was counted already.
          const bool in_contact_already = step > 0 && (pa.true_pos[step] - pb.true_pos[step]).norm() < 1.0;
          collisions += distance < 1.0 && !in_contact_already;
        }
      }
    }
    EXPECT_EQ(result.metrics.collisions, collisions) << ecaso::AsString(method);
    EXPECT_EQ(result.metrics.min_separation, least) << ecaso::AsString(method);
    EXPECT_EQ(result.metrics.min_clearance, least_clearance) << ecaso::AsString(method);
    if (method == PlannerMethod::kNone) {
      EXPECT_GT(collisions, 0);  // the recount had something to find
    }
  }
}

// Two UAVs flying side by side 1.5 m apart under `none` converge on pads 0.4 m apart: one contact
// that lasts, across many steps, until the first lands. It is one collision, not one per step.
TEST(CollisionCounting, OneLastingContactIsOneCollision) {
  const Scenario s = Parse(R"({"planner": {"method": "none"}, "uavs": [
      {"id": "A", "start": [0, 0], "target": [60, 0], "sigma": 0.001},
      {"id": "B", "start": [0, 1.5], "target": [60, 0.4], "sigma": 0.001}]})");
  const ecaso::MissionResult result = ecaso::RunMission(s);
  const auto& pa = result.trajectories[0];
  const auto& pb = result.trajectories[1];
  int steps_in_contact = 0;
  for (std::size_t step = 0; step < pa.velocity.size() && step < pb.velocity.size(); ++step)
    steps_in_contact += (pa.true_pos[step] - pb.true_pos[step]).norm() < 1.0;
  EXPECT_GT(steps_in_contact, 3);  // the contact does last
  EXPECT_EQ(result.metrics.collisions, 1);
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

namespace {

// random-256: collisions in the first 2 s between UAVs that start a few metres apart.
// Root cause, mission layer: under gps uncertainty the first estimate IS one GPS fix, so lambda
// had no margin over the estimate's error and the direction lean was uncorrected; pairs pressed
// together in step 0 began step 1 inside the required distance. Seed 14 collided at t = 0.95 s
// (0.996 m, U028 and U097); with the direction-free requirement while an estimate rests on one
// fix, it does not.
TEST(RandomFleetRegression, Random256Seed14FirstStepsWithoutCollision) {
  Scenario s = Generated(ecaso::GeneratedLayout::kRandom, 256, 14, PlannerMethod::kLinearized);
  s.max_steps = 3;
  s.output.trajectories = false;
  const ecaso::MissionResult result = ecaso::RunMission(s);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_GT(result.metrics.min_clearance, 0.0);
}

// A generated fleet flown by a method named in JSON: `qp` (fleet-solver's half-plane QP with
// in-step rows) is not in this branch, so the tests that need it fail here, by name, until the
// merge brings it.
std::optional<Scenario> GeneratedForMethod(int uavs, std::uint64_t seed, const std::string& method, double sigma) {
  const std::optional<PlannerMethod> named = ecaso::FromString<PlannerMethod>(method);
  if (!named) {
    ADD_FAILURE() << "planner.method " << method << " is not in this build";
    return std::nullopt;
  }
  Scenario scenario = Generated(ecaso::GeneratedLayout::kRandom, uavs, seed, *named, sigma);
  scenario.output.trajectories = false;
  return scenario;
}

// The second root cause of the random-256 collisions lies in the planner (fleet-solver's
// branch): a pair that starts a step near or inside its required distance is resolved by a
// lateral slide at up to 2 v_max, and the separation is held only at t + tau (linearized), so
// the relative path crosses the other UAV mid-step. Seed 10, step 1: U039 and U194 start 3.75 m
// apart by estimate (2.78 m true), slide past at 6.8 m/s, and pass 0.84 m apart at t = 1.39 s.
// `linearized` keeps that behaviour (1 collision here). `qp` collided twice in the first 3 steps
// (U111-U129 at t = 1.29 s, U039-U194 at t = 2.33 s): both pairs began a step inside R by
// estimate, and the midpoint and end rows let them slide past each other (2.86 m and 2.64 m
// apart by estimate in mid-step). qp now adds d . (v_a - v_b) >= 0 for such pairs, so their
// means never close within the step (QpPlanner.PairStartingInsideItsCircleNeverClosesInTheStep).
// The planner's side of it, from the flown trajectories: over the first 3 steps, no pair's means
// (the estimates the step was planned from, moved by the commanded velocities) come closer at any
// instant of the step than the lesser of lambda and where they started. Whether the true UAVs
// then also stay apart depends on the estimation error of the moment (docs/method.md, "qp").
// Every pair of a step of a flown mission: the least distance of its planned chord (the estimates
// the step was planned from, moved by the commanded velocities), by the closed form, and where it
// started, m.
template <typename Visit>
void ForEachPlannedChord(const ecaso::MissionResult& result, int step, double tau, Visit visit) {
  for (std::size_t a = 0; a < result.trajectories.size(); ++a)
    for (std::size_t b = a + 1; b < result.trajectories.size(); ++b) {
      const ecaso::Trajectory& ta = result.trajectories[a];
      const ecaso::Trajectory& tb = result.trajectories[b];
      if (static_cast<int>(ta.velocity.size()) <= step || static_cast<int>(tb.velocity.size()) <= step) continue;
      const double least =
          ecaso::internal::ClosestApproachOverStep(ta.estimate[step], ta.velocity[step], tb.estimate[step], tb.velocity[step], tau)
              .distance;
      visit(ta, tb, least, (ta.estimate[step] - tb.estimate[step]).norm());
    }
}

TEST(RandomFleetRegression, Random256Seed10NoMidStepCollisionUnderQp) {
  std::optional<Scenario> s = GeneratedForMethod(256, 10, "qp", 1.0);
  ASSERT_TRUE(s);
  s->max_steps = 3;
  const ecaso::MissionResult result = ecaso::RunMission(*s);
  constexpr double kLambda = 3.7362570177765697;  // eps 0.01, sigma_rel sqrt(2) m, D_th 1 m
  int close_pairs = 0;
  for (int step = 0; step < 3; ++step) {
    ForEachPlannedChord(result, step, s->tau, [&](const auto& ta, const auto& tb, double least, double start) {
      // A pair whose sides the estimates cannot yet tell apart moves as one instead, drifting at
      // most 0.05 m per axis: its estimates after n fixes (hovering or not, the commanded
      // velocity is known) have per-axis sigma 1 / sqrt(n) m each, and Phi^-1(0.99) = 2.3263.
      const double sides_unknown_below = 2.3263478740408408 * std::sqrt(2.0 / (step + 1));
      const double floor = start < sides_unknown_below ? start - 0.05 * std::sqrt(2.0) : std::min(start, kLambda);
      close_pairs += least < kLambda + 1.0;
      EXPECT_GE(least, floor - 1e-6) << "step " << step << " pair " << ta.id << "-" << tb.id;
    });
  }
  EXPECT_GT(close_pairs, 10);  // the crowd of this seed does come that close
}

// The last collisions at eps 0.01 (random-256 seed 10 here, random-1000 seeds 5 and 14): pairs
// crossing in steps 1 to 4, while the filters had averaged 2 to 4 fixes. Seed 10, step 1: U039
// and U194 planned a chord that kept 3.5 m >= lambda by estimate, while their relative estimation
// error was 3.1 m across it, and they touched at t = 1.9 s. With the whole chord in the half-plane
// n . x >= R and the error constant in the step, the chord's risk is at most
// Phi(-(R - D_th) / sigma_rel): 2.6 % at lambda. While a filter has at most 4 fixes, qp asks for
// R = D_th + Phi^-1(1 - eps) sigma_rel, which makes it eps. Checked from the flown trajectories
// with the closed-form closest approach, then the whole mission must have no contact.
TEST(RandomFleetRegression, Random256Seed10YoungFiltersCrossWithinTheirRisk) {
  std::optional<Scenario> s = GeneratedForMethod(256, 10, "qp", 1.0);
  ASSERT_TRUE(s);
  const ecaso::MissionResult result = ecaso::RunMission(*s);
  const double sigma_rel = std::sqrt(2.0) * 1.0;
  const double d_th = 1.0;
  const double young_requirement = d_th + sigma_rel * boost::math::quantile(boost::math::normal(), 1.0 - s->epsilon);
  int young_crossings = 0;
  for (int step = 1; step <= 3; ++step) {  // the filters hold step + 1 fixes
    ForEachPlannedChord(result, step, s->tau, [&](const auto& ta, const auto& tb, double least, double start) {
      const double sides_unknown_below = 2.3263478740408408 * std::sqrt(2.0 / (step + 1));
      if (start < sides_unknown_below) return;  // moves as one (the test above)
      const double floor = std::min(start, young_requirement);
      young_crossings += least < young_requirement + 1.0;
      EXPECT_GE(least, floor - 1e-6) << "step " << step << " pair " << ta.id << "-" << tb.id;
    });
  }
  EXPECT_GT(young_crossings, 10);
  EXPECT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
}

// The critical path (docs/method.md): random-8 seed 8's longest flight, U6 (54 m, an 11-step
// bound), slowed to 0.55 m/s behind U7 waiting short of its pad, and the mission took 14 steps
// (1.27 of the bound). The mission-time bound, from the scenario alone: 1.10 times
// max_k |T_k - S_k| / v_max rounded up to whole steps.
TEST(RandomFleetRegression, Random8Seed8LongestFlightIsNotHeldUp) {
  std::optional<Scenario> s = GeneratedForMethod(8, 8, "qp", 1.0);
  ASSERT_TRUE(s);
  double longest = 0.0;
  for (const auto& uav : s->uavs) longest = std::max(longest, (uav.target - uav.start).norm() / uav.v_max);
  const double bound = std::ceil(longest / s->tau - 1e-9) * s->tau;
  const ecaso::MissionResult result = ecaso::RunMission(*s);
  ASSERT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_LE(result.mission_time, 1.10 * bound) << "bound " << bound << " s";
}

// The landing order holds a UAV back only while it could reach the pad before the one near its
// own lands (docs/method.md, "Landing order"). random-8 seed 109: U7's pad is 4.18 m from U6's
// and U7 is due first (4.2 s against 6.8 s). Held back from the start, U6 turned round towards a
// hold point 14.6 m short of its pad, 2 s before U7 landed, and landed 2 steps late with 10.5 m of
// extra distance. The bound below is U6's own straight flight, from the scenario alone.
TEST(RandomFleetRegression, Random8Seed109UavDueLaterIsNotHeldWhileStillFar) {
  std::optional<Scenario> s = GeneratedForMethod(8, 109, "qp", 1.0);
  ASSERT_TRUE(s);
  const auto u6 = std::find_if(s->uavs.begin(), s->uavs.end(), [](const auto& uav) { return uav.id == "U6"; });
  const auto u7 = std::find_if(s->uavs.begin(), s->uavs.end(), [](const auto& uav) { return uav.id == "U7"; });
  ASSERT_NE(u6, s->uavs.end());
  ASSERT_NE(u7, s->uavs.end());
  ASSERT_LT((u6->target - u7->target).norm(), 4.74);  // within U7's hold distance: the order applies
  const double own_bound = std::ceil((u6->target - u6->start).norm() / u6->v_max / s->tau - 1e-9) * s->tau;
  const ecaso::MissionResult result = ecaso::RunMission(*s);
  ASSERT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  const auto& outcome = result.uavs[static_cast<std::size_t>(u6 - s->uavs.begin())];
  ASSERT_TRUE(outcome.arrived);
  ASSERT_TRUE(outcome.arrival_time);
  EXPECT_LE(*outcome.arrival_time, own_bound + s->tau) << "U6's own bound " << own_bound << " s";
  EXPECT_LT(outcome.extra_distance, 3.0);
}

// The issue's lower bound on mission time, s: the longest straight flight at v_max, in whole steps.
double TimeBound(const Scenario& s) {
  double longest = 0.0;
  for (const auto& uav : s.uavs) longest = std::max(longest, (uav.target - uav.start).norm() / uav.v_max);
  return std::ceil(longest / s.tau - 1e-9) * s.tau;
}

// A symmetric swap (docs/method.md "Critical path"): every UAV of circle-16 is on the critical
// path, nobody can yield by slowing, and with 3 s rows the fleet met in the middle and slowed
// there (17 s, 1.21 of its 14 s bound). Looking further ahead it turns early, and small.
TEST(CircleFleetRegression, Circle16SwapLandsWithinTenPercentOfItsBound) {
  const Scenario s = Generated(ecaso::GeneratedLayout::kCircle, 16, 1, PlannerMethod::kQp);
  const double bound = TimeBound(s);
  const ecaso::MissionResult result = ecaso::RunMission(s);
  ASSERT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_LE(result.mission_time, 1.10 * bound) << "bound " << bound << " s";
}

// The swap plan (docs/method.md "Swap plan"): turning out of the crowd step by step landed
// circle-64 in 33 s on a 29 s bound (1.14) and circle-128 in 57 s on 49 (1.16). On a plan they
// land within 1.10, with 0 collisions in continuous time; noise seed 6 of circle-128 landed a
// step late before qp weighed slowing against turning on the plan.
TEST(SwapPlanRegression, CircleSwapsLandWithinTenPercentOfTheirBound) {
  for (const auto& [uavs, seed] : {std::pair<int, std::uint64_t>{64, 1}, {64, 2}, {128, 6}}) {
    const Scenario s = Generated(ecaso::GeneratedLayout::kCircle, uavs, seed, PlannerMethod::kQp);
    const double bound = TimeBound(s);
    const ecaso::MissionResult result = ecaso::RunMission(s);
    ASSERT_EQ(result.status, MissionStatus::kCompleted) << "circle-" << uavs << " seed " << seed;
    EXPECT_EQ(result.metrics.collisions, 0) << "circle-" << uavs << " seed " << seed;
    EXPECT_GT(result.metrics.min_separation, s.uavs[0].radius + s.uavs[1].radius) << "circle-" << uavs << " seed " << seed;
    EXPECT_LE(result.mission_time, std::floor(1.10 * bound / s.tau + 1e-9) * s.tau)
        << "circle-" << uavs << " seed " << seed << ", bound " << bound << " s";
  }
}

// A non-cooperative UAV takes no part in the plan, which is the cooperative fleet's: circle-64
// with one far outside it, listed first (so that every planned UAV's slot is one past its index
// in the plan), still gets its plan and lands within 1.10 of its bound, as without it.
TEST(SwapPlanRegression, AnIntruderDoesNotStopThePlan) {
  Scenario s = Generated(ecaso::GeneratedLayout::kCircle, 64, 1, PlannerMethod::kQp);
  const double bound = TimeBound(s);
  ecaso::UavSpec intruder;
  intruder.id = "X";
  intruder.start = Vec2(-400.0, -400.0);
  intruder.target = Vec2(-400.0, -600.0);
  intruder.cooperative = false;
  s.uavs.insert(s.uavs.begin(), intruder);
  s.area.reset();
  s.output.rules = true;
  s.output.trajectories = false;
  ASSERT_TRUE(ecaso::Validate(s).empty());
  const ecaso::MissionResult result = ecaso::RunMission(s);
  ASSERT_FALSE(result.step_rules.empty());
  EXPECT_GT(result.step_rules[0].fired[static_cast<std::size_t>(ecaso::ControllerRule::kSwapPlan)], 0);
  ASSERT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_EQ(*result.metrics.intruder_collisions, 0);
  EXPECT_LE(result.mission_time, std::floor(1.10 * bound / s.tau + 1e-9) * s.tau) << "bound " << bound << " s";
}

// Without the plan the same swap is late: the plan, not the noise seed, lands it on time.
TEST(SwapPlanRegression, WithoutThePlanCircle64IsLate) {
  Scenario s = Generated(ecaso::GeneratedLayout::kCircle, 64, 1, PlannerMethod::kQp);
  s.planner.swap_plan = false;
  const ecaso::MissionResult result = ecaso::RunMission(s);
  ASSERT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_GT(result.mission_time, 1.10 * TimeBound(s));
}

// A plan costs distance, so fleets that land on time without one fly exactly as they did: a
// random fleet (not a swap), the paper's eight (too few), and circle-64 at sigma 1 mm (one ring
// of lambda-spaced UAVs passes the middle for 1.4 % more length).
TEST(SwapPlanRegression, FleetsThatNeedNoPlanFlyAsWithout) {
  std::vector<Scenario> fleets = {Generated(ecaso::GeneratedLayout::kRandom, 64, 1, PlannerMethod::kQp),
                                  Generated(ecaso::GeneratedLayout::kCircle, 64, 1, PlannerMethod::kQp, 0.001),
                                  ecaso::test::ExampleScenario("paper-8uav.json")};
  fleets[2].planner.method = PlannerMethod::kQp;
  for (Scenario& s : fleets) {
    const ecaso::MissionResult with_plan = ecaso::RunMission(s);
    s.planner.swap_plan = false;
    const ecaso::MissionResult without = ecaso::RunMission(s);
    EXPECT_EQ(with_plan.steps, without.steps) << s.name;
    ASSERT_EQ(with_plan.trajectories.size(), without.trajectories.size()) << s.name;
    for (std::size_t k = 0; k < with_plan.trajectories.size(); ++k)
      EXPECT_EQ(with_plan.trajectories[k].true_pos, without.trajectories[k].true_pos) << s.name << " UAV " << k;
  }
}

// A fleet whose first fixes are far from its declared starts (a live session that sent none)
// gets no plan: its commands are those of a controller without one.
TEST(SwapPlanRegression, FixesFarFromTheDeclaredStartsGetNoPlan) {
  Scenario s = Generated(ecaso::GeneratedLayout::kCircle, 64, 1, PlannerMethod::kQp);
  std::vector<std::optional<Vec2>> fixes;
  for (auto& uav : s.uavs) {
    fixes.emplace_back(uav.start);
    uav.start = Vec2::Zero();
  }
  ecaso::ControllerSettings settings = ecaso::ControllerSettingsOf(s);
  ecaso::Controller planning(settings, s.uavs);
  settings.planner.swap_plan = false;
  ecaso::Controller plain(settings, s.uavs);
  for (int step = 0; step < 3; ++step) {
    const ecaso::StepReport a = planning.Step(fixes);
    const ecaso::StepReport b = plain.Step(fixes);
    ASSERT_EQ(a.commands.size(), b.commands.size());
    for (std::size_t k = 0; k < a.commands.size(); ++k) {
      EXPECT_EQ(a.commands[k].velocity, b.commands[k].velocity) << "step " << step << " UAV " << k;
      fixes[static_cast<std::size_t>(a.commands[k].slot)] = a.commands[k].estimate + a.commands[k].velocity * s.tau;
    }
  }
  // And the same fleet with its starts declared does get one, so the check above can fail.
  Scenario declared = Generated(ecaso::GeneratedLayout::kCircle, 64, 1, PlannerMethod::kQp);
  ecaso::Controller with_starts(ecaso::ControllerSettingsOf(declared), declared.uavs);
  settings = ecaso::ControllerSettingsOf(declared);
  settings.planner.swap_plan = false;
  ecaso::Controller without_plan(settings, declared.uavs);
  std::vector<std::optional<Vec2>> first;
  for (const auto& uav : declared.uavs) first.emplace_back(uav.start);
  const ecaso::StepReport a = with_starts.Step(first);
  const ecaso::StepReport b = without_plan.Step(first);
  bool any_differs = false;
  for (std::size_t k = 0; k < a.commands.size(); ++k) any_differs |= !(a.commands[k].velocity == b.commands[k].velocity);
  EXPECT_TRUE(any_differs);
}

// Tunnelling at sigma = 0.001 m: random-64 under linearized collides because the
// half-plane is held only at t + tau, so a pair can swap sides inside a step (seeds 1, 2 and 3:
// 1, 1 and 5 collisions here). `qp` flies them without one (since the merge
// with fleet-solver's branch, which brought `qp`).
TEST(RandomFleetRegression, Random64TinySigmaNoTunnellingUnderQp) {
  for (std::uint64_t seed : {1, 3}) {
    std::optional<Scenario> s = GeneratedForMethod(64, seed, "qp", 0.001);
    ASSERT_TRUE(s);
    const ecaso::MissionResult result = ecaso::RunMission(*s);
    EXPECT_EQ(result.status, MissionStatus::kCompleted) << "seed " << seed;
    EXPECT_EQ(result.metrics.collisions, 0) << "seed " << seed;
  }
}

}  // namespace
