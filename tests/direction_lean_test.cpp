// The direction-lean correction, checked by Monte Carlo against the geometry it corrects:
// a pair whose true offset is m, estimated as m_hat = m + e with e ~ N(0, s^2 I2), planned at a
// distance d along the estimated direction m_hat / |m_hat|. The true relative position after the
// step is then d m_hat / |m_hat| - e, and a collision is |that| < D_th.
#include "ecaso/chance.h"
#include "ecaso/direction_lean.h"
#include "ecaso/mission.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace {

constexpr double kDth = 1.0;

// Rate of true distance < D_th when the plan puts the pair at distance(|m_hat|) along m_hat.
double CollisionRateAlongEstimate(double true_distance, double sigma_rel, int samples,
                                  const std::function<double(double)>& distance, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sigma_rel);
  int collisions = 0;
  for (int i = 0; i < samples; ++i) {
    const Eigen::Vector2d error(normal(rng), normal(rng));
    const Eigen::Vector2d estimate = Eigen::Vector2d(true_distance, 0.0) + error;
    const double estimated = estimate.norm();
    const Eigen::Vector2d planned = distance(estimated) * estimate / estimated;
    if ((planned - error).norm() < kDth) ++collisions;
  }
  return static_cast<double>(collisions) / samples;
}

TEST(DirectionFreeDistance, HoldsEpsilonAgainstTheWorstDirectionRule) {
  // The worst rule points the plan straight along the error; the bound must still hold.
  const double sigma = 0.6, epsilon = 0.05;
  const double distance = ecaso::DirectionFreeDistance(epsilon, sigma, kDth);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, sigma);
  const int samples = 200000;
  int collisions = 0;
  for (int i = 0; i < samples; ++i) {
    const Eigen::Vector2d error(normal(rng), normal(rng));
    const Eigen::Vector2d planned = distance * error.normalized();
    if ((planned - error).norm() < kDth) ++collisions;
  }
  const double rate = static_cast<double>(collisions) / samples;
  // Against that rule the bound is tight: the true rate is epsilon less a tail of order 1e-8, so
  // the sample must fall within 3.3 standard errors (two-sided 99.9 %) of epsilon.
  const double allowed = 3.3 * std::sqrt(epsilon * (1 - epsilon) / samples);
  EXPECT_LE(rate, epsilon + allowed);
  EXPECT_GE(rate, epsilon - allowed);
}

TEST(LeanCorrectedDistance, BringsTheClosedFormRateBackToEpsilon) {
  const double sigma = 0.3, epsilon = 0.1, true_distance = 1.5;  // |m| / s = 5
  const double lambda = ecaso::ComputeSafetyDistance(epsilon, sigma, kDth).lambda;
  const int samples = 400000;
  const double uncorrected =
      CollisionRateAlongEstimate(true_distance, sigma, samples, [&](double) { return lambda; }, 5);
  const double corrected = CollisionRateAlongEstimate(
      true_distance, sigma, samples,
      [&](double estimated) { return ecaso::LeanCorrectedDistance(lambda, epsilon, sigma, kDth, estimated); }, 5);
  // lambda alone is sized for an error independent of the direction: here it overshoots.
  EXPECT_GT(uncorrected, 1.2 * epsilon);
  EXPECT_NEAR(corrected, epsilon, 0.05 * epsilon);
}

TEST(LeanCorrectedDistance, IsFiniteMonotoneAndBetweenRequiredAndTheCap) {
  const double sigma = 0.7, epsilon = 0.02, required = 2.3;
  const double cap = ecaso::DirectionFreeDistance(epsilon, sigma, kDth);
  double previous = std::numeric_limits<double>::infinity();
  for (double estimated : {0.0, 1e-9, 0.1, 0.5, 1.0, 2.0, 5.0, 50.0}) {
    const double d = ecaso::LeanCorrectedDistance(required, epsilon, sigma, kDth, estimated);
    ASSERT_TRUE(std::isfinite(d)) << estimated;
    EXPECT_GE(d, required);
    EXPECT_LE(d, cap + 1e-12);
    EXPECT_LE(d, previous);
    previous = d;
  }
  EXPECT_DOUBLE_EQ(ecaso::LeanCorrectedDistance(required, epsilon, sigma, kDth, 0.0), cap);
  EXPECT_NEAR(ecaso::LeanCorrectedDistance(required, epsilon, sigma, kDth, 50.0), required + sigma * sigma / 50.0,
              1e-12);
}

ecaso::Scenario PressedPair(ecaso::UncertaintySource source, ecaso::DirectionCorrection correction) {
  ecaso::Scenario s;
  s.epsilon = 0.1;
  s.max_steps = 12;
  s.seed = 17;
  s.planner.method = ecaso::PlannerMethod::kLinearized;
  s.planner.roundabout_deg = 0.0;
  s.planner.uncertainty = source;
  s.planner.direction_correction = correction;
  s.output.diagnostics = true;
  s.uavs = {{"A", {0.0, -0.6}, {60.0, 3.0}, 0.5, 0.5, 5.0, {}, ecaso::OnArrival::kLeave}, {"B", {0.0, 0.6}, {60.0, -3.0}, 0.5, 0.5, 5.0, {}, ecaso::OnArrival::kLeave}};
  return s;
}

TEST(Mission, DirectionCorrectionChangesNothingUnderGps) {
  const auto lean = ecaso::RunMission(PressedPair(ecaso::UncertaintySource::kGps, ecaso::DirectionCorrection::kLean));
  const auto none = ecaso::RunMission(PressedPair(ecaso::UncertaintySource::kGps, ecaso::DirectionCorrection::kNone));
  ASSERT_EQ(lean.diagnostics.size(), none.diagnostics.size());
  for (std::size_t i = 0; i < lean.diagnostics.size(); ++i)
    EXPECT_EQ(lean.diagnostics[i].required, none.diagnostics[i].required);
  EXPECT_EQ(lean.metrics.extra_distance, none.metrics.extra_distance);
}

TEST(Mission, UnderFilterTheLeanRaisesEachRequirementByItsFirstOrderSize) {
  const auto lean = ecaso::RunMission(PressedPair(ecaso::UncertaintySource::kFilter, ecaso::DirectionCorrection::kLean));
  ASSERT_FALSE(lean.diagnostics.empty());
  for (const auto& d : lean.diagnostics) {
    const double lambda = std::max(d.lambda, d.d_th);
    const double cap = std::max(lambda, kDth + d.sigma * std::sqrt(2.0 * std::log(1.0 / 0.1)));
    // required = lambda + s^2 / |m_hat| below the cap, so |m_hat| = s^2 / (required - lambda) > 0.
    EXPECT_GT(d.required, lambda) << d.t;
    EXPECT_LE(d.required, cap + 1e-12) << d.t;
  }
}

}  // namespace
