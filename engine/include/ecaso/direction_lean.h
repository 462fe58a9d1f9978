// The lean of a separation direction taken from the estimate it protects against.
//
// The planners hold each pair's planned relative position mu at distance >= lambda along (or
// around) the direction of the estimated offset m_hat = m + e, where e ~ N(0, s^2 I2) is the
// relative estimation error. Lambda is sized for an error independent of mu, but here the
// direction itself was chosen from m + e: to first order in s / |m_hat| the error's component
// along it has mean s^2 / |m_hat| (and variance s^2), so the true distance falls short by that
// much on average. The direction-free bound needs no independence: |true| >= |mu| - |e|, and
// P(|e| > r) = exp(-r^2 / (2 s^2)), so |mu| >= D_th + s sqrt(2 ln(1/eps)) is safe for any rule.
// All distances in m.
#pragma once

namespace ecaso {

/// D_th + s sqrt(2 ln(1/eps)): the separation whose risk is at most eps whatever the direction.
/// Requires 0 < epsilon < 1, sigma_rel > 0.
double DirectionFreeDistance(double epsilon, double sigma_rel, double d_th);

/// required + s^2 / |m_hat|, capped at max(required, DirectionFreeDistance): the lean-corrected
/// requirement of a pair whose estimated offset is estimated_distance apart (>= 0).
double LeanCorrectedDistance(double required, double epsilon, double sigma_rel, double d_th,
                             double estimated_distance);

}  // namespace ecaso
