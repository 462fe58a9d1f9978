// Closest approach of two points moving linearly over one step: collisions in continuous time.
#pragma once

#include "ecaso/scenario.h"

#include <algorithm>
#include <cmath>
#include <optional>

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

/// The cylinder form (horizontal minimum h_min, vertical v_min): the first instant in [0, tau] at
/// which a relative position moving as offset + closing t is strictly inside both, if any. Each
/// coordinate is inside on an open interval of t (a quadratic, a linear inequality), so the
/// check is exact in continuous time.
inline std::optional<double> CylinderEntryOverStep(const Eigen::Vector3d& offset, const Eigen::Vector3d& closing, double tau,
                                                   double h_min, double v_min) {
  double lo = -INFINITY, hi = INFINITY;
  const double a = closing.x() * closing.x() + closing.y() * closing.y();
  const double b = offset.x() * closing.x() + offset.y() * closing.y();
  const double c = offset.x() * offset.x() + offset.y() * offset.y() - h_min * h_min;
  if (a > 0.0) {
    const double discriminant = b * b - a * c;
    if (!(discriminant > 0.0)) return std::nullopt;
    const double root = std::sqrt(discriminant);
    lo = (-b - root) / a, hi = (-b + root) / a;
  } else if (!(c < 0.0)) {
    return std::nullopt;
  }
  if (closing.z() != 0.0) {
    const double t1 = (-v_min - offset.z()) / closing.z(), t2 = (v_min - offset.z()) / closing.z();
    lo = std::max(lo, std::min(t1, t2)), hi = std::min(hi, std::max(t1, t2));
  } else if (!(std::abs(offset.z()) < v_min)) {
    return std::nullopt;
  }
  if (!(lo < hi) || !(lo < tau) || !(hi > 0.0)) return std::nullopt;
  return std::clamp(lo, 0.0, tau);
}

}  // namespace ecaso::internal
