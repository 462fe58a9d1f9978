#include "controller/pair_requirement.h"

#include "ecaso/direction_lean.h"

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

UavUncertainty UncertaintyOf(const Eigen::Matrix2d& position_covariance, double gps_sigma, double plan_sigma,
                             double radius) {
  const double variance = position_covariance.diagonal().maxCoeff();
  UavUncertainty u;
  u.sigma = plan_sigma;
  u.radius = radius;
  // An estimate that rests on one fix is as uncertain as the GPS itself (P0 = sigma^2).
  u.single_fix = variance >= gps_sigma * gps_sigma * (1.0 - 1e-9);
  u.young_filter = variance >= gps_sigma * gps_sigma / kYoungFilterFixes * (1.0 - 1e-9);
  return u;
}

PairRequirements::PairRequirements(const ControllerSettings& settings, const RuleSet& rules)
    : planner_(settings.planner),
      epsilon_(settings.epsilon),
      cache_(settings.planner.chance_formula),
      quantile_(boost::math::quantile(boost::math::normal(), 1.0 - settings.epsilon)),
      single_fix_rule_(On(rules, ControllerRule::kSingleFix)),
      young_filter_rule_(On(rules, ControllerRule::kYoungFilter)) {
  if (settings.dimensions == 3 && settings.separation)
    cylinder_ = CylinderMinima{settings.separation->horizontal, settings.separation->vertical};
}

void PairRequirements::SetEpsilon(double epsilon) {
  if (epsilon == epsilon_) return;
  epsilon_ = epsilon;
  quantile_ = boost::math::quantile(boost::math::normal(), 1.0 - epsilon);
}

PairRequirement PairRequirements::Of(const UavUncertainty& a, const UavUncertainty& b, double estimated_distance) {
  PairRequirement out;
  const double d_th = a.radius + b.radius;
  const double sigma_rel = std::hypot(a.sigma, b.sigma);
  out.lambda = cache_.Get(epsilon_, sigma_rel, d_th).lambda;
  out.sigma = sigma_rel;
  out.required = std::max(out.lambda, d_th);
  out.source = out.lambda >= d_th ? RequirementSource::kLambda : RequirementSource::kBodies;
  auto raise = [&](double to, RequirementSource source) {
    if (to > out.required) out.source = source;
    const bool raised = to > out.required;
    out.required = to;
    return raised;
  };
  if (planner_.method == PlannerMethod::kFixedMargin) {
    raise(d_th + planner_.margin, RequirementSource::kMargin);
    out.source = RequirementSource::kMargin;
    return out;
  }
  // Under gps the GPS sigma exceeds the filter's error by far more than the lean (the calibration
  // sweep measures that margin), so the paper's requirement is kept as it is, except while either
  // estimate rests on its first fix: its error then IS the GPS error, there is no margin, and the
  // lean is uncorrected (the single-fix rule).
  if (planner_.uncertainty == UncertaintySource::kFilter) {
    if (planner_.direction_correction == DirectionCorrection::kLean)
      raise(LeanCorrectedDistance(out.required, epsilon_, sigma_rel, d_th, estimated_distance),
            RequirementSource::kDirectionLean);
    else if (planner_.direction_correction == DirectionCorrection::kDirectionFree)
      raise(std::max(out.required, DirectionFreeDistance(epsilon_, sigma_rel, d_th)), RequirementSource::kDirectionFree);
  } else if (single_fix_rule_ && (a.single_fix || b.single_fix)) {  // gps only
    out.single_fix = raise(std::max(out.required, DirectionFreeDistance(epsilon_, sigma_rel, d_th)),
                           RequirementSource::kSingleFix);
  }
  // The young-filter rule: qp's rows keep the step's whole chord in the half-plane n.x >= R by
  // estimate, whose error is constant within the step, so the chord's risk is at most
  // Phi(-(R - D_th) / sigma_rel): 2.6 % at lambda. The GPS sigma's margin over the filter's own
  // error covers that once the filter has averaged a few fixes, but not before.
  if (young_filter_rule_ && (a.young_filter || b.young_filter))
    out.young_filter = raise(std::max(out.required, d_th + quantile_ * sigma_rel), RequirementSource::kYoungFilter);
  return out;
}

double PairRequirements::LeanProof(RelativeSigma3 sigma, double d_th) {
  const auto key = std::make_tuple(epsilon_, sigma.horizontal, sigma.vertical, d_th);
  const auto found = lean_proof_.find(key);
  if (found != lean_proof_.end()) return found->second;
  return lean_proof_.emplace(key, SphereLeanProofDistance(epsilon_, sigma, d_th)).first->second;
}

PairRequirement PairRequirements::Of3(const UavUncertainty& a, const UavUncertainty& b, double sigma_vertical_a,
                                      double sigma_vertical_b) {
  PairRequirement out;
  const double d_th = a.radius + b.radius;
  const RelativeSigma3 sigma{std::hypot(a.sigma, b.sigma), std::hypot(sigma_vertical_a, sigma_vertical_b)};
  if (cylinder_) return OfCylinder(a, b, sigma);
  // qp flies on the filter's estimate, whose error is far below sigma: R is the ball of the worst
  // error scale up to sigma (docs/method.md, "qp in 3D").
  out.lambda = sphere_cache_.AllScales(epsilon_, sigma, d_th).distance;
  out.sigma = sigma.horizontal;
  out.required = std::max(out.lambda, d_th);
  out.source = out.lambda >= d_th ? RequirementSource::kLambda : RequirementSource::kBodies;
  if (single_fix_rule_ && (a.single_fix || b.single_fix)) {
    const double to = LeanProof(sigma, d_th);
    out.single_fix = to > out.required;
    if (out.single_fix) out.required = to, out.source = RequirementSource::kSingleFix;
  }
  // Beyond a plane at distance R the error along its normal, of sigma at most max(s_h, s_v), must
  // cover R - D_th for the means' chord to touch the sphere: Phi(-(R - D_th) / max) <= eps.
  if (young_filter_rule_ && (a.young_filter || b.young_filter)) {
    const double to = d_th + quantile_ * std::max(sigma.horizontal, sigma.vertical);
    out.young_filter = to > out.required;
    if (out.young_filter) out.required = to, out.source = RequirementSource::kYoungFilter;
  }
  return out;
}

// The cylinder form of Of3: every bound is a pair (R_h, R_v), and a rule raises both, since the
// planner may keep either.
PairRequirement PairRequirements::OfCylinder(const UavUncertainty& a, const UavUncertainty& b, RelativeSigma3 sigma) {
  PairRequirement out;
  const CylinderBounds bounds = sphere_cache_.CylinderAllScales(epsilon_, sigma, *cylinder_);
  out.lambda = bounds.horizontal;
  out.sigma = sigma.horizontal;
  out.required = bounds.horizontal;
  out.required_vertical = bounds.vertical;
  out.source = bounds.horizontal > cylinder_->horizontal || bounds.vertical > cylinder_->vertical ? RequirementSource::kLambda
                                                                                                  : RequirementSource::kBodies;
  const auto raise = [&](CylinderBounds to, RequirementSource source) {
    const bool raised = to.horizontal > out.required || to.vertical > out.required_vertical;
    out.required = std::max(out.required, to.horizontal);
    out.required_vertical = std::max(out.required_vertical, to.vertical);
    if (raised) out.source = source;
    return raised;
  };
  if (single_fix_rule_ && (a.single_fix || b.single_fix))
    out.single_fix = raise(CylinderLeanProofBounds(epsilon_, sigma, *cylinder_), RequirementSource::kSingleFix);
  // Beyond a horizontal line at R_h (a level at R_v) the error along its normal must cover R_h - H
  // (R_v - V) for the means' chord to enter the cylinder.
  if (young_filter_rule_ && (a.young_filter || b.young_filter))
    out.young_filter = raise({cylinder_->horizontal + quantile_ * sigma.horizontal, cylinder_->vertical + quantile_ * sigma.vertical},
                             RequirementSource::kYoungFilter);
  return out;
}

CylinderBounds PairRequirements::BoundCylinder(const UavUncertainty& a, double sigma_vertical, double largest_sigma,
                                               double largest_sigma_vertical) const {
  const RelativeSigma3 sigma{std::hypot(a.sigma, largest_sigma), std::hypot(sigma_vertical, largest_sigma_vertical)};
  const CylinderBounds bounds = CylinderLeanProofBounds(epsilon_, sigma, *cylinder_);
  return {bounds.horizontal * (1.0 + 1e-9) + 1e-9, bounds.vertical * (1.0 + 1e-9) + 1e-9};
}

double PairRequirements::Bound3(const UavUncertainty& a, double sigma_vertical, double largest_radius, double largest_sigma,
                                double largest_sigma_vertical) {
  const double d_th = a.radius + largest_radius;
  const RelativeSigma3 sigma{std::hypot(a.sigma, largest_sigma), std::hypot(sigma_vertical, largest_sigma_vertical)};
  return std::max(d_th, LeanProof(sigma, d_th)) * (1.0 + 1e-9) + 1e-9;
}

double PairRequirements::Bound(const UavUncertainty& a, double largest_radius, double largest_sigma) const {
  const double d_th = a.radius + largest_radius;
  const double sigma_rel = std::hypot(a.sigma, largest_sigma);
  const double bound = planner_.method == PlannerMethod::kFixedMargin
                           ? d_th + planner_.margin
                           : std::max(d_th, DirectionFreeDistance(epsilon_, sigma_rel, d_th));
  return bound * (1.0 + 1e-9) + 1e-9;
}

}  // namespace ecaso::internal
