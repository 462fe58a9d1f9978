// Small helpers that several tests compute with, kept apart from the code under test.
#pragma once

#include "ecaso/scenario.h"

#include <algorithm>
#include <optional>
#include <string>

namespace ecaso::test {

/// Distance from p to the segment [a, b].
inline double DistanceToSegment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double t = d.squaredNorm() > 0.0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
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
