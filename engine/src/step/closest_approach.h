// Closest approach of two points moving linearly over one step: collisions in continuous time.
#pragma once

#include "ecaso/scenario.h"

#include <algorithm>

namespace ecaso::internal {

struct Approach {
  double time = 0.0;      ///< offset into the step, s, in [0, tau]
  double distance = 0.0;  ///< m
};

/// Points at a0 and b0 moving with constant velocities va, vb (m/s) for tau seconds.
inline Approach ClosestApproachOverStep(const Vec2& a0, const Vec2& va, const Vec2& b0, const Vec2& vb, double tau) {
  const Vec2 offset = a0 - b0;
  const Vec2 closing = va - vb;
  const double speed2 = closing.squaredNorm();
  const double time = speed2 > 0.0 ? std::clamp(-offset.dot(closing) / speed2, 0.0, tau) : 0.0;
  return {time, (offset + closing * time).norm()};
}

/// The same in 3D: points moving linearly in space (a 3D scenario's true motion).
inline Approach ClosestApproachOverStep3(const Eigen::Vector3d& a0, const Eigen::Vector3d& va, const Eigen::Vector3d& b0,
                                         const Eigen::Vector3d& vb, double tau) {
  const Eigen::Vector3d offset = a0 - b0;
  const Eigen::Vector3d closing = va - vb;
  const double speed2 = closing.squaredNorm();
  const double time = speed2 > 0.0 ? std::clamp(-offset.dot(closing) / speed2, 0.0, tau) : 0.0;
  return {time, (offset + closing * time).norm()};
}

}  // namespace ecaso::internal
