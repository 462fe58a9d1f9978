// Every method's step goes through here: split the conflict graph into its clusters, solve each
// cluster with the method's own planner, merge. Isolated UAVs take the closed form.
#include "step/planners_internal.h"
#include "step/step_decomposition.h"

#include <algorithm>

namespace ecaso::internal {
namespace {

class DecomposingPlanner final : public GuidedStepPlanner {
 public:
  explicit DecomposingPlanner(std::unique_ptr<GuidedStepPlanner> cluster_planner)
      : cluster_planner_(std::move(cluster_planner)) {}

  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) override {
    const SteadyClock::time_point deadline = DeadlineFrom(budget);
    StepSolution solution;
    solution.status = SolveStatus::kOptimal;
    solution.velocities = GreedyOf(problem, guidance, solution.velocities);
    decomposition_.Build(problem);
    solution.clusters = decomposition_.cluster_count();
    solution.largest_cluster = decomposition_.LargestClusterSize();
    // Clusters share no constraint, so each answer depends on its own cluster only and the
    // order below changes nothing, unless the clock runs out part-way (then later clusters hover).
    for (int c = 0; c < decomposition_.cluster_count(); ++c) {
      decomposition_.Extract(problem, guidance, c, cluster_, cluster_guidance_);
      const double left = SecondsUntil(deadline);
      const StepSolution part = left > 0.0 ? cluster_planner_->SolveGuided(cluster_, cluster_guidance_, SolveBudget{left})
                                           : HoverSolution(cluster_, SolveStatus::kFallback, true);
      decomposition_.Scatter(c, part.velocities, solution.velocities);
      if (c == 0 || static_cast<int>(part.status) > static_cast<int>(solution.status)) solution.detail = part.detail;
      solution.status = WorseStatus(solution.status, part.status);
      solution.gap = std::max(solution.gap, part.gap);
      solution.nodes += part.nodes;
      solution.iterations += part.iterations;
      solution.wall_clock_hit = solution.wall_clock_hit || part.wall_clock_hit;
      solution.budget_hit = solution.budget_hit || part.budget_hit;
    }
    solution.objective = StepObjective(problem, solution.velocities);
    return solution;
  }

 private:
  std::unique_ptr<GuidedStepPlanner> cluster_planner_;
  // Workspace kept between steps.
  StepDecomposition decomposition_;
  StepProblem cluster_;
  StepGuidance cluster_guidance_;
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeDecomposingPlanner(std::unique_ptr<GuidedStepPlanner> cluster_planner) {
  return std::make_unique<DecomposingPlanner>(std::move(cluster_planner));
}

}  // namespace ecaso::internal
