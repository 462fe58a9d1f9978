// Pairwise collision probability of two Gaussian position estimates, and the safety distance.
//
// The relative position z of two UAVs at t + tau is N(mu, s^2 I2), s^2 = sigma_k^2 + sigma_l^2.
// |z| is Rice distributed, so P(|z| <= D) = 1 - Q_1(|mu|/s, D/s): the CDF at D^2/s^2 of a
// noncentral chi-square with 2 degrees of freedom and noncentrality |mu|^2/s^2 (errata section 1).
// All distances in m.
#pragma once

#include "ecaso/scenario.h"

#include <map>
#include <tuple>

namespace ecaso {

/// P(|z| <= d_th) for |mean| = mean_distance, per-axis sigma_rel (correct, Q_1).
double CollisionProbability(double mean_distance, double sigma_rel, double d_th);

/// The paper's printed Eq. (12), 1 - Q_2: a 4-degree-of-freedom law. Under-estimates the risk;
/// exists only to reproduce the paper's figures and show that under-estimate.
double CollisionProbabilityPaperQ2(double mean_distance, double sigma_rel, double d_th);

double CollisionProbability(double mean_distance, double sigma_rel, double d_th, ChanceFormula formula);

struct SafetyDistance {
  double lambda = 0.0;     ///< mean separation at which the risk equals epsilon, m; 0 without a root
  double sigma_rel = 0.0;  ///< s, m
  double p_at_zero = 0.0;  ///< risk with both means at the same point
  bool has_root = false;   ///< false when epsilon >= p_at_zero
};

/// Eq. (17), corrected: lambda = s * sqrt(find_non_centrality(2, D^2/s^2, eps)).
/// Requires 0 < epsilon < 1, sigma_rel > 0, d_th > 0.
SafetyDistance ComputeSafetyDistance(double epsilon, double sigma_rel, double d_th,
                                     ChanceFormula formula = ChanceFormula::kCorrectQ1);

/// Memoises ComputeSafetyDistance (about 9 us a root). Not thread-safe: one per mission.
class SafetyDistanceCache {
 public:
  explicit SafetyDistanceCache(ChanceFormula formula = ChanceFormula::kCorrectQ1) : formula_(formula) {}
  const SafetyDistance& Get(double epsilon, double sigma_rel, double d_th);

 private:
  ChanceFormula formula_;
  std::map<std::tuple<double, double, double>, SafetyDistance> cache_;
};

}  // namespace ecaso
