// Non-cooperative traffic (docs/method.md, "Non-cooperative traffic"): the row a cooperative UAV
// keeps against an intruder's predicted chord, its risk bound, the track, and the fleet in flight.
#include "controller/intruder_rule.h"
#include "ecaso/controller.h"
#include "ecaso/kalman.h"
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

namespace ecaso {
namespace {

// Every velocity the row admits keeps the relative chord, with the intruder at its predicted
// velocity, at least R from it at every instant of the horizon: sampled on a fine grid of t,
// with the requirement's closed form.
TEST(IntruderRow, EveryAdmittedVelocityKeepsTheWholeChordOutsideTheRequirement) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double tau = 1.0, horizon = 3.0, eps = 0.01;
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    internal::IntruderUav uav{Vec2(unit(rng), unit(rng)) * 20.0, Vec2(unit(rng), unit(rng)) * 3.0, 1.0, 0.5, 5.0};
    internal::IntruderPrediction intruder{Vec2::Zero(), Vec2(unit(rng), unit(rng)) * 4.0, 0.3, 0.5};
    const double required = 1.0 + std::sqrt(1.0 + 0.3) * std::sqrt(2.0 * std::log(2.0 / eps));
    if ((uav.position - intruder.position).norm() < required) continue;
    StepProblem problem;
    problem.tau = tau;
    problem.uavs.push_back({uav.position, uav.position, uav.v_max});
    bool pushed = false;
    if (!internal::AddIntruderRow(0, uav, intruder, eps, tau, horizon, problem, pushed)) continue;
    const ObstacleRow& row = problem.obstacle_rows.back();
    // The row's own bound was not capped: it is the exact chord row.
    if ((row.offset - row.normal.dot(uav.position)) / tau >= internal::kIntruderEscapeShare * uav.v_max - 1e-12) continue;
    for (int s = 0; s < 200; ++s) {
      const Vec2 v = Vec2(unit(rng), unit(rng)) * uav.v_max;
      if (v.norm() > uav.v_max || row.normal.dot(uav.position + v * tau) < row.offset) continue;
      for (int k = 0; k <= 300; ++k) {
        const double t = horizon * k / 300.0;
        const Vec2 d = uav.position + v * t - (intruder.position + intruder.velocity * t);
        ASSERT_GE(d.norm(), required - 1e-9) << "trial " << trial << " t " << t;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

// Monte Carlo of the step's risk at the requirement: a cooperative UAV's error constant over the
// step, an intruder's growing with its velocity error; the true chord reaches D_th only if |e(t)|
// exceeds R - D_th at some instant of the step. The rate stays within eps.
TEST(IntruderRow, TheRequirementBoundsTheRiskOverTheStepByEpsilon) {
  const double eps = 0.05, tau = 1.0, sigma_uav = 1.0, d_th = 1.0;
  Eigen::Matrix4d p;  // an intruder track's covariance: position and velocity errors correlated
  p << 0.5, 0.0, 0.3, 0.0, 0.0, 0.5, 0.0, 0.3, 0.3, 0.0, 0.6, 0.0, 0.0, 0.3, 0.0, 0.6;
  const Eigen::Matrix4d root = p.llt().matrixL();
  auto largest = [&](double t) {
    const Eigen::Matrix2d c = p.topLeftCorner<2, 2>() + t * (p.topRightCorner<2, 2>() + p.bottomLeftCorner<2, 2>()) +
                              t * t * p.bottomRightCorner<2, 2>();
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(c).eigenvalues().maxCoeff();
  };
  const double variance = std::max(largest(0.0), largest(tau));
  const double margin = internal::IntruderRequirement(eps, d_th, std::hypot(sigma_uav, std::sqrt(variance))) - d_th;
  std::mt19937_64 rng(777);
  std::normal_distribution<double> normal;
  const int draws = 200000;
  int over = 0;
  for (int n = 0; n < draws; ++n) {
    const Vec2 e_uav(sigma_uav * normal(rng), sigma_uav * normal(rng));
    const Eigen::Vector4d e = root * Eigen::Vector4d(normal(rng), normal(rng), normal(rng), normal(rng));
    bool touched = false;
    for (int k = 0; k <= 20 && !touched; ++k) {
      const double t = tau * k / 20.0;
      touched = (e_uav - (e.head<2>() + t * e.tail<2>())).norm() > margin;
    }
    over += touched;
  }
  const double rate = static_cast<double>(over) / draws;
  // eps plus four binomial standard deviations.
  EXPECT_LE(rate, eps + 4.0 * std::sqrt(eps * (1.0 - eps) / draws));
  EXPECT_GT(rate, 0.0);
}

// A track of exact fixes of a straight flight learns its velocity (the velocity is a state).
TEST(IntruderTrack, LearnsTheVelocityOfAStraightFlight) {
  KalmanFilter filter(1.0, 1.0, 1.0);
  const Vec2 velocity(4.0, -3.0);
  filter.InitializeTrack(Vec2::Zero(), Vec2::Zero(), 12.5);
  for (int k = 1; k <= 30; ++k) {
    filter.PredictTrack();
    filter.Update(velocity * k);
  }
  EXPECT_NEAR(filter.Velocity().x(), 4.0, 1e-2);
  EXPECT_NEAR(filter.Velocity().y(), -3.0, 1e-2);
  // A velocity report moves the velocity towards itself.
  filter.PredictTrack();
  filter.UpdateWithVelocity(velocity * 31, Vec2(0.0, 0.0), 0.1);
  EXPECT_LT(filter.Velocity().norm(), 4.0);
}

UavSpec Uav(const std::string& id, Vec2 start, Vec2 target, bool cooperative = true) {
  UavSpec u;
  u.id = id;
  u.start = start;
  u.target = target;
  u.cooperative = cooperative;
  return u;
}

// The paper's 8-UAV crossing with an intruder through the middle at t = 12 s, at v_max.
Scenario CrossingWithIntruder(std::uint64_t seed, bool rule) {
  Scenario s;
  s.seed = seed;
  s.uavs = {Uav("U1", {0, 0}, {100, 100}), Uav("U2", {100, 100}, {0, 0}), Uav("U3", {100, 0}, {0, 100}),
            Uav("U4", {0, 100}, {100, 0}), Uav("U5", {0, 50}, {100, 50}), Uav("U6", {100, 50}, {0, 50}),
            Uav("U7", {50, 0}, {50, 100}), Uav("U8", {50, 100}, {50, 0}), Uav("X", {-10, 60}, {110, 40}, false)};
  s.planner.rules.intruder = rule;
  s.output.trajectories = false;
  return s;
}

// random-32 with an intruder across the middle of its square at v_max.
Scenario Random32WithIntruder(std::uint64_t seed, bool rule) {
  GeneratorSettings g;
  g.uavs = 32;
  g.seed = seed;
  Scenario s = *GenerateScenario(g).scenario;
  const double side = RandomSquareSide(32);
  s.uavs.push_back(Uav("X", {-10, 0.5 * side}, {side + 10, 0.5 * side}, false));
  s.area.reset();
  s.planner.rules.intruder = rule;
  s.output.trajectories = false;
  return s;
}

// The intruder flies straight at v_max whatever the fleet does. A fleet blind to it (the rule
// off) is hit; with the rule every body keeps clear of it in continuous time, and the fleet lands.
TEST(IntruderMission, TheFleetKeepsClearOfAnIntruderThatWouldHitItWithoutTheRule) {
  int hit_without = 0;
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const Scenario without = Random32WithIntruder(seed, false);
    ASSERT_TRUE(Validate(without).empty());
    const MissionResult blind = RunMission(without);
    ASSERT_TRUE(blind.metrics.intruder_collisions.has_value());
    hit_without += *blind.metrics.intruder_collisions > 0;
    const MissionResult r = RunMission(Random32WithIntruder(seed, true));
    EXPECT_EQ(*r.metrics.intruder_collisions, 0) << "seed " << seed;
    EXPECT_GT(*r.metrics.min_intruder_separation, 1.0) << "seed " << seed;
    EXPECT_EQ(r.metrics.collisions, 0) << "seed " << seed;
    EXPECT_EQ(r.status, MissionStatus::kCompleted) << "seed " << seed;
  }
  EXPECT_GE(hit_without, 1);
}

// On the paper's crossing the intruder flies its straight line to its target, 121.7 m, whatever
// the fleet does, and leaves; its arrival is not the fleet's, and no body comes near it.
TEST(IntruderMission, TheIntruderFliesItsOwnLineThroughThePaperCrossing) {
  const Scenario s = CrossingWithIntruder(1, true);
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult r = RunMission(s);
  EXPECT_EQ(*r.metrics.intruder_collisions, 0);
  EXPECT_GT(*r.metrics.min_intruder_separation, 1.0);
  EXPECT_EQ(r.status, MissionStatus::kCompleted);
  const UavOutcome& x = r.uavs.back();
  EXPECT_FALSE(x.cooperative);
  EXPECT_TRUE(x.arrived);
  EXPECT_NEAR(x.path_length, std::hypot(120.0, 20.0), 1e-9);
  // 121.7 m at 5 m/s: 25 steps, the last a short one.
  EXPECT_DOUBLE_EQ(*x.arrival_time, 25.0);
}

// lost_track: an intruder whose fixes stop is predicted by its constant-velocity model, its
// covariance growing, until its position sigma passes 10 times its fixes' sigma; from then it is
// lost: said so, no longer avoided, and its next fix starts it again as a first fix. The step of
// the loss is that of a one-axis Kalman recursion with the track's F, Q and R (it is isotropic).
TEST(IntruderTrack, ATrackWhoseFixesStopIsLostAtItsBoundAndStartsAgainAtItsNextFix) {
  Scenario s;
  s.uavs = {Uav("A", {0, 0}, {100, 0}), Uav("X", {8, 0}, {8, 50}, false)};
  Controller controller(ControllerSettingsOf(s), s.uavs);
  const double sigma = s.uavs[1].sigma, tau = s.tau, v_max = s.uavs[1].v_max;
  Eigen::Matrix2d p{{sigma * sigma, 0.0}, {0.0, 0.5 * v_max * v_max}};
  const Eigen::Matrix2d f{{1.0, tau}, {0.0, 1.0}};
  const Eigen::Vector2d g(0.5 * tau * tau, tau);
  const Eigen::Matrix2d q = s.filter.intruder_process_noise * g * g.transpose();
  constexpr int kWithFixes = 4;
  const std::size_t lost_rule = static_cast<std::size_t>(ControllerRule::kLostTrack);
  bool lost = false;
  int lost_at = -1;
  for (int step = 0; step < 40 && lost_at < 0; ++step) {
    const bool fixed = step < kWithFixes;
    std::vector<std::optional<Vec2>> fixes = {Vec2(0.0, 0.0), fixed ? std::optional<Vec2>(Vec2(8.0, 0.0)) : std::nullopt};
    const StepReport& report = controller.Step(fixes);
    if (step > 0) p = f * p * f.transpose() + q;
    if (fixed && step > 0) {
      const Eigen::Vector2d gain = p.col(0) / (p(0, 0) + sigma * sigma);
      p -= gain * p.row(0);
    }
    if (!fixed && p(0, 0) > 100.0 * sigma * sigma) lost = true;
    ASSERT_EQ(report.intruders.size(), 1u);
    const IntruderTrack& track = report.intruders[0];
    EXPECT_NEAR(track.covariance(0, 0), p(0, 0), 1e-9 * p(0, 0)) << "step " << step;
    EXPECT_EQ(track.lost, lost) << "step " << step;
    EXPECT_EQ(report.rules_fired[lost_rule], lost ? 1 : 0) << "step " << step;
    if (lost) {
      EXPECT_EQ(track.rows, 0);
      lost_at = step;
    } else if (step + 1 >= kWithFixes) {
      EXPECT_GT(track.rows, 0) << "step " << step;  // avoided while it is a track
    }
  }
  ASSERT_GT(lost_at, kWithFixes);
  // Lost, it is kept as it was, unavoided, and the rule does not fire again.
  const StepReport& still = controller.Step({Vec2(0.0, 0.0), std::nullopt});
  EXPECT_TRUE(still.intruders[0].lost);
  EXPECT_EQ(still.intruders[0].rows, 0);
  EXPECT_EQ(still.rules_fired[lost_rule], 0);
  const StepReport& again = controller.Step({Vec2(0.0, 0.0), Vec2(8.0, 0.0)});
  EXPECT_FALSE(again.intruders[0].lost);
  EXPECT_DOUBLE_EQ(again.intruders[0].covariance(0, 0), sigma * sigma);
  EXPECT_GT(again.intruders[0].rows, 0);
}

// A non-cooperative UAV needs no target: the world flies its waypoints and it leaves at the last
// one. Without a target or waypoints the world has no path to fly it on, and says so by field.
TEST(IntruderMission, AnIntruderWithoutTargetFliesItsWaypointsAndLeavesAtTheLast) {
  Scenario s;
  s.uavs = {Uav("A", {0, 0}, {60, 0}), Uav("X", {20, 30}, {0, 0}, false)};
  s.uavs[1].has_target = false;
  s.output.trajectories = false;
  EXPECT_EQ(Validate(s).at(0).path, "uavs[1].target");
  s.uavs[1].waypoints = {{Vec2(20, 10), 1.0}, {Vec2(50, 10), 1.0}};
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult r = RunMission(s);
  const UavOutcome& x = r.uavs[1];
  EXPECT_TRUE(x.arrived);
  EXPECT_NEAR(x.path_length, 20.0 + 30.0, 1e-9);
  EXPECT_DOUBLE_EQ(*x.arrival_time, 10.0);  // 50 m at 5 m/s
  EXPECT_EQ(x.waypoints_passed, 2);
  EXPECT_EQ(*r.metrics.intruder_collisions, 0);
  // A cooperative UAV flies to its target: it must have one.
  s.uavs[0].has_target = false;
  EXPECT_EQ(Validate(s).at(0).path, "uavs[0].target");
}

// Head-on on one line: the intruder row is a keep-out row, which every method keeps as it is,
// with no planner of its own. Blind, the UAV flies into it; with the rule every method passes it.
class EveryMethod : public ::testing::TestWithParam<PlannerMethod> {};

TEST_P(EveryMethod, KeepsClearOfAHeadOnIntruder) {
  Scenario s;
  s.uavs = {Uav("A", {0, 0}, {60, 0}), Uav("X", {60, 0}, {-20, 0}, false)};
  s.planner.method = GetParam();
  s.output.trajectories = false;
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult r = RunMission(s);
  EXPECT_EQ(*r.metrics.intruder_collisions, 0);
  EXPECT_GT(*r.metrics.min_intruder_separation, 1.0);
  EXPECT_EQ(r.status, MissionStatus::kCompleted);
  s.planner.rules.intruder = false;
  EXPECT_EQ(*RunMission(s).metrics.intruder_collisions, 1);
}

INSTANTIATE_TEST_SUITE_P(IntruderMission, EveryMethod,
                         ::testing::Values(PlannerMethod::kQp, PlannerMethod::kLinearized, PlannerMethod::kNlp,
                                           PlannerMethod::kMiqp));

}  // namespace
}  // namespace ecaso
