#include "planners_internal.h"

#include <algorithm>
#include <cmath>

namespace ecaso {

using internal::GreedyVelocity;

double StepObjective(const StepProblem& problem, const std::vector<Vec2>& velocities) {
  double total = 0.0;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const PlanningUav& u = problem.uavs[k];
    total += (u.position + velocities[k] * problem.tau - u.target).squaredNorm();
  }
  return total;
}

double MaxViolation(const StepProblem& problem, const std::vector<Vec2>& velocities) {
  double worst = -INFINITY;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const PlanningUav& u = problem.uavs[k];
    const Vec2& v = velocities[k];
    const Vec2 to_target = u.position - u.target;
    worst = std::max(worst, 2.0 * problem.tau * v.dot(to_target) + problem.tau * problem.tau * v.squaredNorm());
    worst = std::max(worst, v.norm() - u.v_max);
  }
  for (const PairConstraint& pair : problem.pairs) {
    worst = std::max(worst, pair.required - internal::RelativeMean(problem, pair, velocities).norm());
    if (problem.midpoint_checks)
      worst = std::max(worst, pair.required - internal::RelativeMeanAt(problem, pair, velocities, 0.5).norm());
  }
  return worst;
}

std::unique_ptr<StepPlanner> MakeStepPlanner(const PlannerSettings& settings) {
  switch (settings.method) {
    case PlannerMethod::kMiqp: return internal::MakeMiqpPlanner(settings);
    case PlannerMethod::kNone: return internal::MakeStraightLinePlanner();
    case PlannerMethod::kNlp:
    case PlannerMethod::kLinearized:
    case PlannerMethod::kFixedMargin: return internal::MakeIpoptPlanner(settings);
  }
  return internal::MakeStraightLinePlanner();
}

namespace internal {

Vec2 GreedyVelocity(const PlanningUav& uav, double tau) {
  const Vec2 to_target = uav.target - uav.position;
  const double distance = to_target.norm();
  if (distance <= 0.0) return Vec2::Zero();
  const double speed = std::min(uav.v_max, distance / tau);
  return to_target * (speed / distance);
}

void GreedyVelocities(const StepProblem& problem, std::vector<Vec2>& velocities) {
  velocities.resize(problem.uavs.size());
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) velocities[k] = GreedyVelocity(problem.uavs[k], problem.tau);
}

std::vector<Vec2> GreedyVelocities(const StepProblem& problem) {
  std::vector<Vec2> velocities;
  GreedyVelocities(problem, velocities);
  return velocities;
}

Vec2 RelativeMean(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities) {
  return RelativeMeanAt(problem, pair, velocities, 1.0);
}

Vec2 RelativeMeanAt(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities,
                    double fraction) {
  return (problem.uavs[pair.a].position - problem.uavs[pair.b].position) +
         (velocities[pair.a] - velocities[pair.b]) * (fraction * problem.tau);
}

namespace {

class StraightLinePlanner final : public StepPlanner {
 public:
  StepSolution Solve(const StepProblem& problem, const SolveBudget&) override {
    StepSolution solution;
    solution.velocities = GreedyVelocities(problem);
    solution.objective = StepObjective(problem, solution.velocities);
    return solution;
  }
};

}  // namespace

std::unique_ptr<StepPlanner> MakeStraightLinePlanner() { return std::make_unique<StraightLinePlanner>(); }

}  // namespace internal
}  // namespace ecaso
