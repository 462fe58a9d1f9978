// The roundabout rule that breaks symmetric head-on stalls (documented in docs/method.md).
#pragma once

#include "ecaso/scenario.h"

#include <cmath>

namespace ecaso::internal {

/// Separation normal of a pair, from b towards a. When the pair is closing, it is turned by
/// `angle_rad` in the sense the pair already rotates about itself, and anticlockwise when it is
/// (nearly) head-on. A half-plane on the turned normal is met only by sliding past, so a
/// head-on pair passes instead of stopping nose to nose at a symmetric saddle.
inline Vec2 UnturnedNormal(const Vec2& offset) {
  const double distance = offset.norm();
  return distance > 0.0 ? Vec2(offset / distance) : Vec2::UnitX();
}

/// The rule's trigger: the pair closes, and the rule is on (angle_rad > 0).
inline bool RoundaboutTurns(const Vec2& offset, const Vec2& desired_relative_velocity, double angle_rad) {
  return angle_rad > 0.0 && desired_relative_velocity.dot(UnturnedNormal(offset)) < 0.0;
}

inline Vec2 RoundaboutNormal(const Vec2& offset, const Vec2& desired_relative_velocity, double angle_rad) {
  const Vec2 normal = UnturnedNormal(offset);
  if (!RoundaboutTurns(offset, desired_relative_velocity, angle_rad)) return normal;
  const double speed = desired_relative_velocity.norm();
  const double turning = (normal.x() * desired_relative_velocity.y() - normal.y() * desired_relative_velocity.x());
  // Within 2 degrees of head-on, the sense is a convention: anticlockwise.
  const double sense = (speed > 0.0 && std::abs(turning) > std::sin(2.0 * M_PI / 180.0) * speed && turning < 0.0) ? -1.0 : 1.0;
  const double c = std::cos(sense * angle_rad), s = std::sin(sense * angle_rad);
  return {c * normal.x() - s * normal.y(), s * normal.x() + c * normal.y()};
}

}  // namespace ecaso::internal
