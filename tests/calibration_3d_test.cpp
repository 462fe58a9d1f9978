// Does the 3D chance constraint keep its promise under qp? Independent pairs (sigma 1 m,
// sigma_vertical 1.5 m, r 0.5 m) are pressed together by targets that cross: side by side at one
// altitude, one above the other, on a diagonal, head-on 2 m apart in altitude (they must pass at
// different altitudes) and head-on level (the planner parts them vertically, the ball's worst
// direction). Over the binding pair-steps (the planned means' chord over the step within 1 % of
// the pair's ball radius R), the share whose true motion touched, by a continuous-time closest
// approach written here, must stay at or under epsilon: the upper end of its 95 % Wilson interval
// at most eps. Pair-steps of one pair share a slowly changing filter error, so the binomial
// interval is narrower than the truth; at eps 0.01 no contact comes in about 1,000 binding
// pair-steps (Wilson upper 0.0038), far inside it.
#include "chance/chance3d.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;
using Vec3 = Eigen::Vector3d;

// A sanitizer build (StepGuardScale() > 1) runs 10 to 20 times slower and flies 4 seeds of 6:
// about 670 binding pair-steps, whose Wilson upper end without a contact is 0.0057.
const int kSeeds = ecaso::StepGuardScale() > 1.0 ? 4 : 6;
constexpr int kLanes = 8;  // copies of the five kinds

using ecaso::test::kRadius;
using ecaso::test::kSigma;
using ecaso::test::kSigmaVertical;

Scenario Workload(double epsilon, std::uint64_t seed, int lanes) { return ecaso::test::PressingPairs3d(epsilon, seed, lanes); }

// Least distance from the origin of p + w t over t in [0, span].
double LeastOverSpan(const Vec3& p, const Vec3& w, double span) {
  const double speed2 = w.squaredNorm();
  const double t = speed2 > 0.0 ? std::clamp(-p.dot(w) / speed2, 0.0, span) : 0.0;
  return (p + w * t).norm();
}

struct Tally {
  std::int64_t pair_steps = 0;  // both flying
  std::int64_t binding = 0;
  std::int64_t contacts = 0;    // among the binding ones
  std::int64_t vertical = 0;    // binding with the offset steeper than 45 degrees
  std::int64_t all_contacts = 0;
  double Rate() const { return binding > 0 ? static_cast<double>(contacts) / static_cast<double>(binding) : 0.0; }
};

// Wilson score interval at 95 %, written out so the test does not trust the code it checks.
std::pair<double, double> Wilson(std::int64_t hits, std::int64_t trials) {
  const double z = 1.959963984540054;
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(hits) / n;
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z / (1 + z * z / n) * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n));
  return {centre - half, centre + half};
}

// Every pair (a, a + 1) of the workload, every step both fly.
void Count(const Scenario& s, const ecaso::MissionResult& r, double ball, Tally& tally) {
  const auto at = [](const std::vector<Vec2>& p, const std::vector<double>& z, std::size_t i) {
    return Vec3(p[i].x(), p[i].y(), z[i]);
  };
  for (std::size_t a = 0; a + 1 < r.trajectories.size(); a += 2) {
    const ecaso::Trajectory& ta = r.trajectories[a];
    const ecaso::Trajectory& tb = r.trajectories[a + 1];
    const std::size_t steps = std::min(ta.velocity.size(), tb.velocity.size());
    for (std::size_t i = 0; i < steps; ++i) {
      ++tally.pair_steps;
      const Vec3 w = at(ta.velocity, ta.velocity_z, i) - at(tb.velocity, tb.velocity_z, i);
      const Vec3 planned = at(ta.estimate, ta.estimate_z, i) - at(tb.estimate, tb.estimate_z, i);
      const Vec3 truth = at(ta.true_pos, ta.true_z, i) - at(tb.true_pos, tb.true_z, i);
      // The world moves the truth by the command over the step: the true relative motion is linear.
      const bool contact = LeastOverSpan(truth, w, s.tau) < s.uavs[a].radius + s.uavs[a + 1].radius;
      tally.all_contacts += contact;
      const double least = LeastOverSpan(planned, w, s.tau);
      if (least < ball * (1.0 - 1e-9) || least > 1.01 * ball) continue;
      ++tally.binding;
      tally.contacts += contact;
      const Vec3 closest = planned + w * std::clamp(-planned.dot(w) / std::max(w.squaredNorm(), 1e-300), 0.0, s.tau);
      tally.vertical += std::abs(closest.z()) > closest.head<2>().norm();
    }
  }
}

Tally Fly(double epsilon, ecaso::PlannerMethod method, int seeds, int lanes) {
  const ecaso::RelativeSigma3 sigma{std::hypot(kSigma, kSigma), std::hypot(kSigmaVertical, kSigmaVertical)};
  // R only picks the binding pair-steps; what is asserted, the contacts, is counted here.
  const double ball = std::max(2.0 * kRadius, ecaso::SphereSafetyDistanceAllScales(epsilon, sigma, 2.0 * kRadius).distance);
  Tally tally;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scenario s = Workload(epsilon, static_cast<std::uint64_t>(seed), lanes);
    s.planner.method = method;
    const auto errors = ecaso::Validate(s);
    EXPECT_TRUE(errors.empty()) << errors.front().path << ": " << errors.front().message;
    if (!errors.empty()) return tally;
    Count(s, ecaso::RunMission(s), ball, tally);
  }
  return tally;
}

std::string Describe(const Tally& t) {
  return std::to_string(t.contacts) + " contacts in " + std::to_string(t.binding) + " binding pair-steps (" +
         std::to_string(t.vertical) + " steeper than 45 degrees) of " + std::to_string(t.pair_steps) + "; " +
         std::to_string(t.all_contacts) + " contacts in all";
}

// `binding_per_seed`: the share of binding pair-steps the workload must reach, so that the Wilson
// interval is narrow enough to judge (at eps 0.1 the larger R keeps more pairs apart).
void ExpectAtMostEpsilon(double epsilon, int binding_per_seed, int seeds = kSeeds) {
  const Tally t = Fly(epsilon, ecaso::PlannerMethod::kQp, seeds, kLanes);
  const auto [low, high] = Wilson(t.contacts, t.binding);
  std::printf("eps %g: %s; Wilson 95 %% [%.4f, %.4f]\n", epsilon, Describe(t).c_str(), low, high);
  // The workload presses: a good share of its pair-steps bind, from every direction.
  ASSERT_GE(t.binding, binding_per_seed * seeds) << Describe(t);
  EXPECT_GE(t.vertical, t.binding / 5) << Describe(t);
  EXPECT_LE(high, epsilon) << Describe(t);
}

TEST(Calibration3d, AtEpsilon001BindingPairStepsTouchAtMostEpsilonOfTheTime) { ExpectAtMostEpsilon(0.01, 100); }

// At these sigmas the ball at sigma has no root above eps = 0.0556 (the risk with the means
// together); R is the ball of the worst error scale below sigma, which the filter's error is.
// Every build flies all 6 seeds here: at 4 the Wilson interval is too wide to judge eps 0.1.
TEST(Calibration3d, AtEpsilon01BindingPairStepsTouchAtMostEpsilonOfTheTime) { ExpectAtMostEpsilon(0.1, 50, 6); }

// The count sees contacts: the same workload flown straight touches in many pair-steps.
TEST(Calibration3d, StraightFlightsOfTheWorkloadTouch) {
  const Tally t = Fly(0.01, ecaso::PlannerMethod::kNone, 1, kLanes);
  EXPECT_GE(t.all_contacts, t.pair_steps / 20) << Describe(t);
}

}  // namespace
