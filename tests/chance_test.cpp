// The safety distance and collision probability against values computed without Boost's
// noncentral chi-square: 2-D quadrature of the Gaussian over the collision disc, and Monte Carlo.
#include "ecaso/chance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

// P(|z| <= d) for z ~ N((m, 0), s^2 I2) by polar quadrature (Simpson in r and theta).
double DiscProbabilityByQuadrature(double m, double s, double d) {
  const int nr = 400, nt = 400;
  const double hr = d / nr, ht = M_PI / nt;  // symmetric in theta: integrate [0, pi] and double
  double total = 0.0;
  for (int i = 0; i <= nr; ++i) {
    const double r = i * hr;
    const double wr = (i == 0 || i == nr) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    double inner = 0.0;
    for (int j = 0; j <= nt; ++j) {
      const double theta = j * ht;
      const double wt = (j == 0 || j == nt) ? 1.0 : (j % 2 ? 4.0 : 2.0);
      const double dx = r * std::cos(theta) - m, dy = r * std::sin(theta);
      inner += wt * std::exp(-(dx * dx + dy * dy) / (2.0 * s * s));
    }
    total += wr * r * inner * ht / 3.0;
  }
  return 2.0 * total * hr / 3.0 / (2.0 * M_PI * s * s);
}

struct MonteCarlo {
  double rate;
  double standard_error;
};

MonteCarlo DiscProbabilityByMonteCarlo(double m, double s, double d, int samples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, s);
  int inside = 0;
  for (int i = 0; i < samples; ++i) {
    const double x = m + normal(rng), y = normal(rng);
    inside += (x * x + y * y <= d * d) ? 1 : 0;
  }
  const double p = static_cast<double>(inside) / samples;
  return {p, std::sqrt(p * (1.0 - p) / samples)};
}

struct Case {
  double mean, sigma, d_th;
};

TEST(CollisionProbability, MatchesQuadratureOfTheGaussianOverTheDisc) {
  for (const Case& c : {Case{3.0, 1.0, 2.0}, Case{5.0, 2.0, 3.0}, Case{3.7363, std::sqrt(2.0), 1.0}, Case{0.0, 1.0, 1.0},
                        Case{10.0, 3.0, 0.5}}) {
    const double expected = DiscProbabilityByQuadrature(c.mean, c.sigma, c.d_th);
    EXPECT_NEAR(ecaso::CollisionProbability(c.mean, c.sigma, c.d_th), expected, 1e-6 + 1e-4 * expected)
        << "mean " << c.mean << " sigma " << c.sigma << " d_th " << c.d_th;
  }
}

TEST(CollisionProbability, PaperQ2UnderestimatesTheMonteCarloRisk) {
  // Errata table rows: the paper's 4-dof law gives about a third to a tenth of the true risk.
  for (const Case& c : {Case{3.0, 1.0, 2.0}, Case{5.0, 2.0, 3.0}, Case{3.7363, std::sqrt(2.0), 1.0}}) {
    const MonteCarlo mc = DiscProbabilityByMonteCarlo(c.mean, c.sigma, c.d_th, 1'000'000, 7);
    const double correct = ecaso::CollisionProbability(c.mean, c.sigma, c.d_th);
    const double paper = ecaso::CollisionProbabilityPaperQ2(c.mean, c.sigma, c.d_th);
    EXPECT_NEAR(correct, mc.rate, 3.0 * mc.standard_error);
    EXPECT_LT(paper, mc.rate - 10.0 * mc.standard_error);
  }
}

TEST(SafetyDistance, RiskAtLambdaEqualsEpsilonByQuadratureAndMonteCarlo) {
  const double s = std::sqrt(2.0), d = 1.0;  // the paper's setting: sigma 1 m per UAV, r = 0.5 m
  for (double eps : {0.1, 0.01, 0.001}) {
    const ecaso::SafetyDistance sd = ecaso::ComputeSafetyDistance(eps, s, d);
    ASSERT_TRUE(sd.has_root);
    EXPECT_NEAR(DiscProbabilityByQuadrature(sd.lambda, s, d), eps, 1e-4 * eps);
    const MonteCarlo mc = DiscProbabilityByMonteCarlo(sd.lambda, s, d, 1'000'000, 11);
    EXPECT_NEAR(mc.rate, eps, 3.0 * std::sqrt(eps * (1 - eps) / 1e6));
  }
  // The errata's worked value for eps = 0.01.
  EXPECT_NEAR(ecaso::ComputeSafetyDistance(0.01, s, d).lambda, 3.7363, 1e-3);
}

TEST(SafetyDistance, NoRootWhereEpsilonExceedsTheRiskWithMeansTogether) {
  const double s = 1.0, d = 1.0;
  const double p_at_zero = 1.0 - std::exp(-d * d / (2.0 * s * s));  // Rayleigh CDF, closed form
  const ecaso::SafetyDistance at_edge = ecaso::ComputeSafetyDistance(p_at_zero, s, d);
  EXPECT_FALSE(at_edge.has_root);
  EXPECT_EQ(at_edge.lambda, 0.0);
  EXPECT_NEAR(at_edge.p_at_zero, p_at_zero, 1e-12);
  EXPECT_FALSE(ecaso::ComputeSafetyDistance(0.9, s, d).has_root);
  const ecaso::SafetyDistance just_below = ecaso::ComputeSafetyDistance(p_at_zero * 0.999, s, d);
  EXPECT_TRUE(just_below.has_root);
  EXPECT_GT(just_below.lambda, 0.0);
  EXPECT_LT(just_below.lambda, 0.2);
}

TEST(SafetyDistance, GrowsWithoutBoundLikeTheGaussianTail) {
  // lambda ~ s sqrt(2 ln(1/eps)) for small eps: no saturation, contrary to the paper's Sec. V-B.
  const double s = 1.0, d = 1.0;
  double previous = 0.0;
  for (double eps = 1e-2; eps >= 1e-12; eps /= 100.0) {
    const double lambda = ecaso::ComputeSafetyDistance(eps, s, d).lambda;
    EXPECT_GT(lambda, previous + 0.5);
    previous = lambda;
  }
  const double tail = s * std::sqrt(2.0 * std::log(1.0 / 1e-12));
  EXPECT_NEAR(ecaso::ComputeSafetyDistance(1e-12, s, d).lambda / tail, 1.0, 0.15);
}

TEST(SafetyDistanceCache, ReturnsTheSameValueAsADirectComputation) {
  ecaso::SafetyDistanceCache cache;
  const double direct = ecaso::ComputeSafetyDistance(0.05, 1.5, 1.2).lambda;
  EXPECT_EQ(cache.Get(0.05, 1.5, 1.2).lambda, direct);
  EXPECT_EQ(cache.Get(0.05, 1.5, 1.2).lambda, direct);
  EXPECT_NE(cache.Get(0.01, 1.5, 1.2).lambda, direct);
}

}  // namespace
