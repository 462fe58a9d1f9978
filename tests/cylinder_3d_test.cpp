// The cylinder separation volume (docs/method.md, "Cylinder separation"): its risk against a joint
// quadrature and a 10^6-sample Monte Carlo of the 3D error; the bounds R_h, R_v the planner keeps
// against the risk over every error scale; the field's validation and JSON; and, under qp, the
// calibration: over the binding pair-steps the share whose true motion entered the cylinder (an
// exact continuous-time check written here) stays at or under epsilon.
#include "chance/chance3d.h"
#include "controller/risk_ledger.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"
#include "json_codec.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::CylinderMinima;
using ecaso::RelativeSigma3;
using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;
using Vec3 = Eigen::Vector3d;
using Quadrature = boost::math::quadrature::gauss_kronrod<double, 15>;

constexpr double kPi = std::numbers::pi;

// P(mu + e inside the cylinder) by integrating the joint 3D normal density over it in cylindrical
// coordinates (rho, theta, z), nested Gauss-Kronrod: no product, no Marcum Q.
double CylinderByQuadrature(double d_h, double d_v, RelativeSigma3 s, CylinderMinima c) {
  const double sh2 = s.horizontal * s.horizontal, sv2 = s.vertical * s.vertical;
  const double norm = 1.0 / (std::pow(2.0 * kPi, 1.5) * sh2 * s.vertical);
  auto in_z = [&](double z) {
    auto in_rho = [&](double rho) {
      auto density = [&](double theta) {
        const double x = rho * std::cos(theta) - d_h, y = rho * std::sin(theta), w = z - d_v;
        return norm * std::exp(-(x * x + y * y) / (2.0 * sh2) - w * w / (2.0 * sv2)) * rho;
      };
      return 2.0 * Quadrature::integrate(density, 0.0, kPi, 10, 1e-12);  // symmetric in theta
    };
    return Quadrature::integrate(in_rho, 0.0, c.horizontal, 10, 1e-11);
  };
  return Quadrature::integrate(in_z, -c.vertical, c.vertical, 10, 1e-10);
}

// Fraction of samples of mu + e, e ~ N(0, diag(s_h^2, s_h^2, s_v^2)), inside the cylinder.
double CylinderByMonteCarlo(double d_h, double d_v, RelativeSigma3 s, CylinderMinima c, int samples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::int64_t inside = 0;
  for (int i = 0; i < samples; ++i) {
    const double x = d_h + s.horizontal * normal(rng), y = s.horizontal * normal(rng), z = d_v + s.vertical * normal(rng);
    inside += (x * x + y * y < c.horizontal * c.horizontal && std::abs(z) < c.vertical) ? 1 : 0;
  }
  return static_cast<double>(inside) / samples;
}

double Binomial4(double p, int samples) { return 4.0 * std::sqrt(p * (1.0 - p) / samples); }

TEST(CylinderRisk, MeetsAJointQuadratureOfTheDensityOverTheCylinder) {
  for (const CylinderMinima c : {CylinderMinima{1.0, 1.0}, CylinderMinima{5.0, 2.0}}) {
    for (const RelativeSigma3 s : {RelativeSigma3{1.414, 2.121}, RelativeSigma3{0.5, 1.0}}) {
      for (const auto& [d_h, d_v] : {std::pair{0.0, 0.0}, std::pair{1.5, 0.5}, std::pair{0.3, 2.5}, std::pair{4.0, 1.0}}) {
        const double p = ecaso::CylinderCollisionProbability(d_h, d_v, s, c);
        const double q = CylinderByQuadrature(d_h, d_v, s, c);
        EXPECT_NEAR(p, q, 1e-8 * q + 1e-14) << "H " << c.horizontal << " s_h " << s.horizontal << " d " << d_h << ", " << d_v;
      }
    }
  }
}

TEST(CylinderRisk, MeetsAMillionSampleMonteCarloOnAGrid) {
  constexpr int kSamples = 1'000'000;
  const CylinderMinima c{1.0, 1.0};
  const RelativeSigma3 s{1.414, 2.121};
  std::uint64_t seed = 32;
  for (const auto& [d_h, d_v] : {std::pair{0.0, 0.0}, std::pair{1.0, 1.0}, std::pair{2.5, 0.0}, std::pair{0.0, 4.0}}) {
    const double p = ecaso::CylinderCollisionProbability(d_h, d_v, s, c);
    const double mc = CylinderByMonteCarlo(d_h, d_v, s, c, kSamples, seed++);
    EXPECT_NEAR(mc, p, Binomial4(p, kSamples)) << "d " << d_h << ", " << d_v;
  }
}

// R_h and R_v bound the unsafe set at every error scale up to sigma: beyond either the risk is at
// most eps whatever the other coordinate; and each is reached (risk eps) at some scale, or is the
// minimum itself.
TEST(CylinderBounds, HoldEpsilonBeyondEitherBoundAtEveryErrorScale) {
  const CylinderMinima c{1.0, 1.0};
  const RelativeSigma3 s{1.414, 2.121};
  for (const double eps : {0.1, 0.01}) {
    const ecaso::CylinderBounds b = ecaso::CylinderSafetyBoundsAllScales(eps, s, c);
    EXPECT_GE(b.horizontal, c.horizontal);
    EXPECT_GE(b.vertical, c.vertical);
    double worst_h = 0.0, worst_v = 0.0;
    for (int i = 1; i <= 200; ++i) {
      const double k = i / 200.0;
      const RelativeSigma3 ks{k * s.horizontal, k * s.vertical};
      // The other coordinate at zero offset: its factor at its largest.
      worst_h = std::max(worst_h, ecaso::CylinderCollisionProbability(b.horizontal, 0.0, ks, {c.horizontal, 1e6}));
      worst_v = std::max(worst_v, ecaso::CylinderCollisionProbability(0.0, b.vertical, ks, {1e6, c.vertical}));
      for (const double other : {0.0, 0.5, 2.0}) {
        EXPECT_LE(ecaso::CylinderCollisionProbability(b.horizontal, other, ks, c), eps * (1.0 + 1e-6)) << "eps " << eps << " k " << k;
        EXPECT_LE(ecaso::CylinderCollisionProbability(other, b.vertical, ks, c), eps * (1.0 + 1e-6)) << "eps " << eps << " k " << k;
      }
    }
    // Tight: the worst scale on the grid comes within 1 % of eps.
    EXPECT_GE(worst_h, 0.99 * eps) << "eps " << eps;
    EXPECT_GE(worst_v, 0.99 * eps) << "eps " << eps;
  }
}

TEST(CylinderBounds, LeanProofBoundsAreTheErrorLengthTails) {
  const CylinderMinima c{1.0, 1.0};
  const RelativeSigma3 s{1.414, 2.121};
  for (const double eps : {0.1, 0.01}) {
    const ecaso::CylinderBounds b = ecaso::CylinderLeanProofBounds(eps, s, c);
    // P(|e_h| > r) = exp(-r^2 / (2 s_h^2)) (Rayleigh); P(|e_z| > r) = 2 Q(r / s_v).
    const double r_h = b.horizontal - c.horizontal, r_v = b.vertical - c.vertical;
    EXPECT_NEAR(std::exp(-r_h * r_h / (2.0 * s.horizontal * s.horizontal)), eps, 1e-12);
    EXPECT_NEAR(std::erfc(r_v / (s.vertical * std::sqrt(2.0))), eps, 1e-12);
    const ecaso::CylinderBounds cover = ecaso::CylinderSafetyBoundsAllScales(eps, s, c);
    EXPECT_GE(b.horizontal, cover.horizontal);
    EXPECT_GE(b.vertical, cover.vertical);
  }
}

// --- The field --------------------------------------------------------------------------------

nlohmann::json Mission3d() {
  return nlohmann::json::parse(R"({"altitude": {"min": 0, "max": 100}, "separation": {"horizontal": 5, "vertical": 3},
    "uavs": [{"id": "A", "start": [0, 0, 10], "target": [40, 0, 10]}, {"id": "B", "start": [40, 0, 10], "target": [0, 0, 10]}]})");
}

bool Names(const std::vector<ecaso::FieldError>& errors, const std::string& path) {
  return std::any_of(errors.begin(), errors.end(), [&](const ecaso::FieldError& e) { return e.path == path; });
}

TEST(CylinderField, IsReadWrittenBackAndValidatedNamingItsField) {
  const auto parsed = ecaso::json::ParseScenario(Mission3d());
  ASSERT_TRUE(parsed.errors.empty()) << parsed.errors.front().path << ": " << parsed.errors.front().message;
  ASSERT_TRUE(parsed.scenario->separation.has_value());
  EXPECT_EQ(*parsed.scenario->separation, (ecaso::SeparationMinima{5.0, 3.0}));
  const auto again = ecaso::json::ParseScenario(ecaso::json::ScenarioToJson(*parsed.scenario));
  ASSERT_TRUE(again.errors.empty());
  EXPECT_EQ(again.scenario->separation, parsed.scenario->separation);

  nlohmann::json bad = Mission3d();
  bad["separation"]["horizontal"] = 0.0;
  bad["separation"]["vertical"] = -1.0;
  const auto refused = ecaso::json::ParseScenario(bad);
  EXPECT_TRUE(Names(refused.errors, "separation.horizontal"));
  EXPECT_TRUE(Names(refused.errors, "separation.vertical"));

  nlohmann::json missing = Mission3d();
  missing["separation"].erase("vertical");
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(missing).errors, "separation.vertical"));

  const nlohmann::json planar = nlohmann::json::parse(R"({"separation": {"horizontal": 5, "vertical": 3},
    "uavs": [{"id": "A", "start": [0, 0], "target": [40, 0]}]})");
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(planar).errors, "separation"));
}

// --- Flying it --------------------------------------------------------------------------------

using ecaso::test::kRadius;
using ecaso::test::kSigma;
using ecaso::test::kSigmaVertical;
const CylinderMinima kMinima{1.0, 1.0};

UavSpec Uav(const std::string& id, Vec3 start, Vec3 target) { return ecaso::test::PressingUav3(id, start, target); }

// The 3D calibration's pressing pairs (ecaso::test::PressingPairs3d) under the cylinder.
Scenario Workload(double epsilon, std::uint64_t seed, int lanes) {
  Scenario s = ecaso::test::PressingPairs3d(epsilon, seed, lanes);
  s.name = "calibration-cylinder";
  s.separation = ecaso::SeparationMinima{kMinima.horizontal, kMinima.vertical};
  return s;
}

// Whether p + w t is strictly inside |h| < H and |z| < V at some t in [0, span]: each holds on
// an open interval of t (a quadratic in t below zero, a linear band), and the two must overlap.
bool EntersCylinder(const Vec3& p, const Vec3& w, double span, CylinderMinima c) {
  double lo = 0.0, hi = span;
  const double a = w.x() * w.x() + w.y() * w.y(), b = p.x() * w.x() + p.y() * w.y();
  const double q = p.x() * p.x() + p.y() * p.y() - c.horizontal * c.horizontal;
  if (a == 0.0) {
    if (!(q < 0.0)) return false;
  } else {
    const double disc = b * b - a * q;
    if (!(disc > 0.0)) return false;
    lo = std::max(lo, (-b - std::sqrt(disc)) / a);
    hi = std::min(hi, (-b + std::sqrt(disc)) / a);
  }
  if (w.z() == 0.0) {
    if (!(std::abs(p.z()) < c.vertical)) return false;
  } else {
    const double t1 = (c.vertical - p.z()) / w.z(), t2 = (-c.vertical - p.z()) / w.z();
    lo = std::max(lo, std::min(t1, t2));
    hi = std::min(hi, std::max(t1, t2));
  }
  return lo < hi;
}

// The chord's least scaled distance from the cylinder of radius R_h and half-height R_v: the
// least over t in [0, span] of max(|h(t)| / R_h, |z(t)| / R_v), convex in t, sampled densely.
// 1 where the chord touches the cylinder's surface, below 1 inside it.
double LeastScaled(const Vec3& p, const Vec3& w, double span, double r_h, double r_v, bool& vertical) {
  double least = INFINITY;
  constexpr int kSamples = 1000;
  for (int i = 0; i <= kSamples; ++i) {
    const Vec3 x = p + w * (span * i / kSamples);
    const double by_h = std::hypot(x.x(), x.y()) / r_h, by_v = std::abs(x.z()) / r_v;
    if (std::max(by_h, by_v) < least) least = std::max(by_h, by_v), vertical = by_v > by_h;
  }
  return least;
}

struct Tally {
  std::int64_t pair_steps = 0, binding = 0, conflicts = 0, all_conflicts = 0, vertical = 0;
};

std::pair<double, double> Wilson(std::int64_t hits, std::int64_t trials) {
  const double z = 1.959963984540054;
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(hits) / n;
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z / (1 + z * z / n) * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n));
  return {centre - half, centre + half};
}

Tally Fly(double epsilon, ecaso::PlannerMethod method, int seeds, int lanes) {
  const RelativeSigma3 sigma{std::hypot(kSigma, kSigma), std::hypot(kSigmaVertical, kSigmaVertical)};
  // The bounds only pick the binding pair-steps; what is asserted, the conflicts, is counted here.
  const ecaso::CylinderBounds bounds = ecaso::CylinderSafetyBoundsAllScales(epsilon, sigma, kMinima);
  Tally tally;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scenario s = Workload(epsilon, static_cast<std::uint64_t>(seed), lanes);
    s.planner.method = method;
    const auto errors = ecaso::Validate(s);
    EXPECT_TRUE(errors.empty()) << errors.front().path << ": " << errors.front().message;
    if (!errors.empty()) return tally;
    const ecaso::MissionResult r = ecaso::RunMission(s);
    const auto at = [](const std::vector<Vec2>& p, const std::vector<double>& z, std::size_t i) { return Vec3(p[i].x(), p[i].y(), z[i]); };
    for (std::size_t a = 0; a + 1 < r.trajectories.size(); a += 2) {
      const ecaso::Trajectory& ta = r.trajectories[a];
      const ecaso::Trajectory& tb = r.trajectories[a + 1];
      const std::size_t steps = std::min(ta.velocity.size(), tb.velocity.size());
      for (std::size_t i = 0; i < steps; ++i) {
        ++tally.pair_steps;
        const Vec3 w = at(ta.velocity, ta.velocity_z, i) - at(tb.velocity, tb.velocity_z, i);
        const Vec3 planned = at(ta.estimate, ta.estimate_z, i) - at(tb.estimate, tb.estimate_z, i);
        const Vec3 truth = at(ta.true_pos, ta.true_z, i) - at(tb.true_pos, tb.true_z, i);
        const bool conflict = EntersCylinder(truth, w, s.tau, kMinima);
        tally.all_conflicts += conflict;
        // Binding: the planned chord comes within 1 % of the cylinder of the bounds, outside it.
        bool vertical = false;
        const double kept = LeastScaled(planned, w, s.tau, bounds.horizontal, bounds.vertical, vertical);
        if (kept < 1.0 - 1e-3 || kept > 1.01) continue;
        ++tally.binding;
        tally.conflicts += conflict;
        tally.vertical += vertical;
      }
    }
  }
  return tally;
}

std::string Describe(const Tally& t) {
  return std::to_string(t.conflicts) + " conflicts in " + std::to_string(t.binding) + " binding pair-steps (" +
         std::to_string(t.vertical) + " at the top or bottom) of " + std::to_string(t.pair_steps) + "; " +
         std::to_string(t.all_conflicts) + " conflicts in all";
}

void ExpectAtMostEpsilon(double epsilon, int binding_per_seed, int seeds) {
  const Tally t = Fly(epsilon, ecaso::PlannerMethod::kQp, seeds, 8);
  const auto [low, high] = Wilson(t.conflicts, t.binding);
  std::printf("eps %g: %s; Wilson 95 %% [%.4f, %.4f]\n", epsilon, Describe(t).c_str(), low, high);
  ASSERT_GE(t.binding, binding_per_seed * seeds) << Describe(t);
  // Both faces bind: the top or bottom and the side.
  EXPECT_GE(t.vertical, t.binding / 10) << Describe(t);
  EXPECT_GE(t.binding - t.vertical, t.binding / 10) << Describe(t);
  EXPECT_LE(high, epsilon) << Describe(t);
}

TEST(CylinderCalibration, AtEpsilon001BindingPairStepsConflictAtMostEpsilonOfTheTime) { ExpectAtMostEpsilon(0.01, 100, 4); }
TEST(CylinderCalibration, AtEpsilon01BindingPairStepsConflictAtMostEpsilonOfTheTime) { ExpectAtMostEpsilon(0.1, 50, 4); }

// The ledger's bound of a chord's conflict covers the sampled rate: the relative error, constant
// over the step, shifts the whole chord; a conflict is the shifted chord entering the minima.
TEST(CylinderLedger, TheChordBoundCoversTheSampledConflictRate) {
  struct Case {
    Vec3 offset, w;
    double s_h, s_z;
  };
  const CylinderMinima c{1.0, 1.0};
  constexpr int kSamples = 200'000;
  std::uint64_t seed = 77;
  for (const Case& k : {Case{Vec3(3.0, 0.0, 0.2), Vec3(-1.0, 0.5, 0.0), 0.8, 1.2}, Case{Vec3(0.5, 0.2, 3.5), Vec3(-1.0, 0.0, -0.5), 0.8, 1.2},
                        Case{Vec3(2.5, 1.0, 2.5), Vec3(-0.5, -0.5, -0.5), 0.6, 0.9}, Case{Vec3(6.0, 0.0, 0.0), Vec3(-2.0, 0.0, 0.0), 1.0, 1.5}}) {
    Eigen::Matrix2d horizontal = Eigen::Matrix2d::Identity() * k.s_h * k.s_h;
    const double bound = ecaso::internal::ChordContactBoundCylinder(k.offset, k.w, 1.0, horizontal, k.s_z * k.s_z, c.horizontal, c.vertical);
    std::mt19937_64 rng(seed++);
    std::normal_distribution<double> normal(0.0, 1.0);
    int hits = 0;
    for (int i = 0; i < kSamples; ++i) {
      const Vec3 e(k.s_h * normal(rng), k.s_h * normal(rng), k.s_z * normal(rng));
      hits += EntersCylinder(k.offset + e, k.w, 1.0, c);
    }
    const double rate = static_cast<double>(hits) / kSamples;
    EXPECT_LE(rate, bound + Binomial4(bound, kSamples)) << "offset " << k.offset.transpose();
    EXPECT_GT(rate, 0.0) << "offset " << k.offset.transpose();  // each case can conflict
  }
}

// The count sees conflicts: the same workload flown straight enters the cylinder often.
TEST(CylinderCalibration, StraightFlightsOfTheWorkloadConflict) {
  const Tally t = Fly(0.01, ecaso::PlannerMethod::kNone, 1, 8);
  EXPECT_GE(t.all_conflicts, t.pair_steps / 20) << Describe(t);
}

// A flat cylinder (H 3 m, V 1 m): a head-on pair 1.5 m apart in altitude, beyond R_v, keeps the
// level gap and flies straight through: no conflict, by the mission's count and by the check here,
// and a least 3D distance well below H (a ball about the cylinder would keep more than H).
TEST(CylinderQp, AStackedHeadOnPairPassesByTheVerticalGapWithoutConflict) {
  const CylinderMinima flat{3.0, 1.0};
  int conflicts = 0;
  double closest = INFINITY;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Scenario s;
    s.dimensions = 3;
    s.altitude = ecaso::AltitudeBand{0.0, 100.0};
    s.separation = ecaso::SeparationMinima{flat.horizontal, flat.vertical};
    s.seed = seed;
    s.max_steps = 60;
    s.output.trajectories = true;
    for (UavSpec u : {Uav("A", Vec3(0, 0, 50), Vec3(60, 0, 50)), Uav("B", Vec3(60, 0.1, 51.5), Vec3(0, 0.1, 51.5))}) {
      u.sigma = 0.05;
      u.sigma_vertical = 0.075;
      s.uavs.push_back(u);
    }
    ASSERT_TRUE(ecaso::Validate(s).empty());
    const ecaso::MissionResult r = ecaso::RunMission(s);
    EXPECT_EQ(r.metrics.collisions, 0) << "seed " << seed;
    EXPECT_EQ(r.status, ecaso::MissionStatus::kCompleted) << "seed " << seed;
    const auto& ta = r.trajectories[0];
    const auto& tb = r.trajectories[1];
    for (std::size_t i = 0; i < std::min(ta.velocity.size(), tb.velocity.size()); ++i) {
      const Vec3 truth(ta.true_pos[i].x() - tb.true_pos[i].x(), ta.true_pos[i].y() - tb.true_pos[i].y(), ta.true_z[i] - tb.true_z[i]);
      const Vec3 w(ta.velocity[i].x() - tb.velocity[i].x(), ta.velocity[i].y() - tb.velocity[i].y(), ta.velocity_z[i] - tb.velocity_z[i]);
      conflicts += EntersCylinder(truth, w, s.tau, flat);
    }
    closest = std::min(closest, r.metrics.min_separation);
  }
  EXPECT_EQ(conflicts, 0);
  EXPECT_LT(closest, 2.0);
}

}  // namespace
