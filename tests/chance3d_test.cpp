// The 3D collision probabilities and safety distances against values computed without the code
// under test: the elementary closed form of the 3-dof noncentral chi-square (equal sigmas),
// Boost's non_central_chi_squared(3), the sphere integrated in the other order (horizontal radius
// outside, written here with std::cyl_bessel_i and std::erfc), and seeded Monte Carlo with a
// binomial tolerance. The 10^7-sample agreement table is bench/chance3d_monte_carlo.cpp's
// (docs/method.md, "3D chance constraint").
#include "chance/chance3d.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/non_central_chi_squared.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace {

using ecaso::CylinderMinima;
using ecaso::RelativeSigma3;

constexpr double kPi = std::numbers::pi;

double Phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }
double UpperPhi(double x) { return 0.5 * std::erfc(x / std::numbers::sqrt2); }

// P(|X| <= d), X ~ N(m e, s^2 I3): the radial density r / (m s sqrt(2 pi)) (e^{-(r-m)^2/2s^2} -
// e^{-(r+m)^2/2s^2}) integrated from 0 to d in closed form.
double SphereClosedForm(double m, double s, double d) {
  if (m == 0.0) {
    const double x = d / s;
    return 1.0 - 2.0 * UpperPhi(x) - std::sqrt(2.0 / kPi) * x * std::exp(-0.5 * x * x);
  }
  const double a = (d - m) / s, b = (d + m) / s;
  return Phi(a) - UpperPhi(b) - s / (m * std::sqrt(2.0 * kPi)) * (std::exp(-0.5 * a * a) - std::exp(-0.5 * b * b));
}

// The sphere in the other order: the horizontal radius rho has the Rice density, the vertical
// error must stay within +-sqrt(d^2 - rho^2). rho = d sin(phi) takes the square root's edge away;
// composite Simpson in phi.
double SphereOtherOrder(double d_h, double d_v, RelativeSigma3 s, double d) {
  const int n = 4000;
  const double h = (kPi / 2.0) / n;
  double total = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double phi = i * h;
    const double rho = d * std::sin(phi), w = d * std::cos(phi);
    const double rice = rho / (s.horizontal * s.horizontal) *
                        std::exp(-(rho * rho + d_h * d_h) / (2.0 * s.horizontal * s.horizontal)) *
                        std::cyl_bessel_i(0.0, rho * d_h / (s.horizontal * s.horizontal));
    const double vertical = Phi((w - d_v) / s.vertical) - Phi((-w - d_v) / s.vertical);
    const double weight = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    total += weight * rice * vertical * d * std::cos(phi);
  }
  return total * h / 3.0;
}

// P(horizontal distance <= H) by the Rice density, composite Simpson in rho.
double DiscByRice(double d_h, double s_h, double radius) {
  const int n = 4000;
  const double h = radius / n;
  double total = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double rho = i * h;
    const double f = rho / (s_h * s_h) * std::exp(-(rho * rho + d_h * d_h) / (2.0 * s_h * s_h)) *
                     std::cyl_bessel_i(0.0, rho * d_h / (s_h * s_h));
    total += ((i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0)) * f;
  }
  return total * h / 3.0;
}

double CylinderIndependent(double d_h, double d_v, RelativeSigma3 s, CylinderMinima c) {
  return DiscByRice(d_h, s.horizontal, c.horizontal) *
         (Phi((c.vertical - d_v) / s.vertical) - Phi((-c.vertical - d_v) / s.vertical));
}

enum class Volume { kSphere, kCylinder };

// Fraction of N(mu, diag(s_h^2, s_h^2, s_v^2)) samples inside the volume, mu = (d_h, 0, d_v).
double MonteCarlo(Volume volume, double d_h, double d_v, RelativeSigma3 s, double d, CylinderMinima c, int samples,
                  std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::int64_t inside = 0;
  for (int i = 0; i < samples; ++i) {
    const double x = d_h + s.horizontal * normal(rng), y = s.horizontal * normal(rng), z = d_v + s.vertical * normal(rng);
    if (volume == Volume::kSphere)
      inside += (x * x + y * y + z * z <= d * d) ? 1 : 0;
    else
      inside += (x * x + y * y <= c.horizontal * c.horizontal && std::abs(z) <= c.vertical) ? 1 : 0;
  }
  return static_cast<double>(inside) / samples;
}

// Four binomial standard errors of a rate of `samples` draws with probability p.
double Binomial4(double p, int samples) { return 4.0 * std::sqrt(p * (1.0 - p) / samples); }

constexpr int kSamples = 400'000;

TEST(SphereCollisionProbability, EqualSigmasGiveTheThreeDofNoncentralChiSquare) {
  for (double s : {0.3, 0.7, std::sqrt(2.0), 3.0}) {
    for (double m : {0.0, 0.5, 1.5, 3.0, 5.0}) {
      for (double elevation : {0.0, 0.5, 1.0, kPi / 2.0}) {
        const double p = ecaso::SphereCollisionProbability(m * std::cos(elevation), m * std::sin(elevation), {s, s}, 1.0);
        const double closed = SphereClosedForm(m, s, 1.0);
        const double boost_ncx2 =
            m == 0.0 ? boost::math::cdf(boost::math::chi_squared(3.0), 1.0 / (s * s))
                     : boost::math::cdf(boost::math::non_central_chi_squared(3.0, m * m / (s * s)), 1.0 / (s * s));
        EXPECT_NEAR(p, closed, 1e-9 * closed + 1e-15) << "s " << s << " m " << m << " elevation " << elevation;
        EXPECT_NEAR(p, boost_ncx2, 1e-9 * boost_ncx2 + 1e-15) << "s " << s << " m " << m;
      }
    }
  }
}

TEST(SphereCollisionProbability, AnisotropicMatchesTheOtherOrderOfIntegration) {
  for (double ratio : {0.5, 1.5, 2.0}) {
    const RelativeSigma3 s{0.8, 0.8 * ratio};
    for (double d_h : {0.0, 0.4, 1.2, 2.5}) {
      for (double d_v : {0.0, 0.7, 2.0}) {
        const double expected = SphereOtherOrder(d_h, d_v, s, 1.0);
        EXPECT_NEAR(ecaso::SphereCollisionProbability(d_h, d_v, s, 1.0), expected, 1e-7 * expected)
            << "ratio " << ratio << " d_h " << d_h << " d_v " << d_v;
        // Only |d_h| and |d_v| matter: the error is symmetric about each axis.
        EXPECT_DOUBLE_EQ(ecaso::SphereCollisionProbability(-d_h, -d_v, s, 1.0),
                         ecaso::SphereCollisionProbability(d_h, d_v, s, 1.0));
      }
    }
  }
}

TEST(SphereCollisionProbability, MatchesMonteCarloOverSigmaRatiosAndOffsets) {
  const double s_h = std::sqrt(2.0);  // sigma 1 m per UAV
  std::uint64_t seed = 301;
  for (double ratio : {1.0, 1.5, 2.0}) {
    const RelativeSigma3 s{s_h, s_h * ratio};
    for (const auto& [d_h, d_v] : {std::pair{0.0, 0.0}, std::pair{1.5, 0.5}, std::pair{0.5, 2.5}, std::pair{3.0, 1.0}}) {
      const double p = ecaso::SphereCollisionProbability(d_h, d_v, s, 1.0);
      const double mc = MonteCarlo(Volume::kSphere, d_h, d_v, s, 1.0, {}, kSamples, seed++);
      EXPECT_NEAR(mc, p, Binomial4(p, kSamples)) << "ratio " << ratio << " d_h " << d_h << " d_v " << d_v;
    }
  }
}

TEST(SphereSafetyDistance, EqualSigmasGiveTheThreeDofRootInEveryDirection) {
  const double s = 0.5, d = 1.0;
  for (double eps : {0.1, 0.01, 0.001}) {
    const double expected = s * std::sqrt(boost::math::non_central_chi_squared::find_non_centrality(3.0, d * d / (s * s), eps));
    for (double elevation : {0.0, 0.3, kPi / 4.0, 1.2, kPi / 2.0, -kPi / 3.0}) {
      const ecaso::SafetyDistance3 sd = ecaso::SphereSafetyDistance(eps, {s, s}, d, elevation);
      ASSERT_TRUE(sd.has_root);
      EXPECT_NEAR(sd.distance, expected, 1e-7 * expected) << "eps " << eps << " elevation " << elevation;
      EXPECT_NEAR(SphereClosedForm(sd.distance, s, d), eps, 1e-7 * eps);
    }
  }
}

TEST(SphereSafetyDistance, RiskAtTheRootIsEpsilonByMonteCarlo) {
  const double s_h = 0.5, d = 1.0;
  std::uint64_t seed = 401;
  for (double ratio : {1.0, 1.5, 2.0}) {
    const RelativeSigma3 s{s_h, s_h * ratio};
    for (double eps : {0.1, 0.01}) {
      for (double elevation : {0.0, kPi / 4.0, kPi / 2.0}) {
        const ecaso::SafetyDistance3 sd = ecaso::SphereSafetyDistance(eps, s, d, elevation);
        ASSERT_TRUE(sd.has_root);
        const double d_h = sd.distance * std::cos(elevation), d_v = sd.distance * std::sin(elevation);
        EXPECT_NEAR(SphereOtherOrder(d_h, d_v, s, d), eps, 1e-6 * eps);
        const double mc = MonteCarlo(Volume::kSphere, d_h, d_v, s, d, {}, kSamples, seed++);
        EXPECT_NEAR(mc, eps, Binomial4(eps, kSamples)) << "ratio " << ratio << " eps " << eps << " elevation " << elevation;
      }
    }
  }
}

TEST(SphereSafetyDistance, NoRootWhereEpsilonIsAtLeastTheRiskWithTheMeansTogether) {
  // The paper's setting, sigma 1 m per UAV and D_th = 1 m: in 3D the means together carry 8.1 %.
  const double s = std::sqrt(2.0), d = 1.0;
  const double p_at_zero = SphereClosedForm(0.0, s, d);
  const ecaso::SafetyDistance3 none = ecaso::SphereSafetyDistance(0.1, {s, s}, d, 0.4);
  EXPECT_FALSE(none.has_root);
  EXPECT_EQ(none.distance, 0.0);
  EXPECT_NEAR(none.p_at_zero, p_at_zero, 1e-10);
  EXPECT_FALSE(ecaso::SphereSafetyDistance(p_at_zero, {s, s}, d, 0.0).has_root);
  const ecaso::SphereSafetyTable table(0.1, {s, 1.5 * s}, d);
  EXPECT_FALSE(table.has_root());
  EXPECT_EQ(table.At(1.0), 0.0);
  EXPECT_FALSE(table.worst().safety.has_root);
  const ecaso::SafetyDistance3 just_below = ecaso::SphereSafetyDistance(p_at_zero * 0.999, {s, s}, d, 0.0);
  EXPECT_TRUE(just_below.has_root);
  EXPECT_GT(just_below.distance, 0.0);
  EXPECT_LT(just_below.distance, 0.2);
}

TEST(SphereSafetyDistance, TheDirectionFreeDistanceHoldsEpsilonInEveryDirection) {
  const double d = 1.0;
  for (double ratio : {0.5, 1.5, 2.0}) {
    const RelativeSigma3 s{0.5, 0.5 * ratio};
    const ecaso::SphereWorstDirection worst = ecaso::SphereSafetyDistanceAllDirections(0.01, s, d);
    ASSERT_TRUE(worst.safety.has_root);
    // The larger sigma's axis needs the most.
    EXPECT_NEAR(worst.elevation, ratio > 1.0 ? kPi / 2.0 : 0.0, 1e-6) << "ratio " << ratio;
    for (int i = 0; i <= 24; ++i) {
      const double elevation = kPi / 2.0 * i / 24;
      const double risk =
          SphereOtherOrder(worst.safety.distance * std::cos(elevation), worst.safety.distance * std::sin(elevation), s, d);
      EXPECT_LE(risk, 0.01 * (1.0 + 1e-6)) << "ratio " << ratio << " elevation " << elevation;
    }
  }
}

// The ball over every error scale up to sigma, checked by a brute-force scan over the scale k
// and the elevation of the risk, integrated in the other order: at R no (k, direction) exceeds
// epsilon, and 1 % inside R some does. At the paper's 3D sigmas the ball at sigma itself has no
// root above eps 0.0556; at eps 0.01 the scale sigma is the worst.
TEST(SphereSafetyDistanceAllScales, IsTheLargestBallOverEveryScaleByABruteForceScan) {
  const RelativeSigma3 s{std::hypot(1.0, 1.0), std::hypot(1.5, 1.5)};
  const double d = 1.0;
  for (const double epsilon : {0.1, 0.01}) {
    const ecaso::SphereScaleCover cover = ecaso::SphereSafetyDistanceAllScales(epsilon, s, d);
    double worst_at_r = 0.0, worst_inside = 0.0;
    for (int i = 1; i <= 32; ++i) {
      const double k = i / 32.0;
      const RelativeSigma3 scaled{k * s.horizontal, k * s.vertical};
      for (int j = 0; j <= 6; ++j) {
        const double e = kPi / 2.0 * j / 6;
        worst_at_r = std::max(worst_at_r, SphereOtherOrder(cover.distance * std::cos(e), cover.distance * std::sin(e), scaled, d));
        const double inside = 0.99 * cover.distance;
        worst_inside = std::max(worst_inside, SphereOtherOrder(inside * std::cos(e), inside * std::sin(e), scaled, d));
      }
    }
    EXPECT_LE(worst_at_r, epsilon * (1.0 + 1e-6)) << "eps " << epsilon;
    EXPECT_GT(worst_inside, epsilon) << "eps " << epsilon;
    EXPECT_GT(cover.distance, d) << "eps " << epsilon;
    std::printf("eps %g: R %.4f m at k %.4f\n", epsilon, cover.distance, cover.scale);
  }
  EXPECT_FALSE(ecaso::SphereSafetyDistanceAllDirections(0.1, s, d).safety.has_root);
  EXPECT_LT(ecaso::SphereSafetyDistanceAllScales(0.1, s, d).scale, 1.0);
  EXPECT_EQ(ecaso::SphereSafetyDistanceAllScales(0.01, s, d).scale, 1.0);
}

TEST(SphereSafetyTable, InterpolatesTheDirectRootsAndIsCached) {
  for (double ratio : {0.5, 1.5, 2.0, 4.0}) {
    const RelativeSigma3 s{std::sqrt(2.0), std::sqrt(2.0) * ratio};
    const ecaso::SphereSafetyTable table(0.01, s, 1.0);
    ASSERT_TRUE(table.has_root());
    for (double elevation : {0.05, 0.37, 0.81, 1.13, 1.52, -0.6, 2.9}) {
      const double direct = ecaso::SphereSafetyDistance(0.01, s, 1.0, elevation).distance;
      EXPECT_NEAR(table.At(elevation), direct, 1e-7 * direct) << "ratio " << ratio << " elevation " << elevation;
    }
  }
  ecaso::SphereSafetyCache cache;
  const ecaso::SphereSafetyTable& first = cache.Get(0.01, {0.5, 0.75}, 1.0);
  EXPECT_EQ(&cache.Get(0.01, {0.5, 0.75}, 1.0), &first);
  EXPECT_NE(&cache.Get(0.01, {0.75, 0.5}, 1.0), &first);
  EXPECT_EQ(first.At(0.7), ecaso::SphereSafetyTable(0.01, {0.5, 0.75}, 1.0).At(0.7));
}

TEST(SphereSafetyTable, TheTangentPlaneAtTheBoundaryHoldsEpsilon) {
  // The unsafe body is convex, so its tangent plane keeps every point beyond it at risk <= eps;
  // the plane perpendicular to the offset does not where the body is not a sphere.
  const RelativeSigma3 s{0.5, 1.0};
  const double eps = 0.01;
  const ecaso::SphereSafetyTable table(eps, s, 1.0);
  bool radial_plane_unsafe = false;
  for (double elevation : {0.0, 0.3, 0.8, 1.2, kPi / 2.0, -0.8}) {
    const double r = table.At(elevation);
    const double b_h = r * std::cos(elevation), b_v = r * std::sin(elevation);
    EXPECT_NEAR(SphereOtherOrder(b_h, b_v, s, 1.0), eps, 1e-6 * eps);
    const auto [n_h, n_v] = table.Normal(elevation);
    EXPECT_NEAR(std::hypot(n_h, n_v), 1.0, 1e-12);
    for (double a : {-1.5, -0.7, -0.2, 0.2, 0.7, 1.5}) {
      // Along the plane within the vertical section, and across it (the lateral horizontal axis).
      const double p_h = b_h - a * n_v, p_v = b_v + a * n_h;
      EXPECT_LE(SphereOtherOrder(std::abs(p_h), p_v, s, 1.0), eps * (1.0 + 1e-6)) << "elevation " << elevation << " a " << a;
      EXPECT_LE(SphereOtherOrder(std::hypot(b_h, a), b_v, s, 1.0), eps * (1.0 + 1e-6)) << "elevation " << elevation;
      const double q_h = b_h - a * std::sin(elevation), q_v = b_v + a * std::cos(elevation);
      radial_plane_unsafe = radial_plane_unsafe || SphereOtherOrder(std::abs(q_h), q_v, s, 1.0) > 1.05 * eps;
    }
  }
  EXPECT_TRUE(radial_plane_unsafe);
}

TEST(SphereLeanProofDistance, TheErrorLengthTailIsTheChiThreeTailWhereSigmasAreEqual) {
  const double s = 0.8;
  for (double r : {0.2, 1.0, 2.5, 4.0}) {
    const double x = r / s;
    const double chi3_tail = 2.0 * UpperPhi(x) + std::sqrt(2.0 / kPi) * x * std::exp(-0.5 * x * x);
    EXPECT_NEAR(ecaso::ErrorLengthTail(r, {s, s}), chi3_tail, 1e-10 * chi3_tail) << "r " << r;
  }
  for (double eps : {0.1, 0.01}) {
    const double expected = 1.0 + s * std::sqrt(boost::math::quantile(boost::math::chi_squared(3.0), 1.0 - eps));
    EXPECT_NEAR(ecaso::SphereLeanProofDistance(eps, {s, s}, 1.0), expected, 1e-7 * expected);
  }
}

TEST(SphereLeanProofDistance, TheErrorExceedsItsRadiusWithProbabilityEpsilonByMonteCarlo) {
  std::uint64_t seed = 501;
  for (double ratio : {1.5, 2.0}) {
    const RelativeSigma3 s{0.5, 0.5 * ratio};
    for (double eps : {0.1, 0.01}) {
      const double radius = ecaso::SphereLeanProofDistance(eps, s, 1.0) - 1.0;
      // P(|e| > radius) is the sphere's complement with the means together.
      const double outside = 1.0 - MonteCarlo(Volume::kSphere, 0.0, 0.0, s, radius, {}, kSamples, seed++);
      EXPECT_NEAR(outside, eps, Binomial4(eps, kSamples)) << "ratio " << ratio << " eps " << eps;
      EXPECT_GE(radius + 1.0, ecaso::SphereSafetyDistanceAllDirections(eps, s, 1.0).safety.distance);
    }
  }
}

TEST(CylinderCollisionProbability, IsTheProductOfTheHorizontalAndVerticalRisks) {
  const CylinderMinima c{1.0, 0.6};
  std::uint64_t seed = 601;
  for (double ratio : {1.0, 1.5, 2.0}) {
    const RelativeSigma3 s{0.7, 0.7 * ratio};
    for (const auto& [d_h, d_v] : {std::pair{0.0, 0.0}, std::pair{1.2, 0.3}, std::pair{0.4, 1.5}, std::pair{2.5, 0.8}}) {
      const double p = ecaso::CylinderCollisionProbability(d_h, d_v, s, c);
      const double independent = CylinderIndependent(d_h, d_v, s, c);
      EXPECT_NEAR(p, independent, 1e-8 * independent) << "ratio " << ratio << " d_h " << d_h << " d_v " << d_v;
      const double mc = MonteCarlo(Volume::kCylinder, d_h, d_v, s, 0.0, c, kSamples, seed++);
      EXPECT_NEAR(mc, p, Binomial4(p, kSamples)) << "ratio " << ratio << " d_h " << d_h << " d_v " << d_v;
    }
  }
}

TEST(CylinderSafetyDistance, HorizontalDistanceAtAVerticalGapHasRiskEpsilon) {
  const CylinderMinima c{1.0, 0.6};
  const RelativeSigma3 s{0.5, 0.75};
  std::uint64_t seed = 701;
  for (double eps : {0.1, 0.01}) {
    for (double d_v : {0.0, 0.5, 1.0}) {
      const ecaso::SafetyDistance3 sd = ecaso::CylinderHorizontalDistance(eps, s, c, d_v);
      ASSERT_TRUE(sd.has_root) << "eps " << eps << " d_v " << d_v;
      EXPECT_NEAR(CylinderIndependent(sd.distance, d_v, s, c), eps, 1e-6 * eps) << "eps " << eps << " d_v " << d_v;
      const double mc = MonteCarlo(Volume::kCylinder, sd.distance, d_v, s, 0.0, c, kSamples, seed++);
      EXPECT_NEAR(mc, eps, Binomial4(eps, kSamples)) << "eps " << eps << " d_v " << d_v;
    }
  }
  // A vertical gap that alone holds epsilon needs no horizontal distance.
  const double far = 0.6 + 0.75 * 3.0;  // P(|z| < V) <= 0.00135
  const ecaso::SafetyDistance3 none = ecaso::CylinderHorizontalDistance(0.01, s, c, far);
  EXPECT_FALSE(none.has_root);
  EXPECT_EQ(none.distance, 0.0);
  EXPECT_NEAR(none.p_at_zero, CylinderIndependent(0.0, far, s, c), 1e-8);
  EXPECT_LT(none.p_at_zero, 0.01);
}

TEST(CylinderSafetyDistance, VerticalGapAtAHorizontalDistanceHasRiskEpsilon) {
  const CylinderMinima c{1.0, 0.6};
  const RelativeSigma3 s{0.5, 0.75};
  std::uint64_t seed = 801;
  for (double eps : {0.1, 0.01}) {
    for (double d_h : {0.0, 0.8, 1.3}) {
      const ecaso::SafetyDistance3 sd = ecaso::CylinderVerticalGap(eps, s, c, d_h);
      ASSERT_TRUE(sd.has_root) << "eps " << eps << " d_h " << d_h;
      EXPECT_NEAR(CylinderIndependent(d_h, sd.distance, s, c), eps, 1e-6 * eps) << "eps " << eps << " d_h " << d_h;
      const double mc = MonteCarlo(Volume::kCylinder, d_h, sd.distance, s, 0.0, c, kSamples, seed++);
      EXPECT_NEAR(mc, eps, Binomial4(eps, kSamples)) << "eps " << eps << " d_h " << d_h;
    }
  }
  const ecaso::SafetyDistance3 none = ecaso::CylinderVerticalGap(0.01, s, c, 3.0);
  EXPECT_FALSE(none.has_root);
  EXPECT_EQ(none.distance, 0.0);
  EXPECT_LT(none.p_at_zero, 0.01);
}

void ExpectInvalid(const std::function<void()>& call, const std::string& field) {
  try {
    call();
    ADD_FAILURE() << "no error for " << field;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(field), std::string::npos) << error.what();
  }
}

TEST(Chance3dInput, BadInputIsAnErrorNamingTheParameter) {
  const RelativeSigma3 s{0.5, 0.75};
  ExpectInvalid([&] { ecaso::SphereCollisionProbability(1.0, 0.0, {0.5, 0.0}, 1.0); }, "sigma.vertical");
  ExpectInvalid([&] { ecaso::SphereCollisionProbability(1.0, 0.0, {-1.0, 0.5}, 1.0); }, "sigma.horizontal");
  ExpectInvalid([&] { ecaso::SphereCollisionProbability(std::nan(""), 0.0, s, 1.0); }, "d_h");
  ExpectInvalid([&] { ecaso::SphereCollisionProbability(1.0, INFINITY, s, 1.0); }, "d_v");
  ExpectInvalid([&] { ecaso::SphereSafetyDistance(1.0, s, 1.0, 0.0); }, "epsilon");
  ExpectInvalid([&] { ecaso::SphereSafetyDistance(0.01, s, 0.0, 0.0); }, "d_th");
  ExpectInvalid([&] { ecaso::SphereSafetyDistance(0.01, s, 1.0, std::nan("")); }, "elevation");
  ExpectInvalid([&] { ecaso::CylinderVerticalGap(0.01, s, {1.0, 0.0}, 0.0); }, "minima.vertical");
  ExpectInvalid([&] { ecaso::CylinderHorizontalDistance(0.0, s, {1.0, 1.0}, 0.0); }, "epsilon");
  ExpectInvalid([&] { ecaso::ErrorLengthTail(-1.0, s); }, "r must");
  ExpectInvalid([&] { ecaso::SphereSafetyDistanceAllScales(0.0, s, 1.0); }, "epsilon");
}

}  // namespace
