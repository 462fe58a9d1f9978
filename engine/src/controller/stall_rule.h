// The stall rule (docs/method.md, "Jams"): a jam is a local optimum of every step's problem, so a
// UAV that stops gaining on its plan target may step back, and turns, until it gains again. The
// separation rows are unchanged, so this costs distance, never safety.
#pragma once

#include "ecaso/planner.h"
#include "step/step_guidance.h"

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace ecaso::internal {

class StallRule {
 public:
  /// A UAV that has not gained ProgressThreshold on its plan target for this many steps stalls ...
  static constexpr int kDetourAfterSteps = 5;
  /// ... and, unless it waits at its pad, turns by this much, right first, swapping sides every
  /// kDetourAfterSteps: less than 90 degrees, so that a UAV clear again still gains and leaves.
  static constexpr double kDetourTurnDeg = 75.0;

  void Join() { uavs_.emplace_back(); }
  void Leave(int slot) { uavs_.erase(uavs_.begin() + slot); }

  /// Marks problem UAV i (slot slot_of[i], estimate covariance covariance[i]) that has stalled, in
  /// guidance.uavs[i] (one per problem UAV): may_retreat, and a turn where it is farther from its
  /// plan target than max(its progress threshold, `waits_within[i]`). Returns how many it marked.
  int Apply(const StepProblem& problem, StepGuidance& guidance, const std::vector<int>& slot_of,
            const std::vector<Eigen::Matrix2d>& covariance, const std::vector<double>& waits_within);
  /// The same in 3D (docs/method.md, "qp in 3D"): progress is the 3D distance to the target, the
  /// threshold takes the altitude's sigma (`variance_z[i]`, m^2) as the stall detector does, and
  /// the turn is made in a plane through the straight line that rolls a quarter turn about it
  /// every kDetourAfterSteps (right, up, left, down), as a block in space may be open on any side.
  int Apply3(const StepProblem& problem, StepGuidance& guidance, const std::vector<int>& slot_of,
             const std::vector<Eigen::Matrix2d>& covariance, const std::vector<double>& variance_z,
             const std::vector<double>& waits_within);

 private:
  struct Progress {
    double mark = std::numeric_limits<double>::infinity();  // least distance to the plan target so far, m
    Vec2 target = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());  // the plan target it was measured to
    double target_z = std::numeric_limits<double>::quiet_NaN();                // 3D: its altitude
    int steps_without = 0;  // since it last improved
  };
  std::vector<Progress> uavs_;  // per slot
};

}  // namespace ecaso::internal
