#include "controller/critical_path.h"

#include <algorithm>

namespace ecaso::internal {

CriticalPath::Verdict CriticalPath::Apply(const StepProblem& problem, StepGuidance& guidance,
                                          const std::vector<Vec2>& own_targets, double tau, bool weigh) {
  auto remaining = [&](std::size_t i) {
    const PlanningUav& uav = problem.uavs[i];
    return (own_targets[i] - uav.position).norm() / uav.v_max;
  };
  double longest = 0.0;
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) longest = std::max(longest, remaining(i));
  std::size_t critical = 0, near_longest = 0;
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) {
    const double left = remaining(i);
    const bool on_path = left + kSlackSteps * tau >= longest;
    if (weigh) guidance.uavs[i].along_track_weight = on_path ? kAlongTrackWeight : 1.0;
    critical += on_path;
    near_longest += left + kSwapSlackSteps * tau >= longest;
  }
  Verdict verdict;
  verdict.weighted = weigh ? static_cast<int>(critical) : 0;
  if (weigh && 2 * critical > problem.uavs.size()) {
    for (UavGuidance& uav : guidance.uavs) uav.along_track_weight = 1.0;
    verdict.weighted = 0;
  }
  verdict.symmetric_swap = 2 * near_longest > problem.uavs.size();
  return verdict;
}

}  // namespace ecaso::internal
