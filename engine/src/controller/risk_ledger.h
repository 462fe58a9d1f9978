// The risk ledger (docs/method.md, "Risk ledger"): each step, for every pair of cooperative UAVs,
// every UAV and obstacle, and every UAV and non-cooperative track, an upper bound on the
// probability, given the controller's estimates, that the two touch within the step. Summed over
// a mission, its mean over noise draws bounds the probability of any contact (Boole).
#pragma once

#include <optional>

#include "airspace/obstacle_map.h"
#include "ecaso/controller.h"
#include "step/spatial_grid.h"

#include <Eigen/Core>

#include <vector>

namespace ecaso::internal {

/// Bound of the events beyond the ledger's range: each is farther than this many sigmas.
inline constexpr double kLedgerRangeSigmas = 12.0;

/// P(|m(t) + e| <= d_th for some t in [0, tau]) with m(t) = offset + t w and e ~ N(0, covariance)
/// constant over the step, as it is when both fly their commands: 1 when the mean path itself
/// comes within d_th, else the tail beyond the supporting line of the convex capsule that e must
/// reach, Q((closest - d_th) / sqrt(largest eigenvalue)).
double ChordContactBound(const Vec2& offset, const Vec2& relative_velocity, double tau,
                         const Eigen::Matrix2d& covariance, double d_th);
/// The same in space (a 3D scenario's pairs): the capsule is convex in 3D too, and the relative
/// error's covariance is block-diagonal (horizontal, variance_z), so its largest eigenvalue is
/// max(lambda_max(horizontal), variance_z).
double ChordContactBound3(const Eigen::Vector3d& offset, const Eigen::Vector3d& relative_velocity, double tau,
                          const Eigen::Matrix2d& horizontal, double variance_z, double d_th);
/// The cylinder form (horizontal minimum H, vertical V): a conflict needs the horizontal offset
/// inside H and the vertical inside V at one instant, so the smaller of the two one-subspace
/// bounds holds: Q(g_h / sqrt(lambda_max(horizontal))) on the horizontal chord's least distance
/// less H, and Q(g_v / sqrt(variance_z)) on the vertical chord's least |dz| less V.
double ChordContactBoundCylinder(const Eigen::Vector3d& offset, const Eigen::Vector3d& relative_velocity, double tau,
                                 const Eigen::Matrix2d& horizontal, double variance_z, double minimum_h, double minimum_v);

/// A cooperative UAV as the ledger sees it: its estimate, the command it flies, the estimate's
/// position covariance, its body radius.
struct LedgerUav {
  Vec2 position = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  double radius = 0.0;
  bool flagged = false;  ///< the fix monitor flagged it: its events are its track's (LedgerTrack::owner)
  // 3D only (RiskLedger::Step's three_d): its altitude, climb rate and altitude variance.
  double z = 0.0;
  double velocity_z = 0.0;
  double variance_z = 0.0;
};

/// A track that flies on its own (a non-cooperative or flagged UAV): its predicted motion and
/// position covariance now and at the end of the step.
struct LedgerTrack {
  Vec2 position = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();
  Eigen::Matrix2d covariance_now = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d covariance_end = Eigen::Matrix2d::Zero();
  double radius = 0.0;
  int owner = -1;  ///< a flagged cooperative UAV's index into the ledger's UAVs; -1 for a non-cooperative one
};

class RiskLedger {
 public:
  /// The step's bounds into `risk`, and each UAV's share (the events it is in) into `per_uav`,
  /// one per entry of `uavs`. An event whose bound exceeds its per-step epsilon (pairs and
  /// tracks: `epsilon`; obstacles: `obstacle_epsilon`) is counted in risk.over_epsilon.
  /// three_d: pairs are bounded in space (ChordContactBound3); a 3D scenario has no tracks or
  /// obstacles (Validate refuses them), whose bounds are planar.
  void Step(const std::vector<LedgerUav>& uavs, const std::vector<LedgerTrack>& tracks, const ObstacleMap& obstacles,
            double tau, double epsilon, double obstacle_epsilon, StepRisk& risk, std::vector<double>& per_uav,
            bool three_d = false);
  /// 3D pairs are then bounded by ChordContactBoundCylinder with these minima.
  void SetCylinder(std::optional<SeparationMinima> minima) { cylinder_ = minima; }

 private:
  std::optional<SeparationMinima> cylinder_;
  std::vector<Vec2> points_;
  UniformGrid grid_;
  std::vector<IndexPair> pairs_;
  std::vector<int> candidates_;
};

}  // namespace ecaso::internal
