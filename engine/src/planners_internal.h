// Factories of the concrete planners, and geometry they share. Internal to the engine.
#pragma once

#include "ecaso/planner.h"

#include <memory>
#include <vector>

namespace ecaso::internal {

/// Ipopt-backed planners: kNlp (exact |mu|^2 >= R^2, started from the linearised solution),
/// kLinearized (half-planes n . mu >= R) and kFixedMargin (exact, R = D_th + margin).
std::unique_ptr<StepPlanner> MakeIpoptPlanner(const PlannerSettings& settings);
/// Bonmin B-BB mixed-binary planner (polygon or paper-l1 disjunctions).
std::unique_ptr<StepPlanner> MakeMiqpPlanner(const PlannerSettings& settings);
/// Straight lines: each UAV flies at its best speed towards its target, no avoidance.
std::unique_ptr<StepPlanner> MakeStraightLinePlanner();

/// The shared fallback when a method fails or is infeasible: linearised half-planes with a
/// penalised slack per pair (Ipopt). Status kFallback; if even that fails, zero velocities
/// (hover, always within (5) and (7)) with status kFailed. Never NaN.
StepSolution SolveWithSlackFallback(const StepProblem& problem, const PlannerSettings& settings,
                                    const SolveBudget& budget);

/// The velocity that minimises a UAV's own objective under (5) and (7): towards the target,
/// at most v_max, never overshooting. m/s.
Vec2 GreedyVelocity(const PlanningUav& uav, double tau);
/// GreedyVelocity of every UAV of the problem, in order.
std::vector<Vec2> GreedyVelocities(const StepProblem& problem);
/// The same into a caller's workspace, which keeps its capacity from step to step.
void GreedyVelocities(const StepProblem& problem, std::vector<Vec2>& velocities);

/// mu of a pair for given velocities: (p_a - p_b) + (v_a - v_b) tau, m.
Vec2 RelativeMean(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities);
/// mu(f) = (p_a - p_b) + (v_a - v_b) f tau: the pair's relative mean a fraction f into the step, m.
Vec2 RelativeMeanAt(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities,
                    double fraction);

/// A disjunction "a_j . mu >= rhs for at least one j" that implies (or, for paper-l1, is
/// meant to imply) |mu| >= required. Rows of `normals` are the a_j.
struct Disjunction {
  std::vector<Vec2> normals;
  double rhs = 0.0;
};

/// Regular N-gon circumscribing the disc of radius `required`, first face along pair.normal.
/// Since |mu| >= n_j . mu for unit n_j, any satisfied face guarantees |mu| >= required.
Disjunction PolygonDisjunction(const PairConstraint& pair, int faces);
/// The paper's (19)-(29) as meant: |mu_x| + |mu_y| >= required, as four faces (+-1, +-1).
/// NOT safe: |mu| can fall to required / sqrt(2) (errata section 4).
Disjunction PaperL1Disjunction(const PairConstraint& pair);

}  // namespace ecaso::internal
