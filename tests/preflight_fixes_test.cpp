// Pre-flight fixes: a UAV's first estimate is the mean of n fixes taken at rest on its pad.
// Expected values are closed forms (recursive least squares, sigma^2 / n) and chi-square bands
// on seeded Monte Carlo, never read back from the code.
#include "ecaso/kalman.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"
#include "json_codec.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;

TEST(PreflightFixes, StartingFromTheMeanOfNFixesIsNFixesAtRest) {
  const double tau = 1.0, sigma = 1.3, sigma_v = 2.1;
  const int n = 9;
  std::mt19937_64 rng(77);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector2d truth(4.0, -7.0);
  const double truth_z = 30.0;
  ecaso::KalmanFilter sequential(tau, sigma, 0.0);
  ecaso::VerticalKalmanFilter sequential_z(tau, sigma_v, 0.0);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double sum_z = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d fix = truth + sigma * Eigen::Vector2d(normal(rng), normal(rng));
    const double fix_z = truth_z + sigma_v * normal(rng);
    sum += fix, sum_z += fix_z;
    if (i == 0) {
      sequential.Initialize(fix), sequential_z.Initialize(fix_z);
    } else {
      sequential.Predict(Eigen::Vector2d::Zero()), sequential.Update(fix);
      sequential_z.Predict(0.0), sequential_z.Update(fix_z);
    }
  }
  ecaso::KalmanFilter pad(tau, sigma, 0.0);
  ecaso::VerticalKalmanFilter pad_z(tau, sigma_v, 0.0);
  pad.Initialize(Eigen::Vector2d(sum / n), n);
  pad_z.Initialize(sum_z / n, n);
  EXPECT_NEAR((pad.Position() - sequential.Position()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(pad.covariance()(0, 0), sigma * sigma / n, 1e-12);
  EXPECT_NEAR(pad.covariance()(1, 1), sigma * sigma / n, 1e-12);
  EXPECT_NEAR(pad.covariance()(0, 0), sequential.covariance()(0, 0), 1e-12);
  EXPECT_NEAR(pad_z.Position(), sequential_z.Position(), 1e-12);
  EXPECT_NEAR(pad_z.PositionVariance(), sigma_v * sigma_v / n, 1e-12);
}

// Eight UAVs 100 m apart, far from any conflict.
Scenario Spread(int preflight_fixes, bool three_d) {
  Scenario s;
  s.max_steps = 2;
  s.planner.method = ecaso::PlannerMethod::kNone;
  s.filter.preflight_fixes = preflight_fixes;
  if (three_d) {
    s.dimensions = 3;
    s.altitude = ecaso::AltitudeBand{0.0, 100.0};
  }
  for (int i = 0; i < 8; ++i) {
    UavSpec u;
    u.id = "U" + std::to_string(i);
    u.start = Vec2(100.0 * i, 0.0);
    u.target = Vec2(100.0 * i, 500.0);
    u.start_z = u.target_z = 50.0;
    s.uavs.push_back(u);
  }
  return s;
}

TEST(PreflightFixes, TheMissionsEstimatesHaveVarianceSigmaSquaredOverTheFixesSoFar) {
  const int n = 16, seeds = 200;
  double square = 0.0, square_z = 0.0, square_next = 0.0;
  int samples = 0, samples_z = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scenario s = Spread(n, true);
    s.seed = static_cast<std::uint64_t>(seed);
    const ecaso::MissionResult r = ecaso::RunMission(s);
    for (const ecaso::Trajectory& t : r.trajectories) {
      const Vec2 error = t.estimate[0] - t.true_pos[0];
      square += error.squaredNorm(), samples += 2;
      const double error_z = t.estimate_z[0] - t.true_z[0];
      square_z += error_z * error_z, ++samples_z;
      // The next fix adds one equal-weight sample to the pad's n (the commands are known).
      square_next += (t.estimate[1] - t.true_pos[1]).squaredNorm();
    }
  }
  // sum of squares / (sigma^2 / n) is chi-square with one degree per sample: a band at 1 - 1e-4.
  const double sigma = 1.0, sigma_v = 1.5;
  const boost::math::chi_squared chi2(samples), chi2_z(samples_z);
  EXPECT_GT(square / (sigma * sigma / n), boost::math::quantile(chi2, 5e-5));
  EXPECT_LT(square / (sigma * sigma / n), boost::math::quantile(chi2, 1.0 - 5e-5));
  EXPECT_GT(square_next / (sigma * sigma / (n + 1)), boost::math::quantile(chi2, 5e-5));
  EXPECT_LT(square_next / (sigma * sigma / (n + 1)), boost::math::quantile(chi2, 1.0 - 5e-5));
  EXPECT_GT(square_z / (sigma_v * sigma_v / n), boost::math::quantile(chi2_z, 5e-5));
  EXPECT_LT(square_z / (sigma_v * sigma_v / n), boost::math::quantile(chi2_z, 1.0 - 5e-5));
}

TEST(PreflightFixes, EveryLaterFixIsTheOneASingleFixFlightDraws) {
  Scenario one = Spread(1, false), many = Spread(25, false);
  one.max_steps = many.max_steps = 6;
  one.seed = many.seed = 5;
  const ecaso::MissionResult a = ecaso::RunMission(one), b = ecaso::RunMission(many);
  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  bool first_differs = false;
  for (std::size_t k = 0; k < a.trajectories.size(); ++k) {
    const ecaso::Trajectory &ta = a.trajectories[k], &tb = b.trajectories[k];
    ASSERT_EQ(ta.gps.size(), tb.gps.size());
    first_differs = first_differs || (ta.gps[0] - tb.gps[0]).norm() > 1e-6;
    for (std::size_t i = 1; i < ta.gps.size(); ++i)
      EXPECT_NEAR(((ta.gps[i] - ta.true_pos[i]) - (tb.gps[i] - tb.true_pos[i])).norm(), 0.0, 1e-9) << k << " " << i;
  }
  EXPECT_TRUE(first_differs);  // the pad mean is not the single fix
}

bool HasErrorAt(const std::vector<ecaso::FieldError>& errors, const std::string& path) {
  for (const ecaso::FieldError& e : errors)
    if (e.path == path) return true;
  return false;
}

TEST(PreflightFixes, OutOfRangeOrNonIntegerCountsNameTheField) {
  for (const char* value : {"0", "3601", "2.5", "\"ten\"", "-3", "1e300"}) {
    const std::string text = std::string(R"({"filter": {"preflight_fixes": )") + value +
                             R"(}, "uavs": [{"id": "a", "start": [0, 0], "target": [50, 0]}]})";
    const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(text);
    EXPECT_FALSE(parse.scenario.has_value()) << value;
    EXPECT_TRUE(HasErrorAt(parse.errors, "filter.preflight_fixes")) << value;
  }
  const ecaso::json::ScenarioParse ok = ecaso::json::ParseScenarioText(
      R"({"filter": {"preflight_fixes": 3600}, "uavs": [{"id": "a", "start": [0, 0], "target": [50, 0]}]})");
  ASSERT_TRUE(ok.scenario.has_value());
  EXPECT_EQ(ok.scenario->filter.preflight_fixes, 3600);
}

}  // namespace
