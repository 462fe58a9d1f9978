// Pairwise collision probability and safety distances in 3D (docs/method.md, "3D chance constraint").
//
// The relative position error of a pair is N(0, diag(s_h^2, s_h^2, s_v^2)): horizontal per-axis
// sigma s_h, vertical s_v, each the root of the two UAVs' variances added. Its squared length is
// not a noncentral chi-square unless s_h = s_v, so the 2D Rice formula does not carry over:
//  - sphere of radius D: P = integral over the vertical error of the 2D (Marcum Q1) probability
//    of the disc of radius sqrt(D^2 - z^2), by adaptive Gauss-Kronrod (Boost.Math);
//  - cylinder (horizontal minimum H, vertical minimum V): the horizontal and vertical errors are
//    independent, so P = P_disc(H) * P(|z| < V), in closed form.
// The offset of the means is (d_h, d_v): horizontal distance and vertical offset. Every risk falls
// monotonically along any ray from the origin (a convex volume convolved with a Gaussian is
// log-concave and symmetric), so each safety distance is a single root, found by TOMS 748 on the
// log of the risk. A safety distance without a root (epsilon at or above the risk with the
// offset zero) is 0, has_root false, as lambda is in 2D. All distances in m, angles in rad.
// Every function throws std::invalid_argument naming the parameter when an input is not finite,
// a sigma or a minimum is not positive, or epsilon is not in (0, 1).
#pragma once

#include <array>
#include <map>
#include <tuple>

namespace ecaso {

/// Relative per-axis sigmas of a pair, m.
struct RelativeSigma3 {
  double horizontal = 0.0;
  double vertical = 0.0;
};

/// Sphere of radius D (the paper's D_th carried into 3D), or cylinder: in conflict only when
/// inside both the horizontal and the vertical minimum.
struct CylinderMinima {
  double horizontal = 0.0;
  double vertical = 0.0;
};

/// P(|mu + e| <= d_th), mu = (d_h, 0, d_v).
double SphereCollisionProbability(double d_h, double d_v, RelativeSigma3 sigma, double d_th);

/// P(horizontal distance < H and |vertical offset| < V) = P_disc(H; d_h, s_h) * P(|d_v + e_z| < V).
double CylinderCollisionProbability(double d_h, double d_v, RelativeSigma3 sigma, CylinderMinima minima);

/// P(|e| > r): the tail of the error's length (a generalized chi law; chi with 3 dof times s when
/// the sigmas are equal).
double ErrorLengthTail(double r, RelativeSigma3 sigma);

struct SafetyDistance3 {
  double distance = 0.0;   ///< least separation with risk <= epsilon, m; 0 without a root
  double p_at_zero = 0.0;  ///< risk with that separation 0 (the other coordinate as given)
  bool has_root = false;   ///< false when epsilon >= p_at_zero: any separation holds epsilon
};

/// Sphere: the least |mu| along the direction at `elevation` above the horizontal plane (the
/// offset (r cos(elevation), r sin(elevation))) with risk <= epsilon. Even in elevation and
/// symmetric about pi/2: only |sin| and |cos| matter. Costs tens of quadratures: see
/// SphereSafetyTable for repeated use.
SafetyDistance3 SphereSafetyDistance(double epsilon, RelativeSigma3 sigma, double d_th, double elevation);

/// Sphere, direction-free: the largest SphereSafetyDistance over all elevations, and where it is.
/// Any offset at least this long holds epsilon whatever its direction, for a mean that does not
/// depend on the error.
struct SphereWorstDirection {
  SafetyDistance3 safety;
  double elevation = 0.0;  ///< in [0, pi/2]
};
SphereWorstDirection SphereSafetyDistanceAllDirections(double epsilon, RelativeSigma3 sigma, double d_th);

/// Sphere, over every smaller error scale: the largest SphereSafetyDistanceAllDirections at the
/// sigmas k * sigma (both scaled) for k in (0, 1], and that k. A planner flying on a filter's
/// estimate meets an error far smaller than the sigma it is given; above the risk with the means
/// together the ball at sigma has no root, but a smaller error's ball does. Never below the ball
/// at sigma; d_th as k goes to 0. Found by a grid over k and Brent's method around its largest.
struct SphereScaleCover {
  double distance = 0.0;  ///< m; 0 only when no scale has a root
  double scale = 1.0;     ///< the maximising k in (0, 1]
};
SphereScaleCover SphereSafetyDistanceAllScales(double epsilon, RelativeSigma3 sigma, double d_th);

/// Sphere, lean-proof: d_th + r_eps with P(|e| > r_eps) = epsilon. Collision needs |e| >= |mu| - d_th,
/// so this holds epsilon for any direction and any rule that chooses the mean from the estimate
/// (the 3D form of the 2D direction-free D_th + s sqrt(2 ln(1/eps))). Always has a root.
double SphereLeanProofDistance(double epsilon, RelativeSigma3 sigma, double d_th);

/// Cylinder: the least horizontal distance with risk <= epsilon at vertical offset d_v (the 2D
/// lambda of H and s_h at epsilon / P(|d_v + e_z| < V)). No root where the vertical gap alone
/// holds epsilon.
SafetyDistance3 CylinderHorizontalDistance(double epsilon, RelativeSigma3 sigma, CylinderMinima minima, double d_v);

/// Cylinder: the least vertical gap |d_v| with risk <= epsilon at horizontal distance d_h. No
/// root where the horizontal distance alone holds epsilon.
SafetyDistance3 CylinderVerticalGap(double epsilon, RelativeSigma3 sigma, CylinderMinima minima, double d_h);

/// Cylinder, whatever the other coordinate: the bounds of a cylinder about the origin that contains
/// the unsafe set {P_h P_v > epsilon}. `horizontal` R_h solves P_h(R_h) = epsilon (the 2D lambda of
/// H and s_h: the vertical factor at its largest, 1) and `vertical` R_v solves P_v(R_v) = epsilon,
/// P_v(g) = P(|g + e_z| < V); P > epsilon needs both factors above epsilon, so every offset with
/// |d_h| >= R_h or |d_v| >= R_v holds epsilon. Each is the largest over every error scale k sigma,
/// k in (0, 1] (as SphereSafetyDistanceAllScales), and never below its minimum.
struct CylinderBounds {
  double horizontal = 0.0;  ///< m
  double vertical = 0.0;    ///< m
};
CylinderBounds CylinderSafetyBoundsAllScales(double epsilon, RelativeSigma3 sigma, CylinderMinima minima);

/// Cylinder, lean-proof: H + s_h sqrt(2 ln(1/eps)) and V + s_v Phi^-1(1 - eps/2). A conflict needs
/// |e_h| >= |d_h| - H (a Rayleigh tail) and |e_z| >= |d_v| - V, so an offset beyond either bound
/// holds epsilon whatever rule chose it from the estimate.
CylinderBounds CylinderLeanProofBounds(double epsilon, RelativeSigma3 sigma, CylinderMinima minima);

/// SphereSafetyDistance tabulated over the elevation for one (epsilon, sigma, d_th): exact roots at
/// kNodes Chebyshev nodes in u = cos(2 elevation) (the distance is a smooth even function of it,
/// and the nodes are uniform in elevation), interpolated by the barycentric formula. Within 1e-8
/// relative of the direct root for s_v / s_h from 0.5 to 4. Building costs kNodes roots and the
/// worst direction (bench/chance3d_bench.cpp); At() costs tens of ns.
class SphereSafetyTable {
 public:
  static constexpr int kNodes = 33;
  SphereSafetyTable(double epsilon, RelativeSigma3 sigma, double d_th);
  /// Interpolated SphereSafetyDistance(...).distance at `elevation`; 0 without a root.
  double At(double elevation) const;
  /// Unit outward normal (n_h, n_v) of the unsafe body {risk > epsilon} at its boundary point
  /// At(elevation) * (cos, sin)(elevation); n_h lies along the horizontal offset. The body is convex
  /// (the risk is log-concave), so the half-space n . mu >= n . boundary holds epsilon everywhere:
  /// the separating plane of a 3D planner. Radial, (cos, sin)(elevation), without a root.
  std::array<double, 2> Normal(double elevation) const;
  bool has_root() const { return has_root_; }
  double p_at_zero() const { return p_at_zero_; }
  /// SphereSafetyDistanceAllDirections, computed once at construction.
  const SphereWorstDirection& worst() const { return worst_; }

 private:
  std::array<double, kNodes> u_{};
  std::array<double, kNodes> distance_{};
  bool has_root_ = false;
  double p_at_zero_ = 0.0;
  SphereWorstDirection worst_;
};

/// Memoises SphereSafetyTable per (epsilon, s_h, s_v, d_th). Not thread-safe: one per mission.
class SphereSafetyCache {
 public:
  const SphereSafetyTable& Get(double epsilon, RelativeSigma3 sigma, double d_th);
  /// SphereSafetyDistanceAllScales, memoised.
  const SphereScaleCover& AllScales(double epsilon, RelativeSigma3 sigma, double d_th);
  /// CylinderSafetyBoundsAllScales, memoised.
  const CylinderBounds& CylinderAllScales(double epsilon, RelativeSigma3 sigma, CylinderMinima minima);

 private:
  std::map<std::tuple<double, double, double, double>, SphereSafetyTable> cache_;
  std::map<std::tuple<double, double, double, double>, SphereScaleCover> scales_;
  std::map<std::tuple<double, double, double, double, double>, CylinderBounds> cylinders_;
};

}  // namespace ecaso
