// Small helpers that several tests compute with, kept apart from the code under test.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace ecaso::test {

/// Distance from p to the segment [a, b].
inline double DistanceToSegment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double t = d.squaredNorm() > 0.0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

/// The standard normal's upper tail Q(x).
inline double UpperTail(double x) { return 0.5 * std::erfc(x / std::sqrt(2.0)); }

/// Every pair-step's chord bound of a 2D mission, recounted by brute force from its trajectories:
/// the estimates, the commands, and the filter's covariance in closed form (sigma^2 / n after n
/// fixes, the pre-flight fixes counted, process noise 0); summed, and each UAV's share added into
/// `shares` when given.
inline double RecountedPairLedger(const Scenario& scenario, const MissionResult& result,
                                  std::vector<double>* shares = nullptr) {
  double total = 0.0;
  for (int step = 0; step < result.steps; ++step)
    for (std::size_t a = 0; a < scenario.uavs.size(); ++a) {
      const Trajectory& ta = result.trajectories[a];
      if (step >= static_cast<int>(ta.velocity.size())) continue;
      for (std::size_t b = a + 1; b < scenario.uavs.size(); ++b) {
        const Trajectory& tb = result.trajectories[b];
        if (step >= static_cast<int>(tb.velocity.size())) continue;
        const Vec2 m0 = ta.estimate[step] - tb.estimate[step];
        const Vec2 m1 = m0 + scenario.tau * (ta.velocity[step] - tb.velocity[step]);
        const double s2 =
            (scenario.uavs[a].sigma * scenario.uavs[a].sigma + scenario.uavs[b].sigma * scenario.uavs[b].sigma) /
            (step + scenario.filter.preflight_fixes);
        const double gap = DistanceToSegment(Vec2::Zero(), m0, m1) - scenario.uavs[a].radius - scenario.uavs[b].radius;
        const double bound = gap > 0.0 ? UpperTail(gap / std::sqrt(s2)) : 1.0;
        total += bound;
        if (shares) (*shares)[a] += bound, (*shares)[b] += bound;
      }
    }
  return total;
}

/// A UAV of a 3D scenario: its horizontal start and target, each with its altitude.
inline UavSpec Uav3(const std::string& id, const Vec2& start, double start_z, const Vec2& target, double target_z,
                    std::optional<double> sigma_vertical = std::nullopt) {
  UavSpec u;
  u.id = id;
  u.start = start;
  u.start_z = start_z;
  u.target = target;
  u.target_z = target_z;
  u.sigma_vertical = sigma_vertical;
  return u;
}

}  // namespace ecaso::test
