// The fix monitor (docs/method.md, "Fix monitor"): its false-alarm rate on fixes that follow the
// model, measured by Monte Carlo, and a UAV blown off its commands flagged within a few steps.
#include "controller/fix_monitor.h"
#include "ecaso/kalman.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <optional>
#include <random>

namespace ecaso {
namespace {

// A UAV that flies its commands exactly, as the world flies a cooperative UAV, with seeded GPS
// fixes: the rate of failed tests is the stated one. Overlapping windows make the tests of one run
// dependent, so the binomial deviation is taken kMonitorWindow times as large.
TEST(FixMonitor, FalseAlarmsOnCooperativeFixesStayWithinTheStatedRate) {
  std::mt19937_64 rng(9001);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> command(-5.0, 5.0);
  const double sigma = 1.0, tau = 1.0;
  long long tests = 0, alarms = 0;
  for (int run = 0; run < 20000; ++run) {
    KalmanFilter filter(tau, sigma, 0.0);
    Vec2 truth(0.0, 0.0);
    filter.Initialize(truth + sigma * Vec2(normal(rng), normal(rng)));
    std::vector<double> window;
    bool flagged = false;
    for (int step = 1; step <= 30; ++step) {
      const Vec2 v(command(rng), command(rng));
      truth += v * tau;
      filter.Predict(v);
      const Vec2 fix = truth + sigma * Vec2(normal(rng), normal(rng));
      const Eigen::Matrix2d s = filter.covariance().topLeftCorner<2, 2>() + sigma * sigma * Eigen::Matrix2d::Identity();
      flagged = internal::MonitorVerdict(window, internal::Nis(fix - filter.Position(), s), flagged);
      filter.Update(fix);
      if (window.size() < static_cast<std::size_t>(internal::kMonitorWindow)) continue;
      ++tests;
      alarms += flagged;
    }
  }
  const double alpha = internal::kMonitorFalseAlarm;
  const double rate = static_cast<double>(alarms) / static_cast<double>(tests);
  const double deviation = std::sqrt(internal::kMonitorWindow * alpha * (1.0 - alpha) / static_cast<double>(tests));
  EXPECT_LE(rate, alpha + 4.0 * deviation) << alarms << " of " << tests;
  // Not a vacuous threshold: the model's own rate, not far below it.
  EXPECT_GE(rate, alpha - 4.0 * deviation) << alarms << " of " << tests;
}

// The chi-square(10) quantile at 1 - 1e-3, from its closed form: for even degrees of freedom
// 2n, P(X > x) = exp(-x/2) sum_{k<n} (x/2)^k / k!.
TEST(FixMonitor, TheThresholdIsTheChiSquareQuantile) {
  const double x = internal::MonitorThreshold();
  double term = 1.0, tail = 0.0;
  for (int k = 0; k < internal::kMonitorWindow; ++k) {
    tail += term;
    term *= 0.5 * x / (k + 1);
  }
  EXPECT_NEAR(std::exp(-0.5 * x) * tail, internal::kMonitorFalseAlarm, 1e-12);
}

UavSpec Uav(const std::string& id, Vec2 start, Vec2 target) {
  UavSpec u;
  u.id = id;
  u.start = start;
  u.target = target;
  return u;
}

Scenario Crossing(std::uint64_t seed) {
  Scenario s;
  s.seed = seed;
  s.filter.fix_monitor = true;
  s.output.trajectories = false;
  s.max_steps = 80;  // a blown UAV may never hold its pad: the test needs its first steps only
  s.uavs = {Uav("U1", {0, 0}, {100, 100}), Uav("U2", {100, 100}, {0, 0}), Uav("U3", {100, 0}, {0, 100}),
            Uav("U4", {0, 100}, {100, 0}), Uav("U5", {0, 50}, {100, 50}), Uav("U6", {100, 50}, {0, 50}),
            Uav("U7", {50, 0}, {50, 100}), Uav("U8", {50, 100}, {50, 0})};
  return s;
}

// U5 is blown 2 m/s across its line: it is flagged within a few steps of the first full window
// (the fifth fix after its first) and stays flagged while it is blown, and the fleet keeps clear
// of it. The others, flying their commands, are flagged only by the monitor's false alarms.
TEST(FixMonitor, AUavBlownOffItsCommandsIsFlaggedWithinAFewSteps) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    Scenario s = Crossing(seed);
    s.uavs[4].wind = Vec2(0.0, 2.0);
    ASSERT_TRUE(Validate(s).empty());
    const MissionResult r = RunMission(s);
    const UavOutcome& blown = r.uavs[4];
    ASSERT_TRUE(blown.first_flagged.has_value()) << "seed " << seed;
    EXPECT_LE(*blown.first_flagged, 8.0) << "seed " << seed;
    const double flown = blown.arrival_time.value_or(r.mission_time);
    EXPECT_GE(blown.flagged_steps, 0.8 * (flown - *blown.first_flagged)) << "seed " << seed;
    EXPECT_EQ(r.metrics.collisions, 0) << "seed " << seed;
    int others = 0;
    for (std::size_t k = 0; k < r.uavs.size(); ++k)
      if (k != 4) others += r.uavs[k].flagged_steps;
    EXPECT_LE(others, 5) << "seed " << seed;
  }
}

// An undeclared intruder: X, declared cooperative, has lost its link and flies the intruder's line
// through the paper crossing (to its target at v_max, 121.7 m) whatever its commands. Its
// commands agree with that line until the fleet asks it to give way; from then on it is flagged
// within a few steps. The monitor off, it is never flagged, and the fleet relies on it yielding.
TEST(FixMonitor, AUavWhoseLinkIsLostFliesItsOwnLineAndIsFlagged) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    Scenario s = Crossing(seed);
    s.max_steps = 200;
    s.uavs.push_back(Uav("X", {-10, 60}, {110, 40}));
    s.uavs.back().lost_link = true;
    ASSERT_TRUE(Validate(s).empty());
    MissionControl control;
    control.keep_trajectories = true;
    const MissionResult r = RunMission(s, control);
    const UavOutcome& x = r.uavs.back();
    EXPECT_NEAR(x.path_length, std::hypot(120.0, 20.0), 1e-9) << "seed " << seed;
    const Trajectory& path = r.trajectories.back();
    std::optional<double> first_ignored;  // its first command 1 m/s or more off its line
    for (std::size_t t = 0; t + 1 < path.t.size() && !first_ignored; ++t)
      if ((path.velocity[t] - (path.true_pos[t + 1] - path.true_pos[t]) / s.tau).norm() >= 1.0) first_ignored = path.t[t];
    ASSERT_TRUE(first_ignored.has_value()) << "seed " << seed;
    ASSERT_TRUE(x.first_flagged.has_value()) << "seed " << seed;
    EXPECT_LE(*x.first_flagged - *first_ignored, 4.0 * s.tau) << "seed " << seed;
    EXPECT_EQ(r.metrics.collisions, 0) << "seed " << seed;
    s.filter.fix_monitor = false;
    EXPECT_FALSE(RunMission(s).uavs.back().first_flagged.has_value()) << "seed " << seed;
  }
}

// The fault is the simulated world's, for a UAV the controller believes cooperative.
TEST(FixMonitor, ALostLinkIsForACooperativeUavOfAMission) {
  Scenario s = Crossing(1);
  s.uavs[0].lost_link = true;
  s.uavs[0].cooperative = false;
  const std::vector<FieldError> errors = Validate(s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "uavs[0].lost_link");
}

}  // namespace
}  // namespace ecaso
