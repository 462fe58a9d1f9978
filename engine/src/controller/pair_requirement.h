// A pair's required separation: the paper's lambda, and the rules that raise it (docs/method.md,
// "Rules": single fix, young filter; "Direction lean").
#pragma once

#include "ecaso/chance.h"
#include "ecaso/controller.h"
#include "controller/rules.h"
#include "chance/chance3d.h"

#include <Eigen/Core>

#include <map>
#include <optional>
#include <tuple>
#include <utility>

namespace ecaso::internal {

/// The young-filter rule's trigger: a filter that has averaged at most this many fixes (its
/// error at least half the GPS's).
inline constexpr double kYoungFilterFixes = 4.0;

/// What the requirement rules know of one UAV this step.
struct UavUncertainty {
  double sigma = 0.0;        ///< the plan's per-axis sigma, m
  double radius = 0.0;       ///< m
  bool single_fix = true;    ///< the estimate is no better than one GPS fix (P = sigma_gps^2)
  bool young_filter = true;  ///< the estimate is no better than kYoungFilterFixes averaged fixes
};

/// Classifies an estimate by the larger variance of its 2x2 position covariance (m^2) against
/// the GPS's sigma (m).
UavUncertainty UncertaintyOf(const Eigen::Matrix2d& position_covariance, double gps_sigma, double plan_sigma,
                             double radius);

struct PairRequirement {
  double required = 0.0;  ///< m
  double lambda = 0.0;    ///< m
  double sigma = 0.0;     ///< relative per-axis sigma, m
  RequirementSource source = RequirementSource::kLambda;  ///< the last rule that raised `required`
  bool single_fix = false;    ///< the single-fix rule raised it
  bool young_filter = false;  ///< the young-filter rule raised it
  /// The cylinder form (Of3 with ControllerSettings::separation): `required` is R_h, this R_v, m.
  double required_vertical = 0.0;
};

class PairRequirements {
 public:
  PairRequirements(const ControllerSettings& settings, const RuleSet& rules);

  /// The required planned separation of a pair whose estimates are `estimated_distance` apart, m.
  PairRequirement Of(const UavUncertainty& a, const UavUncertainty& b, double estimated_distance);
  /// An upper bound of Of(a, x, .).required over every partner x of radius <= largest_radius and
  /// sigma <= largest_sigma: the direction-free distance bounds lambda (the Rayleigh tail bounds
  /// the Rice law), and the fixed-margin requirement is exact.
  double Bound(const UavUncertainty& a, double largest_radius, double largest_sigma) const;
  /// A 3D pair (docs/method.md, "qp in 3D"): `required` is the radius R of a ball about the
  /// origin that contains the pair's unsafe set {risk > epsilon} under the sphere of radius D_th,
  /// so every plane tangent to it keeps epsilon: the direction-free worst of the sphere's safety
  /// distances over every error scale up to sigma (SphereSafetyDistanceAllScales: the filter's
  /// error is smaller than sigma); while an estimate rests on one fix the
  /// lean-proof ball (SphereLeanProofDistance, single_fix), and while a filter is young at least
  /// D_th + Phi^-1(1 - eps) max(s_h, s_v), which bounds a whole chord's risk beyond any plane
  /// (young_filter). `lambda` is the worst direction's distance, `sigma` the horizontal s_h.
  /// `sigma_vertical_*` are the UAVs' vertical sigmas, m.
  /// Under the cylinder form (ControllerSettings::separation, docs/method.md, "Cylinder
  /// separation") `required` and `required_vertical` are the bounds R_h, R_v of a cylinder that
  /// contains the unsafe set (CylinderSafetyBoundsAllScales), raised by the same two rules in
  /// their cylinder forms: CylinderLeanProofBounds (single_fix), and H + Phi^-1(1 - eps) s_h,
  /// V + Phi^-1(1 - eps) s_v (young_filter).
  PairRequirement Of3(const UavUncertainty& a, const UavUncertainty& b, double sigma_vertical_a, double sigma_vertical_b);
  /// An upper bound of Of3(a, x, ...).required over every partner of radius <= largest_radius and
  /// sigmas <= the largest: the lean-proof ball of the largest sigmas (it bounds each of the above).
  double Bound3(const UavUncertainty& a, double sigma_vertical, double largest_radius, double largest_sigma,
                double largest_sigma_vertical);
  /// The cylinder form's: an upper bound of Of3(a, x, ...)'s `required` and `required_vertical`
  /// over every partner of sigmas <= the largest (the lean-proof bounds of the largest sigmas).
  CylinderBounds BoundCylinder(const UavUncertainty& a, double sigma_vertical, double largest_sigma,
                               double largest_sigma_vertical) const;
  bool cylinder() const { return cylinder_.has_value(); }
  /// lambda of a pair of relative sigma `sigma_rel` and bodies `d_th`, m.
  double Lambda(double sigma_rel, double d_th) { return cache_.Get(epsilon_, sigma_rel, d_th).lambda; }
  /// Phi^-1(1 - epsilon).
  double quantile() const { return quantile_; }
  /// A mission budget's step epsilon (docs/method.md, "Mission budget").
  void SetEpsilon(double epsilon);
  double epsilon() const { return epsilon_; }

 private:
  PlannerSettings planner_;
  double epsilon_ = 0.01;
  SafetyDistanceCache cache_;
  SphereSafetyCache sphere_cache_;  // 3D only
  // (epsilon, s_h, s_v, d_th) -> SphereLeanProofDistance: a budget changes epsilon between steps.
  std::map<std::tuple<double, double, double, double>, double> lean_proof_;
  double LeanProof(RelativeSigma3 sigma, double d_th);
  PairRequirement OfCylinder(const UavUncertainty& a, const UavUncertainty& b, RelativeSigma3 sigma);
  double quantile_ = 0.0;
  std::optional<CylinderMinima> cylinder_;  // 3D, the cylinder form
  bool single_fix_rule_ = false;
  bool young_filter_rule_ = false;
};

}  // namespace ecaso::internal
