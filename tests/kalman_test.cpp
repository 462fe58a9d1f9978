// The filter against closed forms (q = 0 is recursive least squares) and a NEES consistency check.
#include "ecaso/kalman.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

namespace {

TEST(KalmanFilter, WithoutProcessNoiseTheEstimateIsTheMeanOfMotionCompensatedFixes) {
  const double tau = 0.5, sigma = 2.0;
  ecaso::KalmanFilter filter(tau, sigma, 0.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, sigma);
  Eigen::Vector2d truth(1.0, -2.0);
  const Eigen::Vector2d velocity(1.5, 0.25);
  Eigen::Vector2d compensated_sum = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> fixes;
  const int n = 25;
  for (int i = 0; i < n; ++i) {
    if (i > 0) truth += velocity * tau;
    const Eigen::Vector2d fix = truth + Eigen::Vector2d(noise(rng), noise(rng));
    fixes.push_back(fix);
    if (i == 0) filter.Initialize(fix);
    else {
      filter.Predict(velocity);
      filter.Update(fix);
    }
  }
  // Each fix, moved forward by the known motion to the last time, is an equal-weight sample.
  for (int i = 0; i < n; ++i) compensated_sum += fixes[i] + velocity * tau * (n - 1 - i);
  const Eigen::Vector2d expected = compensated_sum / n;
  EXPECT_NEAR(filter.Position().x(), expected.x(), 1e-9);
  EXPECT_NEAR(filter.Position().y(), expected.y(), 1e-9);
  EXPECT_NEAR(filter.covariance()(0, 0), sigma * sigma / n, 1e-12);
  EXPECT_NEAR(filter.covariance()(1, 1), sigma * sigma / n, 1e-12);
  EXPECT_NEAR(filter.PredictedPositionVariance(), sigma * sigma / n, 1e-12);
}

TEST(KalmanFilter, ProcessNoiseInflatesThePredictedVarianceByQ) {
  const double tau = 1.0, sigma = 1.0, q = 0.3;
  ecaso::KalmanFilter filter(tau, sigma, q);
  filter.Initialize(Eigen::Vector2d::Zero());
  // Q = q G G^T has position entry q tau^4 / 4.
  EXPECT_NEAR(filter.PredictedPositionVariance(), sigma * sigma + q * tau * tau * tau * tau / 4.0, 1e-12);
}

TEST(KalmanFilter, NormalisedEstimationErrorSquaredIsConsistentOver200Runs) {
  const int runs = 200, steps = 30;
  const double tau = 1.0, sigma = 1.5;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> noise(0.0, 1.0);
  double nees_sum = 0.0;
  for (int run = 0; run < runs; ++run) {
    ecaso::KalmanFilter filter(tau, sigma, 0.0);
    Eigen::Vector2d truth(0.0, 0.0);
    for (int i = 0; i < steps; ++i) {
      const Eigen::Vector2d command(std::cos(0.1 * i) * 3.0, std::sin(0.2 * i) * 2.0);
      const Eigen::Vector2d fix = truth + sigma * Eigen::Vector2d(noise(rng), noise(rng));
      if (i == 0) filter.Initialize(fix);
      else filter.Update(fix);
      if (i + 1 < steps) {
        filter.Predict(command);
        truth += command * tau;
      }
    }
    const Eigen::Vector2d error = filter.Position() - truth;
    nees_sum += error.dot(filter.covariance().topLeftCorner<2, 2>().inverse() * error);
  }
  // The sum of 200 independent 2-dof NEES values is chi-square with 400 dof.
  const boost::math::chi_squared law(2.0 * runs);
  EXPECT_GT(nees_sum, boost::math::quantile(law, 0.025));
  EXPECT_LT(nees_sum, boost::math::quantile(law, 0.975));
}

}  // namespace
