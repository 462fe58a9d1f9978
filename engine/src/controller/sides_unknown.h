// The sides-unknown rule (docs/method.md, "Pairs whose sides are unknown"): two first fixes can
// put a pair the wrong way round, and any plan that parts them along the estimated direction
// then drives them through each other.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

/// The estimated direction is wrong with probability Phi(-|d| / s_est), s_est the relative
/// per-axis sigma of the two estimates: below `quantile` = Phi^-1(1 - eps) s_est the pair moves
/// as one until more fixes settle which side is which.
inline bool SidesUnknown(const Eigen::Matrix2d& covariance_a, const Eigen::Matrix2d& covariance_b,
                         double estimated_distance, double quantile) {
  const double variance_a = covariance_a.diagonal().maxCoeff();
  const double variance_b = covariance_b.diagonal().maxCoeff();
  return estimated_distance < quantile * std::sqrt(variance_a + variance_b);
}

/// The same in 3D: the error of the relative estimate along any direction has a variance at
/// most the larger of its horizontal per-axis and vertical ones, per UAV, so `d3` (the 3D
/// estimated offset's length) below `quantile` times the root of their sum leaves the side open.
inline bool SidesUnknown3(const Eigen::Matrix2d& covariance_a, double variance_z_a, const Eigen::Matrix2d& covariance_b,
                          double variance_z_b, double d3, double quantile) {
  const double variance_a = std::max(covariance_a.diagonal().maxCoeff(), variance_z_a);
  const double variance_b = std::max(covariance_b.diagonal().maxCoeff(), variance_z_b);
  return d3 < quantile * std::sqrt(variance_a + variance_b);
}

}  // namespace ecaso::internal
