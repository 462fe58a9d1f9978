// The keep-out rule (docs/method.md, "Obstacles"): the chance constraint of each UAV against each
// obstacle near it, as half-planes of the step problem.
//
// The truth is the estimate plus an error e ~ N(0, sigma^2 I) that stays with the UAV over the
// step, since the truth and the estimate move by the same commanded velocity. A half-plane
// H = {x : n . (x - q) >= m} that holds the estimate's whole segment with m = r + buffer +
// z sigma holds the true body out of {n . (x - q) <= buffer} with probability 1 - Phi(-z), and
// the segment stays in H because H is convex (no tunnelling).
// - A convex obstacle lies wholly behind the half-plane through its point q nearest the estimate:
//   one row, z = Phi^-1(1 - eps).
// - A non-convex one: a body that reaches it first crosses its boundary, so one row per nearby
//   edge (and its nearest point), with eps split evenly over the m distinct rows (Bonferroni).
// A UAV that starts closer than its margin already moves away at kEscapeShare of its top speed
// until the margin holds; one whose estimate is inside a keep-out region leaves it by the
// shortest way (the escape rule).
// In 3D each obstacle is a prism (Apply3): a UAV keeps its horizontal rows, or one vertical row
// over the top (or under the bottom) by r + buffer + Phi^-1(1 - eps) sigma_vertical once its start
// is beyond it; either set is convex, so the whole linear step keeps it.
#pragma once

#include "airspace/obstacle_map.h"
#include "ecaso/planner.h"

#include <limits>
#include <vector>

namespace ecaso::internal {

/// The share of v_max at which a UAV inside its margin, or inside a keep-out region, moves out
/// along the row's normal: fast enough to leave within a few steps, and leaving the rest of the
/// speed polygon for the pair rows.
inline constexpr double kEscapeShare = 0.5;
/// Features farther than this many sigma beyond the reach are not queried: the chance that the
/// error alone carries the body there is below Phi(-6) = 1e-9.
inline constexpr double kQuerySigmas = 6.0;

struct KeepOutUav {
  Vec2 position = Vec2::Zero();  ///< estimate, m
  double sigma = 0.0;            ///< the plan's per-axis sigma, m
  double radius = 0.0;           ///< m
  double v_max = 0.0;            ///< m/s
};

/// A UAV of a 3D step (Apply3).
struct KeepOut3Uav {
  KeepOutUav plane;              ///< its horizontal part, as in 2D
  double z = 0.0;                ///< estimated altitude, m
  double sigma_vertical = 0.0;   ///< the plan's altitude sigma, m
  Vec2 goal = Vec2::Zero();      ///< the step's horizontal goal (target or route vertex), m
  Vec2 straight_end = Vec2::Zero();  ///< where its straight velocity ends the step, m
  double straight_end_z = 0.0;       ///< m
  double climb_low = 0.0;        ///< its climb rates this step (VerticalLimitsOf), m/s
  double climb_high = 0.0;
  AltitudeBand band{};           ///< the floor and ceiling
};

struct KeepOutOutcome {
  int rows = 0;           ///< rows appended
  bool pushed = false;    ///< a row asks it to move away (its start is inside a margin)
  bool escaping = false;  ///< its estimate is inside an obstacle's keep-out region
  Vec2 escape_direction = Vec2::Zero();  ///< unit, the shortest way out, when escaping
  /// 3D: the altitude it should climb or descend to, over or under a prism across its way that
  /// the band leaves room to pass (or out of one it is inside); NaN: none.
  double climb_to = std::numeric_limits<double>::quiet_NaN();
};

class KeepOutRule {
 public:
  explicit KeepOutRule(double epsilon) : epsilon_(epsilon) {}

  /// The obstacles changed: the largest buffer sets how far Apply looks.
  void Reset(const ObstacleMap& map);

  /// Appends the rows of UAV `index` (of problem.uavs) to problem.obstacle_rows; with `faces`,
  /// a convex polygon's faces too (miqp's disjunction).
  KeepOutOutcome Apply(const ObstacleMap& map, int index, const KeepOutUav& uav, double tau, bool faces,
                       StepProblem& problem);

  /// The same against prisms in 3D (docs/method.md, "Prisms in 3D"): per prism near it, its
  /// horizontal rows as Apply's, or a vertical row (normal_z +-1) when its start is over the top
  /// or under the bottom by the vertical margin and that row asks less change of its straight
  /// step; a prism across its way to `goal` that the band leaves room over or under sets
  /// climb_to.
  KeepOutOutcome Apply3(const ObstacleMap& map, int index, const KeepOut3Uav& uav, double tau, StepProblem& problem);

  /// A mission budget's step epsilon: the quantiles follow it.
  void SetEpsilon(double epsilon) {
    if (epsilon != epsilon_) quantiles_.clear();
    epsilon_ = epsilon;
  }

  /// Phi^-1(1 - eps / m), cached per m.
  double Quantile(int m);

 private:
  void AddRow(int index, int obstacle, const Vec2& normal, double offset, const KeepOutUav& uav, double tau,
              StepProblem& problem, KeepOutOutcome& outcome) const;
  /// Obstacle k's horizontal rows (nearby_[first, last) its features), as Apply's without faces.
  void HorizontalRows(const ObstacleMap& map, int index, int k, std::size_t first, std::size_t last, const KeepOutUav& uav,
                      double tau, StepProblem& problem, KeepOutOutcome& outcome);
  Vec2 OutwardNormal(const ObstacleMap& map, int obstacle, const Vec2& p, const Vec2& nearest) const;

  double epsilon_;
  double largest_buffer_ = 0.0;
  std::vector<double> quantiles_;  // [m - 1], filled on demand
  std::vector<ObstacleMap::Nearby> nearby_;
  std::vector<Vec2> distinct_;
  StepProblem horizontal_;  // Apply3's scratch: one prism's horizontal rows
};

}  // namespace ecaso::internal
