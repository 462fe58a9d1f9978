#include "chance/chance3d.h"

#include "ecaso/chance.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <boost/math/tools/toms748_solve.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace ecaso {
namespace {

using boost::math::complement;
using boost::math::normal;
using Quadrature = boost::math::quadrature::gauss_kronrod<double, 31>;

// The vertical error is integrated over its mean +- 9 sigma: the mass left out, 2.3e-19, is far
// below any epsilon a planner asks for.
constexpr double kTailSigmas = 9.0;
// Relative tolerance of each quadrature (on the integral: the integrands are positive).
constexpr double kQuadratureTolerance = 1e-10;
constexpr unsigned kQuadratureDepth = 12;
// TOMS 748 stops on a bracket 2^(1-32) ~ 5e-10 wide relative to its ends; the safe end is returned.
constexpr int kRootBits = 32;
constexpr std::uintmax_t kRootIterations = 60;
// A relative margin below p_at_zero, as in 2D, keeps the solver off a root at the origin.
constexpr double kRootMargin = 1e-12;
// Risks are compared by their logarithms (the risk is log-concave along a ray); a floor keeps
// log finite where the risk underflows.
constexpr double kRiskFloor = 1e-300;

void Require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("chance3d: ") + what);
}

void CheckSigma(RelativeSigma3 sigma) {
  Require(std::isfinite(sigma.horizontal) && sigma.horizontal > 0.0, "sigma.horizontal must be finite and > 0");
  Require(std::isfinite(sigma.vertical) && sigma.vertical > 0.0, "sigma.vertical must be finite and > 0");
}

void CheckEpsilon(double epsilon) {
  Require(std::isfinite(epsilon) && epsilon > 0.0 && epsilon < 1.0, "epsilon must be in (0, 1)");
}

void CheckRadius(double d_th) { Require(std::isfinite(d_th) && d_th > 0.0, "d_th must be finite and > 0"); }

void CheckMinima(CylinderMinima minima) {
  Require(std::isfinite(minima.horizontal) && minima.horizontal > 0.0, "minima.horizontal must be finite and > 0");
  Require(std::isfinite(minima.vertical) && minima.vertical > 0.0, "minima.vertical must be finite and > 0");
}

void CheckOffset(double value, const char* what) { Require(std::isfinite(value), what); }

// Integral of f over [a, b], split at the breakpoints inside it (where the integrand bends
// sharply). Boost's adaptive Gauss-Kronrod measures its tolerance against each call's own
// integral, so a near-empty piece (the sphere's pole) would chase rounding noise to the depth
// limit: each piece is first integrated once, and only a piece whose error estimate exceeds its
// share of the whole's tolerance is refined, with that tolerance scaled to the whole.
template <class F>
double Integrate(F f, double a, double b, std::vector<double> breaks) {
  breaks.push_back(a);
  breaks.push_back(b);
  std::sort(breaks.begin(), breaks.end());
  struct Piece {
    double from, to, value, error;
  };
  std::vector<Piece> pieces;
  double whole = 0.0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double from = std::max(a, breaks[i]), to = std::min(b, breaks[i + 1]);
    if (!(to > from)) continue;
    Piece piece{from, to, 0.0, 0.0};
    piece.value = Quadrature::integrate(f, from, to, 0, 0.0, &piece.error);
    whole += std::abs(piece.value);
    pieces.push_back(piece);
  }
  const double allowed = kQuadratureTolerance * whole / static_cast<double>(std::max<std::size_t>(pieces.size(), 1));
  double total = 0.0;
  for (const Piece& piece : pieces) {
    if (piece.error <= allowed || piece.value == 0.0) {
      total += piece.value;
      continue;
    }
    const double tolerance = allowed / std::abs(piece.value);
    total += Quadrature::integrate(f, piece.from, piece.to, kQuadratureDepth, tolerance);
  }
  return total;
}

double SphereProbability(double d_h, double d_v, RelativeSigma3 sigma, double d_th) {
  d_h = std::abs(d_h);
  d_v = std::abs(d_v);
  const double lo = std::max(-d_th, d_v - kTailSigmas * sigma.vertical);
  const double hi = std::min(d_th, d_v + kTailSigmas * sigma.vertical);
  if (!(lo < hi)) return 0.0;
  const double s_v = sigma.vertical, s_h = sigma.horizontal;
  auto integrand = [&](double z) {
    const double t = (z - d_v) / s_v;
    const double density = std::exp(-0.5 * t * t) / (s_v * std::sqrt(2.0 * std::numbers::pi));
    const double radius = std::sqrt(std::max(0.0, (d_th - z) * (d_th + z)));
    return density * CollisionProbability(d_h, s_h, radius);
  };
  std::vector<double> breaks;
  if (d_h < d_th) {
    const double edge = std::sqrt((d_th - d_h) * (d_th + d_h));
    breaks.push_back(edge);
    breaks.push_back(-edge);
  }
  return Integrate(integrand, lo, hi, breaks);
}

// P(|d_v + e_z| < V), written with upper tails so that far gaps keep their relative precision.
double VerticalProbability(double d_v, double s_v, double v) {
  d_v = std::abs(d_v);
  const normal standard;
  return boost::math::cdf(complement(standard, (d_v - v) / s_v)) - boost::math::cdf(complement(standard, (d_v + v) / s_v));
}

double LogRisk(double p) { return std::log(std::max(p, kRiskFloor)); }

// The least x in [0, hi] with risk(x) <= target, risk decreasing from risk(0) > target.
// Returns the safe end of TOMS 748's final bracket; widens hi if rounding left risk(hi) above target.
template <class Risk>
double DecreasingRoot(Risk risk, double target, double hi) {
  const double log_target = std::log(target);
  auto f = [&](double x) { return LogRisk(risk(x)) - log_target; };
  double f_hi = f(hi);
  for (int i = 0; i < 8 && f_hi > 0.0; ++i) {
    hi *= 2.0;
    f_hi = f(hi);
  }
  if (f_hi > 0.0) throw std::runtime_error("chance3d: no bracket for the safety distance");
  const double f_lo = f(0.0);
  if (f_hi == 0.0) return hi;
  std::uintmax_t iterations = kRootIterations;
  const auto bracket = boost::math::tools::toms748_solve(f, 0.0, hi, f_lo, f_hi,
                                                         boost::math::tools::eps_tolerance<double>(kRootBits), iterations);
  return bracket.second;
}

// P(|e| <= r) <= P(s_max chi_3 <= r) for every r, so this r holds the tail at epsilon from above.
double ChiThreeRadius(double epsilon, double s) {
  return s * std::sqrt(boost::math::quantile(complement(boost::math::chi_squared(3.0), epsilon)));
}

SafetyDistance3 SphereRoot(double epsilon, RelativeSigma3 sigma, double d_th, double cos_e, double sin_e,
                           double p_at_zero) {
  SafetyDistance3 out;
  out.p_at_zero = p_at_zero;
  if (!(epsilon < p_at_zero * (1.0 - kRootMargin))) return out;
  // Collision needs |e| >= |mu| - d_th, so d_th plus the chi-3 bound on the error's length holds epsilon.
  const double hi = d_th + ChiThreeRadius(epsilon, std::max(sigma.horizontal, sigma.vertical));
  auto risk = [&](double r) { return SphereProbability(r * cos_e, r * sin_e, sigma, d_th); };
  out.distance = DecreasingRoot(risk, epsilon, hi);
  out.has_root = true;
  return out;
}

// The largest at(k) over the error scales k in (0, 1], and that k. Each distance rises from its
// minimum as k leaves 0 and, once epsilon nears the risk with the offset zero, drops to 0: one
// hump, which a grid brackets and Brent's method polishes.
template <class At>
SphereScaleCover LargestOverScales(At at) {
  constexpr int kGrid = 12;
  std::array<double, kGrid + 1> value{};
  int best = kGrid;
  for (int i = kGrid; i >= 1; --i) {
    value[i] = at(static_cast<double>(i) / kGrid);
    if (value[i] > value[best]) best = i;
  }
  SphereScaleCover out{value[best], static_cast<double>(best) / kGrid};
  std::uintmax_t iterations = 40;
  const double lo = static_cast<double>(best - 1) / kGrid, hi = static_cast<double>(std::min(best + 1, kGrid)) / kGrid;
  const auto [k, negated] =
      boost::math::tools::brent_find_minima([&](double s) { return -at(s); }, std::max(lo, 1e-3), hi, 20, iterations);
  // The grid's best stays where Brent's method finds no more (at k = 1 it is the value at sigma exactly).
  if (-negated > out.distance) out = SphereScaleCover{-negated, k};
  return out;
}

double NodeElevation(int j, int nodes) { return std::numbers::pi / 2.0 * j / (nodes - 1); }

// The largest distance over the elevations: the interpolant's largest on a fine grid, then, where
// that lies inside (0, pi/2), Brent's method on the exact roots between its grid neighbours.
SphereWorstDirection WorstDirection(double epsilon, RelativeSigma3 sigma, double d_th, double p_at_zero,
                                    const SphereSafetyTable& table) {
  SphereWorstDirection worst;
  worst.safety.p_at_zero = p_at_zero;
  worst.safety.has_root = table.has_root();
  if (!worst.safety.has_root) return worst;
  constexpr int kGrid = 256;
  int best = 0;
  double best_value = table.At(0.0);
  for (int i = 1; i <= kGrid; ++i) {
    const double value = table.At(NodeElevation(i, kGrid + 1));
    if (value > best_value) {
      best_value = value;
      best = i;
    }
  }
  auto exact = [&](double e) { return SphereRoot(epsilon, sigma, d_th, std::cos(e), std::sin(e), p_at_zero).distance; };
  // Where no grid point exceeds both ends by more than the roots' own precision (equal sigmas: the
  // distance is the same in every direction), the larger end is the answer.
  const double ends = std::max(table.At(0.0), table.At(std::numbers::pi / 2.0));
  if (best_value <= ends * (1.0 + 1e-9)) best = table.At(0.0) >= table.At(std::numbers::pi / 2.0) ? 0 : kGrid;
  if (best == 0 || best == kGrid) {
    best_value = table.At(NodeElevation(best, kGrid + 1));
    // The ends are nodes of the table: their values are exact roots.
    worst.elevation = NodeElevation(best, kGrid + 1);
    worst.safety.distance = best_value;
    return worst;
  }
  std::uintmax_t iterations = 40;
  const auto [elevation, value] = boost::math::tools::brent_find_minima(
      [&](double e) { return -exact(e); }, NodeElevation(best - 1, kGrid + 1), NodeElevation(best + 1, kGrid + 1), 24,
      iterations);
  worst.elevation = elevation;
  worst.safety.distance = std::max(-value, best_value);
  return worst;
}

}  // namespace

double SphereCollisionProbability(double d_h, double d_v, RelativeSigma3 sigma, double d_th) {
  CheckOffset(d_h, "d_h must be finite");
  CheckOffset(d_v, "d_v must be finite");
  CheckSigma(sigma);
  CheckRadius(d_th);
  return SphereProbability(d_h, d_v, sigma, d_th);
}

double CylinderCollisionProbability(double d_h, double d_v, RelativeSigma3 sigma, CylinderMinima minima) {
  CheckOffset(d_h, "d_h must be finite");
  CheckOffset(d_v, "d_v must be finite");
  CheckSigma(sigma);
  CheckMinima(minima);
  return CollisionProbability(std::abs(d_h), sigma.horizontal, minima.horizontal) *
         VerticalProbability(d_v, sigma.vertical, minima.vertical);
}

double ErrorLengthTail(double r, RelativeSigma3 sigma) {
  Require(std::isfinite(r) && r >= 0.0, "r must be finite and >= 0");
  CheckSigma(sigma);
  if (r == 0.0) return 1.0;
  const double s_h = sigma.horizontal, s_v = sigma.vertical;
  // Beyond |z| = r the error is outside whatever its horizontal part; inside, the horizontal part
  // must exceed sqrt(r^2 - z^2), a central Rayleigh tail.
  auto integrand = [&](double z) {
    const double density = std::exp(-0.5 * (z / s_v) * (z / s_v)) / (s_v * std::sqrt(2.0 * std::numbers::pi));
    return density * std::exp(-(r - z) * (r + z) / (2.0 * s_h * s_h));
  };
  const double hi = std::min(r, kTailSigmas * s_v);
  return 2.0 * boost::math::cdf(complement(normal(), r / s_v)) + 2.0 * Integrate(integrand, 0.0, hi, {});
}

SafetyDistance3 SphereSafetyDistance(double epsilon, RelativeSigma3 sigma, double d_th, double elevation) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckRadius(d_th);
  CheckOffset(elevation, "elevation must be finite");
  const double p_at_zero = SphereProbability(0.0, 0.0, sigma, d_th);
  return SphereRoot(epsilon, sigma, d_th, std::abs(std::cos(elevation)), std::abs(std::sin(elevation)), p_at_zero);
}

SphereWorstDirection SphereSafetyDistanceAllDirections(double epsilon, RelativeSigma3 sigma, double d_th) {
  return SphereSafetyCache().Get(epsilon, sigma, d_th).worst();
}

SphereScaleCover SphereSafetyDistanceAllScales(double epsilon, RelativeSigma3 sigma, double d_th) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckRadius(d_th);
  return LargestOverScales([&](double k) {
    return SphereSafetyTable(epsilon, RelativeSigma3{k * sigma.horizontal, k * sigma.vertical}, d_th).worst().safety.distance;
  });
}

CylinderBounds CylinderSafetyBoundsAllScales(double epsilon, RelativeSigma3 sigma, CylinderMinima minima) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckMinima(minima);
  const double horizontal = LargestOverScales([&](double k) {
    return ComputeSafetyDistance(epsilon, k * sigma.horizontal, minima.horizontal).lambda;
  }).distance;
  const double vertical = LargestOverScales([&](double k) {
    const double s_v = k * sigma.vertical;
    const double at_zero = VerticalProbability(0.0, s_v, minima.vertical);
    if (!(epsilon < at_zero * (1.0 - kRootMargin))) return 0.0;
    // P(|g + e_z| < V) < P(e_z > g - V): the gap V + s_v z_eps (upper quantile) holds epsilon.
    const double hi = std::abs(minima.vertical + s_v * boost::math::quantile(complement(normal(), epsilon)));
    return DecreasingRoot([&](double g) { return VerticalProbability(g, s_v, minima.vertical); }, epsilon, hi);
  }).distance;
  return {std::max(horizontal, minima.horizontal), std::max(vertical, minima.vertical)};
}

CylinderBounds CylinderLeanProofBounds(double epsilon, RelativeSigma3 sigma, CylinderMinima minima) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckMinima(minima);
  return {minima.horizontal + sigma.horizontal * std::sqrt(2.0 * std::log(1.0 / epsilon)),
          minima.vertical + sigma.vertical * boost::math::quantile(complement(normal(), epsilon / 2.0))};
}

double SphereLeanProofDistance(double epsilon, RelativeSigma3 sigma, double d_th) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckRadius(d_th);
  const double hi = ChiThreeRadius(epsilon, std::max(sigma.horizontal, sigma.vertical));
  auto tail = [&](double r) { return ErrorLengthTail(r, sigma); };
  return d_th + DecreasingRoot(tail, epsilon, hi);
}

SafetyDistance3 CylinderHorizontalDistance(double epsilon, RelativeSigma3 sigma, CylinderMinima minima, double d_v) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckMinima(minima);
  CheckOffset(d_v, "d_v must be finite");
  SafetyDistance3 out;
  const double vertical = VerticalProbability(d_v, sigma.vertical, minima.vertical);
  out.p_at_zero = CollisionProbability(0.0, sigma.horizontal, minima.horizontal) * vertical;
  if (!(epsilon < out.p_at_zero * (1.0 - kRootMargin))) return out;
  const SafetyDistance lambda = ComputeSafetyDistance(epsilon / vertical, sigma.horizontal, minima.horizontal);
  out.distance = lambda.lambda;
  out.has_root = lambda.has_root;
  return out;
}

SafetyDistance3 CylinderVerticalGap(double epsilon, RelativeSigma3 sigma, CylinderMinima minima, double d_h) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckMinima(minima);
  CheckOffset(d_h, "d_h must be finite");
  SafetyDistance3 out;
  const double horizontal = CollisionProbability(std::abs(d_h), sigma.horizontal, minima.horizontal);
  out.p_at_zero = horizontal * VerticalProbability(0.0, sigma.vertical, minima.vertical);
  if (!(epsilon < out.p_at_zero * (1.0 - kRootMargin))) return out;
  const double target = epsilon / horizontal;
  // P(|d + e_z| < V) < P(e_z > V - d): the gap V + s_v z_q, z_q the upper q-quantile, holds q.
  const double z = boost::math::quantile(complement(normal(), target));
  const double hi = std::abs(minima.vertical + sigma.vertical * z);
  auto risk = [&](double gap) { return VerticalProbability(gap, sigma.vertical, minima.vertical); };
  out.distance = DecreasingRoot(risk, target, hi);
  out.has_root = true;
  return out;
}

SphereSafetyTable::SphereSafetyTable(double epsilon, RelativeSigma3 sigma, double d_th) {
  CheckEpsilon(epsilon);
  CheckSigma(sigma);
  CheckRadius(d_th);
  p_at_zero_ = SphereProbability(0.0, 0.0, sigma, d_th);
  for (int j = 0; j < kNodes; ++j) {
    // Uniform elevations are the Chebyshev points of the second kind in u = cos(2 elevation).
    const double e = NodeElevation(j, kNodes);
    u_[j] = std::cos(2.0 * e);
    distance_[j] = SphereRoot(epsilon, sigma, d_th, std::cos(e), std::sin(e), p_at_zero_).distance;
  }
  has_root_ = distance_[0] > 0.0;
  worst_ = WorstDirection(epsilon, sigma, d_th, p_at_zero_, *this);
}

double SphereSafetyTable::At(double elevation) const {
  if (!has_root_) return 0.0;
  const double u = std::cos(2.0 * elevation);
  // Barycentric interpolation on Chebyshev points of the second kind: weights (-1)^j, halved at the ends.
  double numerator = 0.0, denominator = 0.0;
  for (int j = 0; j < kNodes; ++j) {
    const double diff = u - u_[j];
    if (diff == 0.0) return distance_[j];
    double w = (j % 2 == 0) ? 1.0 : -1.0;
    if (j == 0 || j == kNodes - 1) w *= 0.5;
    numerator += w / diff * distance_[j];
    denominator += w / diff;
  }
  return numerator / denominator;
}

std::array<double, 2> SphereSafetyTable::Normal(double elevation) const {
  const double c = std::cos(elevation), s = std::sin(elevation);
  if (!has_root_) return {c, s};
  // The boundary r(e) (cos e, sin e) has the tangent r' (cos, sin) + r (-sin, cos); the normal is
  // that turned outwards. r' by a central difference of the (analytic) interpolant.
  constexpr double kStep = 1e-5;
  const double r = At(elevation);
  const double dr = (At(elevation + kStep) - At(elevation - kStep)) / (2.0 * kStep);
  const double n_h = r * c + dr * s, n_v = r * s - dr * c;
  const double length = std::hypot(n_h, n_v);
  return {n_h / length, n_v / length};
}

const SphereSafetyTable& SphereSafetyCache::Get(double epsilon, RelativeSigma3 sigma, double d_th) {
  const auto key = std::make_tuple(epsilon, sigma.horizontal, sigma.vertical, d_th);
  auto it = cache_.find(key);
  if (it == cache_.end()) it = cache_.emplace(key, SphereSafetyTable(epsilon, sigma, d_th)).first;
  return it->second;
}

const CylinderBounds& SphereSafetyCache::CylinderAllScales(double epsilon, RelativeSigma3 sigma, CylinderMinima minima) {
  const auto key = std::make_tuple(epsilon, sigma.horizontal, sigma.vertical, minima.horizontal, minima.vertical);
  auto it = cylinders_.find(key);
  if (it == cylinders_.end()) it = cylinders_.emplace(key, CylinderSafetyBoundsAllScales(epsilon, sigma, minima)).first;
  return it->second;
}

const SphereScaleCover& SphereSafetyCache::AllScales(double epsilon, RelativeSigma3 sigma, double d_th) {
  const auto key = std::make_tuple(epsilon, sigma.horizontal, sigma.vertical, d_th);
  auto it = scales_.find(key);
  if (it == scales_.end()) it = scales_.emplace(key, SphereSafetyDistanceAllScales(epsilon, sigma, d_th)).first;
  return it->second;
}

}  // namespace ecaso
