// The risk ledger (docs/method.md, "Risk ledger"): the chord bound against Monte Carlo, a
// mission's ledger against a brute-force recount from its trajectories, and the mean ledger
// against the fraction of missions that had a contact.
#include "test_support.h"
#include "controller/risk_ledger.h"
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>

namespace ecaso {
namespace {

using test::DistanceToSegment;

struct ChordCase {
  Vec2 offset, w;
  double tau;
  Eigen::Matrix2d covariance;
  double d_th;
};

// The bound covers the sampled contact rate (the relative error drawn once for the step, a
// contact when the mean path comes within d_th of it), and is tight for a long pass.
TEST(RiskLedger, TheChordBoundCoversTheSampledContactRate) {
  Eigen::Matrix2d leaning;
  leaning << 1.5, 0.6, 0.6, 0.5;
  const std::vector<ChordCase> cases = {
      {Vec2(3.0, 0.0), Vec2(0.0, 0.0), 1.0, 2.0 * Eigen::Matrix2d::Identity(), 1.0},   // hovering pair at 3 m
      {Vec2(-20.0, 3.0), Vec2(40.0, 0.0), 1.0, Eigen::Matrix2d::Identity(), 1.0},      // long pass 3 m aside
      {Vec2(6.0, 1.0), Vec2(-8.0, 0.0), 1.0, 0.5 * Eigen::Matrix2d::Identity(), 1.0},  // closing, then passing
      {Vec2(4.0, -4.0), Vec2(-2.0, 6.0), 0.5, leaning, 1.2},                           // anisotropic error
      {Vec2(5.0, 0.0), Vec2(3.0, 0.0), 1.0, Eigen::Matrix2d::Identity(), 1.0},         // opening
  };
  std::mt19937_64 rng(20261224);
  std::normal_distribution<double> normal;
  const int draws = 400000;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const ChordCase& k = cases[c];
    const Eigen::Matrix2d root = Eigen::LLT<Eigen::Matrix2d>(k.covariance).matrixL();
    const Vec2 end = k.offset + k.tau * k.w;
    int contacts = 0;
    for (int i = 0; i < draws; ++i) {
      const Vec2 e = root * Vec2(normal(rng), normal(rng));
      if (DistanceToSegment(-e, k.offset, end) <= k.d_th) ++contacts;
    }
    const double rate = static_cast<double>(contacts) / draws;
    const double se = std::sqrt(std::max(rate, 1.0 / draws) * (1.0 - rate) / draws);
    const double bound = internal::ChordContactBound(k.offset, k.w, k.tau, k.covariance, k.d_th);
    EXPECT_LE(rate, bound + 4.0 * se) << "case " << c;
    if (c == 1) {
      // A long pass is a strip: the tail beyond its near edge, less beyond its far edge.
      const double strip = 0.5 * std::erfc(2.0 / std::sqrt(2.0)) - 0.5 * std::erfc(4.0 / std::sqrt(2.0));
      EXPECT_NEAR(rate, strip, 4.0 * se);
      EXPECT_LE(bound, 1.02 * rate);
    }
  }
  // A mean path that itself comes within d_th is no guarantee at all.
  EXPECT_EQ(internal::ChordContactBound(Vec2(3.0, 0.5), Vec2(-6.0, 0.0), 1.0, Eigen::Matrix2d::Identity(), 1.0), 1.0);
}

Scenario Random(int uavs, std::uint64_t seed, double epsilon) {
  GeneratorSettings settings;
  settings.uavs = uavs;
  settings.seed = seed;
  Scenario scenario = *GenerateScenario(settings).scenario;
  scenario.epsilon = epsilon;
  return scenario;
}

using test::UpperTail;

// Every pair of every step, visited by brute force from the trajectories: the estimates, the
// commands, and the filter's covariance in closed form (sigma^2 / n after n fixes, process noise
// 0) give each pair-step's bound; their sum is the ledger's.
TEST(RiskLedger, AMissionsLedgerIsItsPairStepBoundsRecountedByBruteForce) {
  const Scenario scenario = Random(12, 7, 0.01);
  const MissionResult result = RunMission(scenario);
  ASSERT_EQ(result.status, MissionStatus::kCompleted);
  std::vector<double> shares(scenario.uavs.size(), 0.0);
  const double pairs = test::RecountedPairLedger(scenario, result, &shares);
  const RiskLedgerMetrics& ledger = result.metrics.risk;
  EXPECT_GT(pairs, 0.0);
  EXPECT_NEAR(ledger.pairs, pairs, 1e-9 * pairs + 1e-300);
  EXPECT_LT(ledger.beyond_range, 1e-20);
  EXPECT_NEAR(ledger.total, ledger.pairs + ledger.beyond_range, 1e-12 * ledger.total);
  for (std::size_t k = 0; k < shares.size(); ++k) EXPECT_NEAR(result.uavs[k].risk, shares[k], 1e-9 * shares[k] + 1e-300) << k;
}

// Two UAVs whose bodies overlap at the start: the first step's bound is 1, and the result says
// the per-step guarantee did not hold from t = 0.
TEST(RiskLedger, OverlappingStartsAreReportedAsNoGuarantee) {
  Scenario scenario;
  scenario.tau = 1.0;
  scenario.max_steps = 40;
  scenario.uavs.resize(2);
  scenario.uavs[0].id = "A";
  scenario.uavs[0].target = Vec2(20.0, 0.0);
  scenario.uavs[1].id = "B";
  scenario.uavs[1].start = Vec2(0.6, 0.0);
  scenario.uavs[1].target = Vec2(-20.0, 0.0);
  for (UavSpec& u : scenario.uavs) u.sigma = 0.1;
  const MissionResult result = RunMission(scenario);
  const RiskLedgerMetrics& ledger = result.metrics.risk;
  EXPECT_GE(ledger.over_epsilon, 1);
  ASSERT_TRUE(ledger.first_over_epsilon.has_value());
  EXPECT_EQ(*ledger.first_over_epsilon, 0.0);
  EXPECT_GE(ledger.worst_step, 1.0);
}

// Over many noise draws the mean ledger bounds the fraction of missions with a contact (Boole),
// here at a loose epsilon where contacts are frequent enough to count (about one mission in six).
TEST(RiskLedger, TheMeanLedgerBoundsTheFractionOfMissionsWithAContact) {
  const int missions = 120;
  int with_contact = 0;
  double ledger_sum = 0.0;
  for (int m = 0; m < missions; ++m) {
    Scenario scenario = Random(10, 3, 0.1);
    scenario.seed = 1000 + static_cast<std::uint64_t>(m);
    scenario.output.trajectories = false;
    const MissionResult result = RunMission(scenario);
    if (result.metrics.collisions > 0) ++with_contact;
    ledger_sum += result.metrics.risk.total;
  }
  const double fraction = static_cast<double>(with_contact) / missions;
  const double mean_ledger = ledger_sum / missions;
  const double se = std::sqrt(std::max(fraction, 1.0 / missions) * (1.0 - fraction) / missions);
  EXPECT_GT(with_contact, 0) << "no contact: the check would be empty";
  EXPECT_LT(mean_ledger, 1.0) << "a ledger above 1 bounds nothing";
  EXPECT_LE(fraction, mean_ledger + 3.0 * se) << fraction << " of missions had a contact; mean ledger " << mean_ledger;
}

}  // namespace
}  // namespace ecaso
