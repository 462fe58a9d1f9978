// What the controller's rules add to a step (docs/method.md, "Rules"), beside the public
// StepProblem: only qp acts on it, except `greedy`, which every planner uses. Internal to the
// engine, so the public problem stays the paper's; empty guidance leaves the step as stated.
#pragma once

#include "ecaso/planner.h"

#include <cstddef>
#include <limits>
#include <vector>

namespace ecaso::internal {

/// A UAV's guidance for the step; the defaults change nothing.
struct UavGuidance {
  /// The stall rule (docs/method.md, "Jams"), set for a UAV that has stopped gaining on its
  /// target: this step it may end farther from its target (Eq. 5 is lifted) ...
  bool may_retreat = false;
  /// ... and its straight-line velocity is turned by this angle, rad (anticlockwise; |turn| <
  /// pi/2), and shortened so that it still gains on the target (GreedyVelocity).
  double turn = 0.0;
  /// 3D: the plane of that turn about the straight line, rad: 0 turns level to the right, pi/2
  /// up, pi left, 3 pi/2 down (TurnedVelocity3).
  double roll = 0.0;
  /// The weight of slowing down against turning in qp's velocity change (1 = isotropic), raised
  /// for UAVs on the mission's critical path (docs/method.md, "Critical path").
  double along_track_weight = 1.0;
  /// 3D, the keep-out rule: a prism it may pass over or under blocks its way at its altitude, so
  /// its straight climb rate aims here at full rate (qp in 3D), m; NaN: its own straight line.
  double climb_to = std::numeric_limits<double>::quiet_NaN();
};

inline constexpr UavGuidance kNoUavGuidance{};

/// How far a pair that moves as one (StepGuidance::moves_as_one) may drift apart in a step, per
/// axis, m: small against D_th, and not 0, so that the QP never holds two opposite rows at once.
inline constexpr double kAsOneDrift = 0.05;

/// The step's guidance. Each vector is empty (every entry its default) or has one entry per UAV
/// or pair of the StepProblem it goes with.
struct StepGuidance {
  std::vector<UavGuidance> uavs;  ///< per StepProblem::uavs
  /// Per StepProblem::pairs: the estimates cannot yet tell which side of b a is on (|d| <
  /// Phi^-1(1 - eps) s_est, s_est the relative per-axis sigma of the two estimates themselves).
  /// Any relative motion may then be towards the other, so this step the pair moves as one:
  /// |v_a - v_b| tau <= kAsOneDrift per axis, and d . (v_a - v_b) >= 0 (no drift that closes the
  /// estimates), in place of its separation rows.
  std::vector<char> moves_as_one;
  /// Each UAV's straight-line velocity towards its target (at most v_max, never overshooting, or
  /// a swap plan's), m/s: the controller fills it once per step and every cluster and planner run
  /// reuses it. Empty: planners compute GreedyVelocities themselves.
  std::vector<Vec2> greedy;
  /// How far qp's separation rows look ahead this step, s (the controller's choice, at least
  /// planner.look_ahead); 0: planner.look_ahead.
  double look_ahead = 0.0;
  /// Each UAV's command of the step before, m/s (the controller's; empty for a hand-built
  /// problem): what a cluster the clock leaves unplanned flies if it holds this step's rows.
  std::vector<Vec2> previous;

  const UavGuidance& Uav(std::size_t k) const { return uavs.empty() ? kNoUavGuidance : uavs[k]; }
  bool MovesAsOne(std::size_t pair) const { return !moves_as_one.empty() && moves_as_one[pair] != 0; }
  /// Guidance that changes nothing for a problem of `uav_count` UAVs, with a slot for each UAV's
  /// rules to write; keeps the vectors' capacity.
  void Reset(std::size_t uav_count) {
    uavs.assign(uav_count, UavGuidance{});
    moves_as_one.clear();
    greedy.clear();
    look_ahead = 0.0;
    previous.clear();
  }
};

/// The guidance of a hand-built problem: none.
inline const StepGuidance kNoGuidance{};

}  // namespace ecaso::internal
