#include "ecaso/chance.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/non_central_chi_squared.hpp>

#include <cmath>

namespace ecaso {
namespace {

using boost::math::non_central_chi_squared;

// Degrees of freedom of the law that each formula claims |z|^2 / s^2 follows.
double DegreesOfFreedom(ChanceFormula formula) { return formula == ChanceFormula::kPaperQ2 ? 4.0 : 2.0; }

double ProbabilityWithinDisc(double dof, double mean_distance, double sigma_rel, double d_th) {
  const double x = (d_th * d_th) / (sigma_rel * sigma_rel);
  const double noncentrality = (mean_distance * mean_distance) / (sigma_rel * sigma_rel);
  if (noncentrality <= 0.0) return boost::math::cdf(boost::math::chi_squared(dof), x);
  return boost::math::cdf(non_central_chi_squared(dof, noncentrality), x);
}

}  // namespace

double CollisionProbability(double mean_distance, double sigma_rel, double d_th, ChanceFormula formula) {
  return ProbabilityWithinDisc(DegreesOfFreedom(formula), mean_distance, sigma_rel, d_th);
}

double CollisionProbability(double mean_distance, double sigma_rel, double d_th) {
  return CollisionProbability(mean_distance, sigma_rel, d_th, ChanceFormula::kCorrectQ1);
}

double CollisionProbabilityPaperQ2(double mean_distance, double sigma_rel, double d_th) {
  return CollisionProbability(mean_distance, sigma_rel, d_th, ChanceFormula::kPaperQ2);
}

SafetyDistance ComputeSafetyDistance(double epsilon, double sigma_rel, double d_th, ChanceFormula formula) {
  SafetyDistance out;
  out.sigma_rel = sigma_rel;
  const double dof = DegreesOfFreedom(formula);
  out.p_at_zero = ProbabilityWithinDisc(dof, 0.0, sigma_rel, d_th);
  // The risk falls monotonically as the means separate, so a root exists only below p_at_zero;
  // Boost throws otherwise. A tiny relative margin keeps us off the root finder's degenerate edge.
  if (!(epsilon < out.p_at_zero * (1.0 - 1e-12))) return out;
  const double x = (d_th * d_th) / (sigma_rel * sigma_rel);
  const double noncentrality = non_central_chi_squared::find_non_centrality(dof, x, epsilon);
  out.lambda = sigma_rel * std::sqrt(noncentrality);
  out.has_root = true;
  return out;
}

const SafetyDistance& SafetyDistanceCache::Get(double epsilon, double sigma_rel, double d_th) {
  const auto key = std::make_tuple(epsilon, sigma_rel, d_th);
  auto it = cache_.find(key);
  if (it == cache_.end()) it = cache_.emplace(key, ComputeSafetyDistance(epsilon, sigma_rel, d_th, formula_)).first;
  return it->second;
}

}  // namespace ecaso
