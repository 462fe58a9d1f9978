#include "controller/stall_rule.h"

#include "world/progress_threshold.h"

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

namespace {

// Counts the steps since the UAV last gained `threshold` on its plan target (`gaining` counts as
// a gain); true once they reach kDetourAfterSteps.
template <class Progress>
bool Stalled(Progress& progress, double distance, double threshold, bool gaining) {
  if (gaining || distance < progress.mark - threshold) {
    progress.mark = distance;
    progress.steps_without = 0;
  } else {
    ++progress.steps_without;
  }
  return progress.steps_without >= StallRule::kDetourAfterSteps;
}

}  // namespace

int StallRule::Apply(const StepProblem& problem, StepGuidance& guidance, const std::vector<int>& slot_of,
                     const std::vector<Eigen::Matrix2d>& covariance, const std::vector<double>& waits_within) {
  int marked = 0;
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) {
    Progress& progress = uavs_[static_cast<std::size_t>(slot_of[i])];
    const PlanningUav& planned = problem.uavs[i];
    const double distance = (planned.position - planned.target).norm();
    const double threshold = ProgressThreshold(covariance[i]);
    if (!(planned.target == progress.target)) {
      progress.target = planned.target;
      progress.mark = std::numeric_limits<double>::infinity();
      progress.steps_without = 0;
    }
    if (!Stalled(progress, distance, threshold, false)) continue;
    // Stalled: it may step back, so that the joint step can make room. A UAV within its own
    // required separation of the plan target waits there for whoever is on its pad to leave; a
    // passer farther out also turns, so that it slides round what blocks it, as only one side may
    // be open.
    UavGuidance& guided = guidance.uavs[i];
    guided.may_retreat = true;
    ++marked;
    if (distance > std::max(threshold, waits_within[i])) {
      const bool left = (progress.steps_without / kDetourAfterSteps) % 2 == 0;
      guided.turn = (left ? 1.0 : -1.0) * kDetourTurnDeg * M_PI / 180.0;
    }
    // Its progress counts from where the detour began, so the detour ends once it gains again.
    if (progress.steps_without == kDetourAfterSteps) progress.mark = distance;
  }
  return marked;
}

int StallRule::Apply3(const StepProblem& problem, StepGuidance& guidance, const std::vector<int>& slot_of,
                      const std::vector<Eigen::Matrix2d>& covariance, const std::vector<double>& variance_z,
                      const std::vector<double>& waits_within) {
  int marked = 0;
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) {
    Progress& progress = uavs_[static_cast<std::size_t>(slot_of[i])];
    const PlanningUav& planned = problem.uavs[i];
    const double distance = std::hypot((planned.position - planned.target).norm(), planned.z - planned.target_z);
    const double threshold = std::max(ProgressThreshold(covariance[i]), 3.0 * std::sqrt(variance_z[i]));
    if (!(planned.target == progress.target) || !(planned.target_z == progress.target_z)) {
      progress.target = planned.target;
      progress.target_z = planned.target_z;
      progress.mark = std::numeric_limits<double>::infinity();
      progress.steps_without = 0;
    }
    // A climb or descent to pass a prism (the keep-out rule's climb_to) is progress on the way,
    // though it may take the UAV away from its target's altitude.
    if (!Stalled(progress, distance, threshold, !std::isnan(guidance.uavs[i].climb_to))) continue;
    UavGuidance& guided = guidance.uavs[i];
    guided.may_retreat = true;
    ++marked;
    if (distance > std::max(threshold, waits_within[i])) {
      const int side = (progress.steps_without / kDetourAfterSteps - 1) % 4;
      guided.turn = kDetourTurnDeg * M_PI / 180.0;
      guided.roll = side * M_PI / 2.0;
    }
    if (progress.steps_without == kDetourAfterSteps) progress.mark = distance;
  }
  return marked;
}

}  // namespace ecaso::internal
