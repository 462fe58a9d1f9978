// Small helpers that several tests compute with, kept apart from the code under test.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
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

/// The 3D calibration's pressing pairs, one of each kind per lane (lanes 40 m apart at 50 m, each
/// flown 150 m along x): side by side, stacked, diagonal (each starting 6 m apart across the lane
/// and aiming 3 m beyond each other, so that the whole flight presses them together), head-on
/// 2 m apart in altitude, and head-on level. Bodies 0.5 m, sigma 1 m, 1.5 m vertically.
inline constexpr double kRadius = 0.5, kSigma = 1.0, kSigmaVertical = 1.5;

inline UavSpec PressingUav3(const std::string& id, const Eigen::Vector3d& start, const Eigen::Vector3d& target) {
  UavSpec u = Uav3(id, Vec2(start.x(), start.y()), start.z(), Vec2(target.x(), target.y()), target.z(), kSigmaVertical);
  u.radius = kRadius;
  u.sigma = kSigma;
  u.v_max = 5.0;
  u.v_max_vertical = 2.0;
  return u;
}

inline Scenario PressingPairs3d(double epsilon, std::uint64_t seed, int lanes) {
  using Vec3 = Eigen::Vector3d;
  constexpr double kLength = 150.0, kLane = 40.0, kStart = 3.0, kEnd = 3.0, z = 50.0;
  Scenario s;
  s.name = "calibration-3d";
  s.dimensions = 3;
  s.altitude = AltitudeBand{0.0, 100.0};
  s.epsilon = epsilon;
  s.seed = seed;
  s.tau = 1.0;
  s.max_steps = 32;
  s.stall_steps = 1000;
  s.output.trajectories = true;
  int lane = 0;
  for (int copy = 0; copy < lanes; ++copy) {
    for (int kind = 0; kind < 5; ++kind) {
      const double y = kLane * lane++;
      const std::string id = "L" + std::to_string(lane);
      const auto crossed = [&](const Vec3& across) {
        s.uavs.push_back(PressingUav3(id + "a", Vec3(0.0, y, z) - kStart * across, Vec3(kLength, y, z) + kEnd * across));
        s.uavs.push_back(PressingUav3(id + "b", Vec3(0.0, y, z) + kStart * across, Vec3(kLength, y, z) - kEnd * across));
      };
      if (kind == 0) crossed(Vec3::UnitY());
      if (kind == 1) crossed(Vec3::UnitZ());
      if (kind == 2) crossed(Vec3(0.0, 1.0, 1.0).normalized());
      if (kind == 3) {
        s.uavs.push_back(PressingUav3(id + "a", Vec3(0.0, y, z), Vec3(kLength, y, z)));
        s.uavs.push_back(PressingUav3(id + "b", Vec3(kLength, y, z + 2.0), Vec3(0.0, y, z + 2.0)));
      }
      if (kind == 4) {
        s.uavs.push_back(PressingUav3(id + "a", Vec3(0.0, y, z), Vec3(kLength, y, z)));
        s.uavs.push_back(PressingUav3(id + "b", Vec3(kLength, y + 0.2, z), Vec3(0.0, y + 0.2, z)));
      }
    }
  }
  return s;
}

}  // namespace ecaso::test
