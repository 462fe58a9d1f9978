#include "controller/risk_ledger.h"

#include "step/closest_approach.h"

#include <algorithm>
#include <cmath>

namespace ecaso::internal {
namespace {

double LargestEigenvalue(const Eigen::Matrix2d& m) {
  const double mean = 0.5 * (m(0, 0) + m(1, 1));
  const double half = 0.5 * (m(0, 0) - m(1, 1));
  const double off = 0.5 * (m(0, 1) + m(1, 0));
  return mean + std::sqrt(half * half + off * off);
}

// P(N(0, 1) > x).
double UpperTail(double x) { return 0.5 * std::erfc(x / std::sqrt(2.0)); }

// P(|e| >= gap) for e ~ N(0, S) with S's largest eigenvalue s2: at most the Rayleigh tail, for a
// region at distance gap that need not be convex.
double RayleighTail(double gap, double s2) { return s2 > 0.0 ? std::exp(-gap * gap / (2.0 * s2)) : 0.0; }

// The same in 3D: P(|e| >= gap) is at most the 3-dof chi tail at gap / s,
// 2 Q(x) + sqrt(2 / pi) x exp(-x^2 / 2).
double ChiTail3(double gap, double s2) {
  if (!(s2 > 0.0)) return 0.0;
  const double x = gap / std::sqrt(s2);
  return std::min(1.0, 2.0 * UpperTail(x) + std::sqrt(2.0 / M_PI) * x * std::exp(-0.5 * x * x));
}

}  // namespace

double ChordContactBound(const Vec2& offset, const Vec2& relative_velocity, double tau,
                         const Eigen::Matrix2d& covariance, double d_th) {
  const double closest = ClosestApproachOverStep(offset, relative_velocity, Vec2::Zero(), Vec2::Zero(), tau).distance;
  const double gap = closest - d_th;
  if (!(gap > 0.0)) return 1.0;
  const double s2 = LargestEigenvalue(covariance);
  return s2 > 0.0 ? UpperTail(gap / std::sqrt(s2)) : 0.0;
}

double ChordContactBound3(const Eigen::Vector3d& offset, const Eigen::Vector3d& relative_velocity, double tau,
                          const Eigen::Matrix2d& horizontal, double variance_z, double d_th) {
  const double closest =
      ClosestApproachOverStep3(offset, relative_velocity, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), tau).distance;
  const double gap = closest - d_th;
  if (!(gap > 0.0)) return 1.0;
  const double s2 = std::max(LargestEigenvalue(horizontal), variance_z);
  return s2 > 0.0 ? UpperTail(gap / std::sqrt(s2)) : 0.0;
}

double ChordContactBoundCylinder(const Eigen::Vector3d& offset, const Eigen::Vector3d& relative_velocity, double tau,
                                 const Eigen::Matrix2d& horizontal, double variance_z, double minimum_h, double minimum_v) {
  const Vec2 offset_h(offset.x(), offset.y()), velocity_h(relative_velocity.x(), relative_velocity.y());
  const double gap_h = ClosestApproachOverStep(offset_h, velocity_h, Vec2::Zero(), Vec2::Zero(), tau).distance - minimum_h;
  const double end_z = offset.z() + relative_velocity.z() * tau;
  const double least_z = offset.z() * end_z <= 0.0 ? 0.0 : std::min(std::abs(offset.z()), std::abs(end_z));
  const double gap_v = least_z - minimum_v;
  const double s2 = LargestEigenvalue(horizontal);
  const double bound_h = !(gap_h > 0.0) ? 1.0 : s2 > 0.0 ? UpperTail(gap_h / std::sqrt(s2)) : 0.0;
  const double bound_v = !(gap_v > 0.0) ? 1.0 : variance_z > 0.0 ? UpperTail(gap_v / std::sqrt(variance_z)) : 0.0;
  return std::min(bound_h, bound_v);
}

void RiskLedger::Step(const std::vector<LedgerUav>& uavs, const std::vector<LedgerTrack>& tracks,
                      const ObstacleMap& obstacles, double tau, double epsilon, double obstacle_epsilon, StepRisk& risk,
                      std::vector<double>& per_uav, bool three_d) {
  risk = StepRisk{};
  per_uav.assign(uavs.size(), 0.0);
  const auto count = [&](double bound, double allowed) {
    if (bound > allowed * (1.0 + 1e-9)) ++risk.over_epsilon;
    if (bound >= 1.0) ++risk.certain;
  };
  const int n = static_cast<int>(uavs.size());

  // Pairs: every pair within the range exactly, the rest by one bound each.
  double fastest = 0.0, widest = 0.0, largest = 0.0;
  points_.clear();
  for (const LedgerUav& u : uavs) {
    points_.push_back(u.position);
    fastest = std::max(fastest, u.velocity.norm());
    widest = std::max(widest, u.radius);
    // The grid culls by horizontal distance, a lower bound of the 3D one; the range's sigmas
    // must then cover the vertical error too.
    largest = std::max(largest, three_d ? std::max(LargestEigenvalue(u.covariance), u.variance_z) : LargestEigenvalue(u.covariance));
  }
  if (n >= 2) {
    const double s_max = std::sqrt(2.0 * largest);
    // The cylinder's horizontal minimum replaces the bodies' sum.
    const double reach = three_d && cylinder_ ? std::max(2.0 * widest, cylinder_->horizontal) : 2.0 * widest;
    const double range = reach + 2.0 * fastest * tau + kLedgerRangeSigmas * s_max;
    std::int64_t within = 0;
    if (range > 0.0) {
      grid_.Build(points_, range);
      grid_.PairsWithin(range, pairs_);
      within = static_cast<std::int64_t>(pairs_.size());
      for (const IndexPair& p : pairs_) {
        const LedgerUav& a = uavs[static_cast<std::size_t>(p.first)];
        const LedgerUav& b = uavs[static_cast<std::size_t>(p.second)];
        if (a.flagged || b.flagged) continue;  // its track's events below
        const Eigen::Vector3d offset3(a.position.x() - b.position.x(), a.position.y() - b.position.y(), a.z - b.z);
        const Eigen::Vector3d velocity3(a.velocity.x() - b.velocity.x(), a.velocity.y() - b.velocity.y(), a.velocity_z - b.velocity_z);
        const double bound =
            three_d && cylinder_
                ? ChordContactBoundCylinder(offset3, velocity3, tau, a.covariance + b.covariance, a.variance_z + b.variance_z,
                                            cylinder_->horizontal, cylinder_->vertical)
            : three_d ? ChordContactBound3(Eigen::Vector3d(a.position.x() - b.position.x(), a.position.y() - b.position.y(), a.z - b.z),
                                         Eigen::Vector3d(a.velocity.x() - b.velocity.x(), a.velocity.y() - b.velocity.y(),
                                                         a.velocity_z - b.velocity_z),
                                         tau, a.covariance + b.covariance, a.variance_z + b.variance_z, a.radius + b.radius)
                    : ChordContactBound(a.position - b.position, a.velocity - b.velocity, tau, a.covariance + b.covariance,
                                        a.radius + b.radius);
        risk.pairs += bound;
        per_uav[static_cast<std::size_t>(p.first)] += bound;
        per_uav[static_cast<std::size_t>(p.second)] += bound;
        count(bound, epsilon);
      }
    }
    // Farther than the range: the means stay kLedgerRangeSigmas relative sigmas beyond touching.
    const std::int64_t all = static_cast<std::int64_t>(n) * (n - 1) / 2;
    risk.beyond_range += static_cast<double>(all - within) * UpperTail(kLedgerRangeSigmas);
  }

  // Tracks: their error grows over the step, so the relative error is largest at an end.
  for (const LedgerTrack& t : tracks) {
    for (int i = 0; i < n; ++i) {
      if (i == t.owner) continue;
      const LedgerUav& a = uavs[static_cast<std::size_t>(i)];
      if (a.flagged) continue;
      const double closest =
          ClosestApproachOverStep(a.position, a.velocity, t.position, t.velocity, tau).distance;
      const double gap = closest - (a.radius + t.radius);
      const double bound =
          gap > 0.0 ? std::min(1.0, RayleighTail(gap, LargestEigenvalue(a.covariance + t.covariance_now)) +
                                        RayleighTail(gap, LargestEigenvalue(a.covariance + t.covariance_end)))
                    : 1.0;
      risk.intruders += bound;
      per_uav[static_cast<std::size_t>(i)] += bound;
      if (t.owner >= 0) per_uav[static_cast<std::size_t>(t.owner)] += bound;
      count(bound, epsilon);
    }
  }

  // Obstacles: the distance from the planned path to the region grown by its buffer and the body.
  if (obstacles.empty()) return;
  for (int i = 0; i < n; ++i) {
    const LedgerUav& a = uavs[static_cast<std::size_t>(i)];
    if (a.flagged) continue;
    if (three_d) {
      // A prism: the chord's least distance to it, over and beside (ObstacleMap::PrismClearance),
      // against the 3D error of sigma^2 = max(lambda_max(P), s_z^2).
      const double s2 = std::max(LargestEigenvalue(a.covariance), a.variance_z);
      const Vec2 end = a.position + a.velocity * tau;
      const double end_z = a.z + a.velocity_z * tau;
      obstacles.Candidates(a.position, end, a.radius + kLedgerRangeSigmas * std::sqrt(s2), candidates_);
      for (const int k : candidates_) {
        const Obstacle& o = obstacles.obstacle(k);
        const double gap = obstacles.PrismClearance(k, a.position, a.z, end, end_z, PrismLow(o), PrismHigh(o), o.buffer + a.radius);
        const double bound = !(gap > 0.0)          ? 1.0
                             : s2 <= 0.0           ? 0.0
                             : obstacles.Convex(k) ? UpperTail(gap / std::sqrt(s2))
                                                   : ChiTail3(gap, s2);
        risk.obstacles += bound;
        per_uav[static_cast<std::size_t>(i)] += bound;
        count(bound, obstacle_epsilon);
      }
      risk.beyond_range += static_cast<double>(obstacles.size() - static_cast<int>(candidates_.size())) *
                           ChiTail3(kLedgerRangeSigmas, 1.0);
      continue;
    }
    const double s2 = LargestEigenvalue(a.covariance);
    const Vec2 end = a.position + a.velocity * tau;
    obstacles.Candidates(a.position, end, a.radius + kLedgerRangeSigmas * std::sqrt(s2), candidates_);
    for (const int k : candidates_) {
      const double gap = obstacles.SegmentClearance(k, a.position, end) - obstacles.obstacle(k).buffer - a.radius;
      // Convex: the region grown along the path is convex, so the tail beyond one line bounds it.
      const double bound = !(gap > 0.0)              ? 1.0
                           : s2 <= 0.0               ? 0.0
                           : obstacles.Convex(k)     ? UpperTail(gap / std::sqrt(s2))
                                                     : RayleighTail(gap, s2);
      risk.obstacles += bound;
      per_uav[static_cast<std::size_t>(i)] += bound;
      count(bound, obstacle_epsilon);
    }
    risk.beyond_range += static_cast<double>(obstacles.size() - static_cast<int>(candidates_.size())) *
                         RayleighTail(kLedgerRangeSigmas, 1.0);
  }
}

}  // namespace ecaso::internal
