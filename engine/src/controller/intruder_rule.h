// The intruder rule (docs/method.md, "Non-cooperative traffic"): a cooperative UAV keeps clear of
// a UAV that takes no commands, alone, under the same chance constraint.
//
// The intruder's velocity is data (its constant-velocity track), so the pair's relative motion
// d(t) = d + (v_i - v_j) t constrains v_i alone: one half-plane n . d(t) >= R at t = 0 and t = h
// (h >= tau), which holds, by linearity, at every instant between (no tunnelling), written as a
// keep-out row of UAV i (ObstacleRow, obstacle -1), which every planner keeps. The relative error
// e(t) = e_i - e_j(t) is affine in t (the intruder's velocity error grows its position error), so
// |e(t)| is largest at an end of the step, and with s^2 bounding both ends' covariance (i's plan
// variance plus the largest eigenvalue of the intruder's predicted position covariance) the
// Rayleigh tail gives P(|e(t)| > R - D_th for some t in the step) <= 2 exp(-(R - D_th)^2 / (2 s^2)):
// R = D_th + s sqrt(2 ln(2 / eps)) keeps it at eps whatever the normal.
#pragma once

#include "ecaso/planner.h"

namespace ecaso::internal {

/// The share of v_max a UAV is asked at most to move along a row's normal: past it the intruder
/// closes faster than the UAV can get away, and the row asks for the fastest escape instead.
inline constexpr double kIntruderEscapeShare = 0.9;

/// The lost_track rule: a track predicted without fixes until its position sigma (the largest
/// eigenvalue's root) passes this many times the sigma of its fixes is lost. It is no longer
/// avoided, and its next fix starts it again as a first fix.
inline constexpr double kLostTrackSigmas = 10.0;

struct IntruderUav {   ///< the cooperative side
  Vec2 position = Vec2::Zero();  ///< estimate, m
  Vec2 greedy = Vec2::Zero();    ///< its straight-line velocity this step, m/s
  double sigma = 0.0;            ///< the plan's per-axis sigma, m
  double radius = 0.0;           ///< m
  double v_max = 0.0;            ///< m/s
};

struct IntruderPrediction {  ///< the non-cooperative side, from its track
  Vec2 position = Vec2::Zero();  ///< m
  Vec2 velocity = Vec2::Zero();  ///< m/s
  double variance = 0.0;         ///< largest eigenvalue of its position covariance over the step, m^2
  double radius = 0.0;           ///< m
};

/// R = D_th + s sqrt(2 ln(2 / eps)), m.
double IntruderRequirement(double epsilon, double d_th, double sigma_rel);

/// Appends UAV `index`'s row against the intruder to problem.obstacle_rows when it can bind
/// within `horizon` (s, >= tau). Returns whether a row was added; `pushed` says that hover does
/// not meet it (Eq. 5 must be lifted).
bool AddIntruderRow(int index, const IntruderUav& uav, const IntruderPrediction& intruder, double epsilon, double tau,
                    double horizon, StepProblem& problem, bool& pushed);

}  // namespace ecaso::internal
