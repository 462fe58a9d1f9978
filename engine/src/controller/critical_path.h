// The critical path and the symmetric swap (docs/method.md, "Critical path"): the mission ends
// when its last UAV lands, so a UAV whose straight flight is within a step of the fleet's longest
// has no time to lose, and where most flights are that long the fleet is a symmetric swap.
#pragma once

#include "ecaso/planner.h"
#include "step/step_guidance.h"

#include <vector>

namespace ecaso::internal {

struct CriticalPath {
  /// UAVs whose straight flight to their own target is within this many steps of the longest ...
  static constexpr double kSlackSteps = 1.0;
  /// ... weigh slowing this much against turning in qp's velocity change.
  static constexpr double kAlongTrackWeight = 9.0;
  /// The fleet is a symmetric swap where more than half of its flights are within this many
  /// steps of the longest: they drift a few steps apart before the crowd forms.
  static constexpr double kSwapSlackSteps = 3.0;

  struct Verdict {
    int weighted = 0;        ///< UAVs given kAlongTrackWeight
    bool symmetric_swap = false;
  };
  /// Straight flights run from each problem UAV's position to its own target (`own_targets`, per
  /// problem UAV: not a hold point) at v_max. Sets along_track_weight in guidance.uavs (one per
  /// problem UAV) on the critical UAVs when `weigh`, unless most of the fleet is critical: then
  /// nobody can yield, and weighting all only trades distance for nothing.
  static Verdict Apply(const StepProblem& problem, StepGuidance& guidance, const std::vector<Vec2>& own_targets,
                       double tau, bool weigh);
};

/// The swap look-ahead: in a symmetric swap without a plan a conflict can only be turned out of,
/// and an early turn is a small one, so qp's rows look at least this far ahead, s.
inline constexpr double kSwapLookAhead = 15.0;

}  // namespace ecaso::internal
