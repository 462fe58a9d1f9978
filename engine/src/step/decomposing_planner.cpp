// Every method's step goes through here: split the conflict graph into its clusters, solve each
// cluster with the method's own planner, merge. Isolated UAVs take the closed form.
#include "step/closest_approach.h"
#include "step/planners_internal.h"
#include "step/step_decomposition.h"

#include <algorithm>

namespace ecaso::internal {
namespace {

// Whether `velocities` (one per UAV, or none) keep the cluster's rows over the whole step, exactly:
// (5) and (7), every keep-out row at the end (a row is linear, so start and end bound the step),
// and per pair the least distance of the linear relative motion over [0, tau] at least `required`
// for a pair that starts outside its circle, no closing for one inside, its own rows for one that
// moves as one. A cluster the clock left unplanned flies them then, instead of hovering.
bool HoldsOverTheStep(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities) {
  if (velocities.size() != problem.uavs.size()) return false;
  for (std::size_t k = 0; k < velocities.size(); ++k)
    if (!velocities[k].allFinite() || UavMotionViolation(problem, guidance, k, velocities[k]) > 0.0) return false;
  for (std::size_t i = 0; i < problem.obstacle_rows.size(); ++i)
    if (ObstacleRowViolation(problem, i, velocities[static_cast<std::size_t>(problem.obstacle_rows[i].uav)]) > 0.0) return false;
  for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
    const PairConstraint& pair = problem.pairs[i];
    if (guidance.MovesAsOne(i)) {
      if (AsOneViolation(problem, pair, velocities) > 0.0) return false;
      continue;
    }
    const Vec2& pa = problem.uavs[pair.a].position;
    const Vec2& pb = problem.uavs[pair.b].position;
    const Vec2 d = pa - pb;
    if (d.norm() < pair.required) {
      if (d.dot(velocities[pair.a] - velocities[pair.b]) < 0.0) return false;
      continue;
    }
    if (ClosestApproachOverStep(pa, velocities[pair.a], pb, velocities[pair.b], problem.tau).distance < pair.required) return false;
  }
  return true;
}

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
      StepSolution part = left > 0.0 ? cluster_planner_->SolveGuided(cluster_, cluster_guidance_, SolveBudget{left})
                                     : HoverSolution(cluster_, SolveStatus::kFallback, true);
      const bool clock_hover = part.wall_clock_hit && part.status == SolveStatus::kFallback &&
                               std::all_of(part.velocities.begin(), part.velocities.end(), [](const Vec2& v) { return v.isZero(0.0); });
      // Previous commands of zero are the hover itself.
      const bool moved = std::any_of(cluster_guidance_.previous.begin(), cluster_guidance_.previous.end(),
                                     [](const Vec2& v) { return !v.isZero(0.0); });
      if (clock_hover && moved && HoldsOverTheStep(cluster_, cluster_guidance_, cluster_guidance_.previous)) {
        part.velocities = cluster_guidance_.previous;
        if (part.detail.stage == "hover") part.detail.stage = "previous velocities";
        solution.clock_previous += static_cast<int>(part.velocities.size());
      } else if (clock_hover) {
        solution.clock_hovering += static_cast<int>(part.velocities.size());
      }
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
