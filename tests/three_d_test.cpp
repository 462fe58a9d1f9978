// Three dimensions, the backbone: the altitude filter, a 3D mission under method none, its
// horizontal noise against its 2D twin, collisions as spheres, the risk ledger in space, and the
// 3D fields' errors.
// Expected values are closed forms, brute force or Monte Carlo, never read back from the code.
#include "test_support.h"
#include "controller/risk_ledger.h"
#include "ecaso/enum_names.h"
#include "ecaso/kalman.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"
#include "json_codec.h"
#include "shell.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;

// --- the altitude filter ---

TEST(VerticalKalmanFilter, VarianceAfterNFixesIsSigmaSquaredOverN) {
  const double sigma_v = 1.7, tau = 0.5;
  ecaso::VerticalKalmanFilter filter(tau, sigma_v, 0.0);
  filter.Initialize(10.0);
  EXPECT_NEAR(filter.PositionVariance(), sigma_v * sigma_v, 1e-12);
  for (int n = 2; n <= 50; ++n) {
    filter.Predict(n % 2 == 0 ? 1.5 : -0.5);  // a known command moves the mean, not the variance
    filter.Update(10.0);
    EXPECT_NEAR(filter.PositionVariance(), sigma_v * sigma_v / n, 1e-12) << n;
  }
}

TEST(VerticalKalmanFilter, NeesOf200SeededRunsIsInsideTheChiSquareBand) {
  const double sigma_v = 1.5, tau = 1.0;
  const int runs = 200, fixes = 12;
  std::mt19937_64 rng(20260101);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> command(-2.0, 2.0);
  double nees = 0.0;
  for (int run = 0; run < runs; ++run) {
    double truth = 50.0 + 10.0 * normal(rng);
    ecaso::VerticalKalmanFilter filter(tau, sigma_v, 0.0);
    filter.Initialize(truth + sigma_v * normal(rng));
    for (int n = 1; n < fixes; ++n) {
      const double vz = command(rng);
      truth += vz * tau;
      filter.Predict(vz);
      filter.Update(truth + sigma_v * normal(rng));
    }
    const double error = filter.Position() - truth;
    nees += error * error / filter.PositionVariance();
  }
  // One degree of freedom per run: the sum is chi^2(200); a two-sided band at 1 - 1e-3.
  const boost::math::chi_squared chi2(runs);
  EXPECT_GT(nees, boost::math::quantile(chi2, 0.0005));
  EXPECT_LT(nees, boost::math::quantile(chi2, 0.9995));
}

// --- 3D missions under method none ---

using ecaso::test::Uav3;

Scenario Scenario3(std::vector<UavSpec> uavs) {
  Scenario s;
  s.dimensions = 3;
  s.altitude = ecaso::AltitudeBand{0.0, 200.0};
  s.planner.method = ecaso::PlannerMethod::kNone;
  s.uavs = std::move(uavs);
  return s;
}

TEST(Mission3d, NoneLandsAtTheClosedFormStep) {
  struct Case {
    double dh, dz, v_max, v_max_vertical;
  };
  // Horizontal-bound, vertical-bound, a descent, pure climbs (the long one outlasts stall_steps:
  // climbing is progress), part steps at the end.
  const std::vector<Case> cases = {{30.0, 10.0, 5.0, 2.0}, {10.0, 25.3, 5.0, 2.0}, {12.7, -40.0, 3.0, 4.0},
                                   {0.0, 17.3, 5.0, 2.0},  {0.0, 100.0, 5.0, 2.0}, {21.0, 3.0, 2.0, 1.0}};
  const double tau = 0.5;
  for (const Case& c : cases) {
    UavSpec u = Uav3("a", Vec2(3.0, -4.0), 60.0, Vec2(3.0, -4.0) + c.dh * Vec2(0.6, 0.8), 60.0 + c.dz);
    u.sigma = 1e-9;
    u.sigma_vertical = 1e-9;
    u.v_max = c.v_max;
    u.v_max_vertical = c.v_max_vertical;
    Scenario s = Scenario3({u});
    s.tau = tau;
    s.arrival_tolerance = 1e-6;
    ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
    const ecaso::MissionResult r = ecaso::RunMission(s);
    const int expected = static_cast<int>(std::ceil(std::max(c.dh / c.v_max, std::abs(c.dz) / c.v_max_vertical) / tau - 1e-9));
    EXPECT_EQ(r.status, ecaso::MissionStatus::kCompleted) << c.dh << " " << c.dz;
    EXPECT_EQ(r.steps, expected) << c.dh << " " << c.dz;
    EXPECT_EQ(ecaso::TimeBoundSteps(s.uavs, tau), expected);
    ASSERT_TRUE(r.uavs[0].arrival_time.has_value());
    EXPECT_NEAR(*r.uavs[0].arrival_time, expected * tau, 1e-12);
    // A straight line in space: its length is the 3D distance, and it ends on the target.
    EXPECT_NEAR(r.uavs[0].path_length, std::hypot(c.dh, c.dz), 1e-6);
    EXPECT_NEAR(r.uavs[0].straight_distance, std::hypot(c.dh, c.dz), 1e-12);
    EXPECT_LT(r.uavs[0].final_error, 1e-6);
    // Every climb rate within its limit.
    for (double vz : r.trajectories[0].velocity_z) EXPECT_LE(std::abs(vz), c.v_max_vertical);
  }
}

TEST(Mission3d, HorizontalFixesEqualThe2dTwinsBitForBit) {
  Scenario twin;
  twin.planner.method = ecaso::PlannerMethod::kNone;
  twin.seed = 77;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> place(-50.0, 50.0);
  for (int k = 0; k < 6; ++k) {
    UavSpec u;
    u.id = "u" + std::to_string(k);
    u.start = Vec2(place(rng), place(rng));
    u.target = Vec2(place(rng), place(rng));
    u.sigma = 0.5 + 0.25 * k;
    twin.uavs.push_back(u);
  }
  Scenario three = twin;
  three.dimensions = 3;
  three.altitude = ecaso::AltitudeBand{10.0, 120.0};
  // Level flights at different altitudes, known to 1e-9 m: the same horizontal motion and the
  // same active steps, so the horizontal stream must draw the same numbers in the same order.
  for (std::size_t k = 0; k < three.uavs.size(); ++k) {
    three.uavs[k].start_z = three.uavs[k].target_z = 20.0 + 15.0 * static_cast<double>(k);
    three.uavs[k].sigma_vertical = 1e-9;
  }
  ASSERT_TRUE(ecaso::Validate(three).empty());
  const ecaso::MissionResult flat = ecaso::RunMission(twin);
  const ecaso::MissionResult spatial = ecaso::RunMission(three);
  ASSERT_EQ(flat.steps, spatial.steps);
  ASSERT_EQ(flat.trajectories.size(), spatial.trajectories.size());
  for (std::size_t k = 0; k < flat.trajectories.size(); ++k) {
    const ecaso::Trajectory &a = flat.trajectories[k], &b = spatial.trajectories[k];
    ASSERT_EQ(a.gps.size(), b.gps.size());
    for (std::size_t i = 0; i < a.gps.size(); ++i) {
      EXPECT_EQ(a.gps[i].x(), b.gps[i].x());
      EXPECT_EQ(a.gps[i].y(), b.gps[i].y());
      EXPECT_EQ(a.estimate[i], b.estimate[i]);
    }
    EXPECT_EQ(a.true_pos, b.true_pos);
    EXPECT_TRUE(a.gps_z.empty());
    ASSERT_EQ(b.gps_z.size(), b.gps.size());
    ASSERT_EQ(b.true_z.size(), b.true_pos.size());
  }
  // With the default vertical sigma the altitude draws still leave the horizontal stream alone:
  // the first step's fixes (same truth) are the 2D twin's.
  Scenario noisy = three;
  for (UavSpec& u : noisy.uavs) u.sigma_vertical.reset();
  const ecaso::MissionResult loud = ecaso::RunMission(noisy);
  for (std::size_t k = 0; k < flat.trajectories.size(); ++k) {
    EXPECT_EQ(loud.trajectories[k].gps.front(), flat.trajectories[k].gps.front());
    EXPECT_NE(loud.trajectories[k].gps_z.front(), noisy.uavs[k].start_z);
  }
  // A 2D result has no altitudes and no vertical metrics.
  EXPECT_FALSE(flat.metrics.estimation_rmse_vertical.has_value());
  ASSERT_TRUE(spatial.metrics.estimation_rmse_vertical.has_value());
}

TEST(Mission3d, AltitudeFixesHaveTheDefaultSigmaOfOneAndAHalfSigma) {
  // Slow level flights, one fix a step each: n fixes of N(0, (1.5 sigma)^2) in altitude.
  std::vector<UavSpec> uavs;
  for (int k = 0; k < 8; ++k) {
    UavSpec u = Uav3("h" + std::to_string(k), Vec2(0.0, 10.0 * k), 50.0, Vec2(400.0, 10.0 * k), 50.0);
    u.v_max = 1.0;
    u.sigma = 2.0;
    uavs.push_back(u);
  }
  Scenario s = Scenario3(uavs);
  s.max_steps = 600;
  ASSERT_TRUE(ecaso::Validate(s).empty());
  const ecaso::MissionResult r = ecaso::RunMission(s);
  ASSERT_TRUE(r.metrics.estimation_rmse_vertical.has_value());
  double n = 0.0;
  for (const ecaso::Trajectory& t : r.trajectories) n += static_cast<double>(t.gps_z.size());
  ASSERT_GT(n, 3000.0);
  const double expected = 1.5 * 2.0;
  // The mean square of n draws has relative standard error sqrt(2 / n); 4 of them.
  const double rms = r.metrics.estimation_rmse_vertical->gps;
  EXPECT_NEAR(rms * rms, expected * expected, 4.0 * std::sqrt(2.0 / n) * expected * expected);
  EXPECT_NEAR(r.metrics.estimation_rmse.gps * r.metrics.estimation_rmse.gps, 2.0 * 2.0 * 2.0,
              4.0 * std::sqrt(2.0 / (2.0 * n)) * 8.0);
}

TEST(Mission3d, CrossingPairsCollideOnlyWhenTheirSpheresMeet) {
  // Two UAVs cross over the origin at t = 5 s, levels dz apart: the least 3D distance is dz.
  for (const double dz : {0.4, 0.9, 1.5, 3.0}) {
    UavSpec a = Uav3("a", Vec2(-10.0, 0.0), 50.0, Vec2(10.0, 0.0), 50.0);
    UavSpec b = Uav3("b", Vec2(0.0, -10.0), 50.0 + dz, Vec2(0.0, 10.0), 50.0 + dz);
    for (UavSpec* u : {&a, &b}) {
      u->sigma = 1e-9;
      u->sigma_vertical = 1e-9;
      u->v_max = 2.0;
    }
    const ecaso::MissionResult r = ecaso::RunMission(Scenario3({a, b}));
    EXPECT_NEAR(r.metrics.min_separation, dz, 1e-6) << dz;
    EXPECT_EQ(r.metrics.collisions, dz < 1.0 ? 1 : 0) << dz;  // d_th = 0.5 + 0.5
    ASSERT_TRUE(r.closest_approach.has_value());
    EXPECT_NEAR(r.closest_approach->z_b - r.closest_approach->z_a, dz, 1e-6);
  }
}

// The true paths sampled densely, each step on its own: contacts (a pair-step whose sampled least
// distance is below r_a + r_b, not already in contact at the step's start) and the least distance.
struct Sampled {
  int collisions = 0;
  double min_distance = std::numeric_limits<double>::infinity();
};

Sampled SampleCollisions(const Scenario& s, const ecaso::MissionResult& r) {
  Sampled out;
  constexpr int kSamples = 4000;
  const auto at = [&](const ecaso::Trajectory& t, std::size_t i, double f) {
    const Vec2 h = t.true_pos[i] + f * (t.true_pos[i + 1] - t.true_pos[i]);
    return Eigen::Vector3d(h.x(), h.y(), t.true_z[i] + f * (t.true_z[i + 1] - t.true_z[i]));
  };
  for (std::size_t a = 0; a < r.trajectories.size(); ++a)
    for (std::size_t b = a + 1; b < r.trajectories.size(); ++b) {
      const ecaso::Trajectory &ta = r.trajectories[a], &tb = r.trajectories[b];
      const double d_th = s.uavs[a].radius + s.uavs[b].radius;
      const std::size_t steps = std::min(ta.true_pos.size(), tb.true_pos.size()) - 1;
      for (std::size_t i = 0; i < steps; ++i) {
        double least = std::numeric_limits<double>::infinity();
        for (int j = 0; j <= kSamples; ++j) {
          const double f = static_cast<double>(j) / kSamples;
          least = std::min(least, (at(ta, i, f) - at(tb, i, f)).norm());
        }
        out.min_distance = std::min(out.min_distance, least);
        const bool already = i > 0 && (at(ta, i, 0.0) - at(tb, i, 0.0)).norm() < d_th;
        if (least < d_th && !already) ++out.collisions;
      }
    }
  return out;
}

TEST(Mission3d, CollisionCountMatchesBruteForceSampling) {
  // A crowd flying straight through a small box at mixed altitudes: many sphere contacts, and
  // many pairs that cross horizontally but pass above one another.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> place(-12.0, 12.0), height(20.0, 26.0);
  std::vector<UavSpec> uavs;
  for (int k = 0; k < 14; ++k) {
    UavSpec u = Uav3("c" + std::to_string(k), Vec2(place(rng), place(rng)), height(rng), Vec2(place(rng), place(rng)), height(rng));
    u.radius = 0.8;
    u.sigma = 0.3;
    u.v_max = 3.0;
    u.v_max_vertical = 1.0;
    uavs.push_back(u);
  }
  Scenario s = Scenario3(uavs);
  s.seed = 3;
  ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
  const ecaso::MissionResult r = ecaso::RunMission(s);
  const Sampled sampled = SampleCollisions(s, r);
  EXPECT_GT(sampled.collisions, 0);
  EXPECT_EQ(r.metrics.collisions, sampled.collisions);
  // Sampling finds the least distance from above, to within the sampled spacing's reach.
  EXPECT_LE(r.metrics.min_separation, sampled.min_distance + 1e-12);
  EXPECT_GT(r.metrics.min_separation, sampled.min_distance - 1e-3);
}

// --- the risk ledger in space ---

using Vec3 = Eigen::Vector3d;

// Distance from p to the segment [a, b] in space.
double ToSegment3(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double t = d.squaredNorm() > 0.0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

double UpperTail(double x) { return 0.5 * std::erfc(x / std::sqrt(2.0)); }

// The relative error drawn once for the step, horizontal N(0, S_h) and vertical N(0, s_z^2)
// apart; a contact when the 3D mean chord comes within d_th of it.
TEST(RiskLedger3d, TheChordBoundCoversTheSampledContactRateInSpace) {
  struct Case {
    Vec3 offset, w;
    double tau;
    Eigen::Matrix2d horizontal;
    double variance_z, d_th;
  };
  Eigen::Matrix2d leaning;
  leaning << 1.5, 0.6, 0.6, 0.5;
  const Eigen::Matrix2d tiny = 1e-12 * Eigen::Matrix2d::Identity();
  const std::vector<Case> cases = {
      {Vec3(0.0, 0.0, 4.0), Vec3::Zero(), 1.0, 2.0 * Eigen::Matrix2d::Identity(), 4.5, 1.0},      // stacked, hovering
      {Vec3(-20.0, 0.0, 3.0), Vec3(40.0, 0.0, 0.0), 1.0, tiny, 1.0, 1.0},                       // long pass 3 m below
      {Vec3(3.0, 0.0, -10.0), Vec3(0.0, 0.0, 20.0), 1.0, Eigen::Matrix2d::Identity(), 2.25, 1.0},  // climbing past
      {Vec3(6.0, 1.0, 2.0), Vec3(-8.0, 0.0, -2.0), 0.5, leaning, 0.8, 1.2},                      // closing, anisotropic
  };
  std::mt19937_64 rng(20261225);
  std::normal_distribution<double> normal;
  const int draws = 400000;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Case& k = cases[c];
    const Eigen::Matrix2d root = Eigen::LLT<Eigen::Matrix2d>(k.horizontal).matrixL();
    const Vec3 end = k.offset + k.tau * k.w;
    int contacts = 0;
    for (int i = 0; i < draws; ++i) {
      const Vec2 h = root * Vec2(normal(rng), normal(rng));
      const Vec3 e(h.x(), h.y(), std::sqrt(k.variance_z) * normal(rng));
      if (ToSegment3(-e, k.offset, end) <= k.d_th) ++contacts;
    }
    const double rate = static_cast<double>(contacts) / draws;
    const double se = std::sqrt(std::max(rate, 1.0 / draws) * (1.0 - rate) / draws);
    const double bound = ecaso::internal::ChordContactBound3(k.offset, k.w, k.tau, k.horizontal, k.variance_z, k.d_th);
    EXPECT_LE(rate, bound + 4.0 * se) << "case " << c;
    if (c <= 1) {
      // Apart in space, while the horizontal chord alone would be a contact.
      EXPECT_LT(bound, 0.1) << "case " << c;
      EXPECT_EQ(ecaso::internal::ChordContactBound(k.offset.head<2>(), k.w.head<2>(), k.tau, k.horizontal, k.d_th), 1.0);
    }
    if (c == 1) {
      // A long level pass with the error all vertical is a slab: the tail beyond its near face,
      // less beyond its far one; the bound is that near tail.
      const double slab = UpperTail(2.0) - UpperTail(4.0);
      EXPECT_NEAR(rate, slab, 4.0 * se);
      EXPECT_LE(bound, 1.01 * slab);
    }
  }
  // A mean chord that itself comes within d_th is no guarantee at all.
  EXPECT_EQ(ecaso::internal::ChordContactBound3(Vec3(3.0, 0.5, 0.2), Vec3(-6.0, 0.0, 0.0), 1.0, Eigen::Matrix2d::Identity(), 1.0, 1.0),
            1.0);
}

// Every pair of every step of a 3D mission, recounted from its trajectories: estimates, commands
// and the filters' variances in closed form (sigma^2 / n and sigma_vertical^2 / n after n fixes,
// process noise 0). The stacked pair and the crossings 4 m apart vertically book little; their
// horizontal bounds would be 1 a step.
TEST(RiskLedger3d, AMissionsLedgerIsItsPairStepBoundsInSpaceRecountedByBruteForce) {
  std::vector<UavSpec> uavs = {Uav3("a", Vec2(0.0, 0.0), 20.0, Vec2(60.0, 0.0), 20.0),
                               Uav3("b", Vec2(0.0, 0.0), 28.0, Vec2(60.0, 0.0), 28.0),
                               Uav3("c", Vec2(30.0, -30.0), 24.0, Vec2(30.0, 30.0), 24.0),
                               Uav3("d", Vec2(60.0, 10.0), 30.0, Vec2(0.0, 10.0), 10.0)};
  for (std::size_t k = 0; k < uavs.size(); ++k) {
    uavs[k].sigma = 0.4 + 0.1 * static_cast<double>(k);
    uavs[k].v_max = 4.0;
  }
  uavs[3].sigma_vertical = 1.1;
  Scenario s = Scenario3(uavs);
  s.seed = 9;
  ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
  const ecaso::MissionResult result = ecaso::RunMission(s);
  ASSERT_EQ(result.status, ecaso::MissionStatus::kCompleted);
  double pairs = 0.0;
  std::vector<double> shares(uavs.size(), 0.0);
  for (int step = 0; step < result.steps; ++step) {
    for (std::size_t a = 0; a < uavs.size(); ++a) {
      const ecaso::Trajectory& ta = result.trajectories[a];
      if (step >= static_cast<int>(ta.velocity.size())) continue;
      for (std::size_t b = a + 1; b < uavs.size(); ++b) {
        const ecaso::Trajectory& tb = result.trajectories[b];
        if (step >= static_cast<int>(tb.velocity.size())) continue;
        const std::size_t i = static_cast<std::size_t>(step);
        const Vec2 h = ta.estimate[i] - tb.estimate[i];
        const Vec3 m0(h.x(), h.y(), ta.estimate_z[i] - tb.estimate_z[i]);
        const Vec2 wh = ta.velocity[i] - tb.velocity[i];
        const Vec3 m1 = m0 + s.tau * Vec3(wh.x(), wh.y(), ta.velocity_z[i] - tb.velocity_z[i]);
        const double n = step + 1.0;
        const double horizontal = (uavs[a].sigma * uavs[a].sigma + uavs[b].sigma * uavs[b].sigma) / n;
        const double vertical = (std::pow(uavs[a].SigmaVertical(), 2) + std::pow(uavs[b].SigmaVertical(), 2)) / n;
        const double gap = ToSegment3(Vec3::Zero(), m0, m1) - uavs[a].radius - uavs[b].radius;
        const double bound = gap > 0.0 ? UpperTail(gap / std::sqrt(std::max(horizontal, vertical))) : 1.0;
        pairs += bound;
        shares[a] += bound;
        shares[b] += bound;
      }
    }
  }
  const ecaso::RiskLedgerMetrics& ledger = result.metrics.risk;
  EXPECT_GT(pairs, 0.0);
  EXPECT_LT(pairs, 0.1);
  EXPECT_NEAR(ledger.pairs, pairs, 1e-9 * pairs);
  EXPECT_EQ(ledger.over_epsilon, 0);
  EXPECT_LT(ledger.beyond_range, 1e-20);
  EXPECT_NEAR(ledger.total, ledger.pairs + ledger.beyond_range, 1e-12 * ledger.total);
  for (std::size_t k = 0; k < shares.size(); ++k) EXPECT_NEAR(result.uavs[k].risk, shares[k], 1e-9 * shares[k] + 1e-300) << k;
}

// --- the 3D fields' errors ---

bool HasErrorAt(const std::vector<ecaso::FieldError>& errors, const std::string& path, const std::string& words = "") {
  return std::any_of(errors.begin(), errors.end(), [&](const ecaso::FieldError& e) {
    return e.path == path && e.message.find(words) != std::string::npos;
  });
}

std::string Message(const std::vector<ecaso::FieldError>& errors) {
  std::string all;
  for (const ecaso::FieldError& e : errors) all += e.path + ": " + e.message + "\n";
  return all;
}

std::string FourUavs(const std::string& fourth_target, const std::string& extra = "") {
  return R"({"planner": {"method": "none"}, "altitude": {"min": 0, "max": 100})" + extra + R"(, "uavs": [
    {"id": "a", "start": [0, 0, 10], "target": [50, 0, 20]},
    {"id": "b", "start": [0, 10, 10], "target": [50, 10, 20]},
    {"id": "c", "start": [0, 20, 10], "target": [50, 20, 20]},
    {"id": "d", "start": [0, 30, 10], "target": )" + fourth_target + "}]}";
}

TEST(Scenario3dJson, MixingTwoAndThreeCoordinatesNamesTheField) {
  const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(FourUavs("[50, 30]"));
  ASSERT_FALSE(parse.scenario.has_value());
  EXPECT_TRUE(HasErrorAt(parse.errors, "uavs[3].target", "has 2 coordinates; this scenario is 3D (uavs[0].start has 3)"))
      << Message(parse.errors);
  EXPECT_EQ(parse.errors.size(), 1u) << Message(parse.errors);
  // The other way round: a 2D scenario with one 3D waypoint.
  const ecaso::json::ScenarioParse flat = ecaso::json::ParseScenarioText(R"({"uavs": [
    {"id": "a", "start": [0, 0], "target": [50, 0], "waypoints": [{"position": [20, 0, 5]}]}]})");
  EXPECT_TRUE(HasErrorAt(flat.errors, "uavs[0].waypoints[0].position", "has 3 coordinates; this scenario is 2D"))
      << Message(flat.errors);
  // An explicit dimensions sets the count.
  const ecaso::json::ScenarioParse told =
      ecaso::json::ParseScenarioText(R"({"dimensions": 3, "uavs": [{"id": "a", "start": [0, 0], "target": [50, 0, 5]}]})");
  EXPECT_TRUE(HasErrorAt(told.errors, "uavs[0].start", "(dimensions is 3)")) << Message(told.errors);
}

TEST(Scenario3dJson, MixingIsExitTwoFromTheCli) {
  const std::string path = ::testing::TempDir() + "/mixed-3d.json";
  std::ofstream(path) << FourUavs("[50, 30]");
  const ecaso::test::ShellOutcome run = ecaso::test::RunShell(ecaso::test::EcasoBinary() + " run " + path + " 2>&1");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("uavs[3].target"), std::string::npos) << run.output;
  std::remove(path.c_str());
}

TEST(Scenario3dJson, ThreeDFieldsAreChecked) {
  const ecaso::json::ScenarioParse ok = ecaso::json::ParseScenarioText(FourUavs("[50, 30, 20]"));
  ASSERT_TRUE(ok.scenario.has_value()) << Message(ok.errors);
  EXPECT_EQ(ok.scenario->dimensions, 3);
  EXPECT_EQ(ok.scenario->uavs[3].target_z, 20.0);
  EXPECT_EQ(ok.scenario->uavs[0].SigmaVertical(), 1.5);  // 1.5 x the default sigma of 1 m
  EXPECT_EQ(ok.scenario->uavs[0].v_max_vertical, 2.0);

  // Each 2D-only setting names its field.
  for (const auto& [extra, path] : std::vector<std::pair<std::string, std::string>>{
           {R"(, "filter": {"fix_monitor": true})", "filter.fix_monitor"}}) {
    const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(FourUavs("[50, 30, 20]", extra));
    EXPECT_TRUE(HasErrorAt(parse.errors, path, "is not available in 3D yet")) << path << "\n" << Message(parse.errors);
  }
  for (const char* method : {"nlp", "miqp", "linearized", "fixed-margin"}) {
    ecaso::Scenario s = *ok.scenario;
    s.planner.method = *ecaso::FromString<ecaso::PlannerMethod>(method);
    EXPECT_TRUE(HasErrorAt(ecaso::Validate(s), "planner.method", "is not available in 3D yet")) << method;
  }
  {
    ecaso::Scenario s = *ok.scenario;
    s.planner.uncertainty = ecaso::UncertaintySource::kFilter;
    s.planner.chance_formula = ecaso::ChanceFormula::kPaperQ2;
    s.planner.separation = ecaso::SeparationForm::kPaperL1;
    s.uavs[1].cooperative = false;
    s.uavs[2].lost_link = true;
    s.planner.rules.opposed_flows = true;
    s.risk.mission = 0.01;
    const std::vector<ecaso::FieldError> errors = ecaso::Validate(s);
    for (const char* path : {"planner.uncertainty", "planner.chance_formula", "planner.separation", "uavs[1].cooperative",
                             "uavs[2].lost_link", "planner.rules.opposed_flows", "risk.mission"})
      EXPECT_TRUE(HasErrorAt(errors, path, "is not available in 3D yet")) << path << "\n" << Message(errors);
  }
  // The band: required, ordered, and every start, target and waypoint inside it.
  {
    ecaso::Scenario s = *ok.scenario;
    s.altitude.reset();
    EXPECT_TRUE(HasErrorAt(ecaso::Validate(s), "altitude", "is required"));
    s.altitude = ecaso::AltitudeBand{50.0, 50.0};
    EXPECT_TRUE(HasErrorAt(ecaso::Validate(s), "altitude.max", "must exceed altitude.min"));
    s.altitude = ecaso::AltitudeBand{0.0, 100.0};
    s.uavs[2].start_z = 100.5;
    s.uavs[1].target_z = -1.0;
    const std::vector<ecaso::FieldError> errors = ecaso::Validate(s);
    EXPECT_TRUE(HasErrorAt(errors, "uavs[2].start[2]", "must lie inside altitude [0, 100] m")) << Message(errors);
    EXPECT_TRUE(HasErrorAt(errors, "uavs[1].target[2]", "must lie inside altitude")) << Message(errors);
  }
  {
    ecaso::Scenario s = *ok.scenario;
    s.uavs[0].v_max_vertical = 0.0;
    s.uavs[1].sigma_vertical = -1.0;
    const std::vector<ecaso::FieldError> errors = ecaso::Validate(s);
    EXPECT_TRUE(HasErrorAt(errors, "uavs[0].v_max_vertical", "must be > 0")) << Message(errors);
    EXPECT_TRUE(HasErrorAt(errors, "uavs[1].sigma_vertical", "must be > 0")) << Message(errors);
  }
  // Stacked starts are apart in 3D; the same starts one metre apart vertically are not.
  {
    ecaso::Scenario s = *ok.scenario;
    s.uavs[1].start = s.uavs[0].start;
    s.uavs[1].start_z = s.uavs[0].start_z + 5.0;
    EXPECT_TRUE(ecaso::Validate(s).empty()) << Message(ecaso::Validate(s));
    s.uavs[1].start_z = s.uavs[0].start_z + 0.5;
    EXPECT_TRUE(HasErrorAt(ecaso::Validate(s), "uavs[1].start", "overlaps uavs[0]"));
  }
  // 3D fields in a 2D scenario are refused.
  const ecaso::json::ScenarioParse flat = ecaso::json::ParseScenarioText(
      R"({"altitude": {"min": 0, "max": 10}, "uavs": [{"id": "a", "start": [0, 0], "target": [50, 0], "v_max_vertical": 3}]})");
  EXPECT_TRUE(HasErrorAt(flat.errors, "altitude", "is for 3D scenarios only")) << Message(flat.errors);
  EXPECT_TRUE(HasErrorAt(flat.errors, "uavs[0].v_max_vertical", "is for 3D scenarios only")) << Message(flat.errors);
}

TEST(Scenario3dJson, GeodeticAltitudeRoundTripsExactly) {
  const std::string text = R"({"frame": {"origin": [11.5, 48.1]}, "planner": {"method": "none"},
    "altitude": {"min": 400, "max": 700},
    "uavs": [{"id": "a", "start": [11.5, 48.1, 512.375], "target": [11.501, 48.1005, 640.0625], "sigma": 1e-9}]})";
  const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(text);
  ASSERT_TRUE(parse.scenario.has_value()) << Message(parse.errors);
  EXPECT_EQ(parse.scenario->uavs[0].start_z, 512.375);
  EXPECT_EQ(parse.scenario->uavs[0].target_z, 640.0625);
  const ecaso::MissionResult r = ecaso::RunMission(*parse.scenario);
  const ecaso::json::Document out = ecaso::json::ResultToJson(r, *parse.scenario, parse.frame);
  const auto& path = out["trajectories"][0]["true"];
  ASSERT_EQ(path.front().size(), 3u);
  EXPECT_EQ(path.front()[2].get<double>(), 512.375);
  EXPECT_EQ(out["trajectories"][0]["velocity"].front().size(), 3u);
  EXPECT_TRUE(out["metrics"].contains("estimation_rmse_vertical"));
  const ecaso::json::Document geo = ecaso::json::ResultToGeoJson(r, *parse.scenario, *parse.frame);
  EXPECT_EQ(geo["features"][0]["geometry"]["coordinates"].front()[2].get<double>(), 512.375);
  // The scenario document reads back to the same 3D scenario.
  const ecaso::json::ScenarioParse again = ecaso::json::ParseScenarioText(ecaso::json::Dump(ecaso::json::ScenarioToJson(*parse.scenario)));
  ASSERT_TRUE(again.scenario.has_value()) << Message(again.errors);
  EXPECT_EQ(again.scenario->dimensions, 3);
  EXPECT_EQ(again.scenario->uavs[0].start_z, 512.375);
  EXPECT_EQ(again.scenario->uavs[0].start, parse.scenario->uavs[0].start);
  EXPECT_EQ(again.scenario->altitude, parse.scenario->altitude);
}

}  // namespace
