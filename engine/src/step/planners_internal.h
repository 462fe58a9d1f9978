// Factories of the concrete planners, and geometry they share. Internal to the engine.
#pragma once

#include "ecaso/planner.h"
#include "step/step_guidance.h"

#include <chrono>
#include <memory>
#include <vector>

namespace ecaso::internal {

using SteadyClock = std::chrono::steady_clock;

/// The instant a budget that starts now runs out.
SteadyClock::time_point DeadlineFrom(const SolveBudget& budget);
/// Seconds left until `deadline` (negative once it has passed).
double SecondsUntil(SteadyClock::time_point deadline);

/// Every planner of the engine: it also takes the controller's guidance of the step. The public
/// Solve plans a hand-built problem with none.
class GuidedStepPlanner : public StepPlanner {
 public:
  /// `guidance` goes with `problem` (see StepGuidance) and is read only during the call.
  virtual StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance,
                                   const SolveBudget& budget) = 0;
  StepSolution Solve(const StepProblem& problem, const SolveBudget& budget) final {
    return SolveGuided(problem, kNoGuidance, budget);
  }
};

/// MakeStepPlanner, with the guided entry the controller calls.
std::unique_ptr<GuidedStepPlanner> MakeGuidedStepPlanner(const PlannerSettings& settings);

// Cluster planners: each solves the problem it is given as one program, within
// budget.wall_clock_seconds counted from its own entry. MakeStepPlanner wraps them in the
// decomposition (MakeDecomposingPlanner), which hands each cluster the time that is left.
// Only qp acts on the guidance's rules; the others take its greedy velocities alone.

/// Ipopt-backed planners: kNlp (exact |mu|^2 >= R^2, started from the linearised solution),
/// kLinearized (half-planes n . mu >= R) and kFixedMargin (exact, R = D_th + margin).
std::unique_ptr<GuidedStepPlanner> MakeIpoptPlanner(const PlannerSettings& settings);
/// Bonmin B-BB mixed-binary planner (polygon or paper-l1 disjunctions).
std::unique_ptr<GuidedStepPlanner> MakeMiqpPlanner(const PlannerSettings& settings);
/// kQp: inscribed-polygon half-plane QP by the dual active-set solver, then sequential convex
/// re-linearisation (docs/method.md, "qp").
std::unique_ptr<GuidedStepPlanner> MakeQpPlanner(const PlannerSettings& settings);
/// The same QP on the pairs' own normals only (no re-linearisation): n . mu >= R at t + tau and
/// t + tau/2 on each pair's given normal, i.e. face 0 of its polygon. miqp's warm start.
std::unique_ptr<GuidedStepPlanner> MakeHalfPlaneQpPlanner(const PlannerSettings& settings);
/// Straight lines: each UAV flies at its best speed towards its target, no avoidance.
std::unique_ptr<GuidedStepPlanner> MakeStraightLinePlanner();
/// The method's cluster planner without the decomposition: one joint program per step.
std::unique_ptr<GuidedStepPlanner> MakeClusterPlanner(const PlannerSettings& settings);
/// Splits each step into its conflict clusters and solves them one by one with `cluster_planner`
/// (see StepDecomposition), each with its share of the guidance; isolated UAVs take their greedy
/// velocity. The budget bounds the whole call.
std::unique_ptr<GuidedStepPlanner> MakeDecomposingPlanner(std::unique_ptr<GuidedStepPlanner> cluster_planner);

/// The shared fallback when a method fails or is infeasible: linearised half-planes with a
/// penalised slack per pair and per keep-out row, the latter's 100 times dearer (Ipopt),
/// started from the guidance's greedy velocities. Status
/// kFallback; if even that fails, zero velocities (hover, always within (5) and (7)) with status
/// kFailed. Never NaN. With no time left it hovers at once (kFallback, wall_clock_hit).
StepSolution SolveWithSlackFallback(const StepProblem& problem, const StepGuidance& guidance,
                                    const PlannerSettings& settings, const SolveBudget& budget);
/// Every UAV hovers: v = 0 satisfies (5) and (7) always. The answer when the clock has run out.
StepSolution HoverSolution(const StepProblem& problem, SolveStatus status, bool wall_clock_hit);
/// The worse of two statuses, in the order kOptimal < kBudgetReached < kFallback < kFailed.
SolveStatus WorseStatus(SolveStatus a, SolveStatus b);

/// The velocity that minimises a UAV's own objective under (5) and (7): towards the target,
/// at most v_max, never overshooting, m/s; turned by `turn` (UavGuidance::turn) when it is not 0.
Vec2 GreedyVelocity(const PlanningUav& uav, double turn, double tau);
/// The 3D straight line (StepProblem::three_d): towards the target in 3D, horizontal speed at most
/// v_max and climb rate at most v_max_vertical, both parts arriving together, never overshooting.
/// Returns the horizontal part, the vertical in `velocity_z`, m/s. Level, it is GreedyVelocity.
Vec2 GreedyVelocity3(const PlanningUav& uav, double tau, double& velocity_z);
/// GreedyVelocity of every UAV of the problem, in order, unturned.
std::vector<Vec2> GreedyVelocities(const StepProblem& problem);
/// The same with each UAV's guidance turn, into a caller's workspace, which keeps its capacity
/// from step to step. Reads guidance.uavs only, so `velocities` may be guidance.greedy.
void GreedyVelocities(const StepProblem& problem, const StepGuidance& guidance, std::vector<Vec2>& velocities);
/// `velocity` scaled down to at most v_max, exactly: |result| <= v_max as Eigen computes the norm.
/// A solver meets |v| <= v_max only to its tolerance (Ipopt commanded up to 5.000000025 m/s at
/// v_max 5), and v_max / |v| scaling can round an ulp above it, so the scale is nudged down until
/// the norm is within. Direction is kept; a velocity within v_max, or not finite, is returned as is.
Vec2 WithinSpeedLimit(const Vec2& velocity, double v_max);
/// guidance.greedy when the controller filled it, else GreedyVelocities computed into `workspace`.
const std::vector<Vec2>& GreedyOf(const StepProblem& problem, const StepGuidance& guidance,
                                  std::vector<Vec2>& workspace);
/// MaxViolation under the guidance: (5) is lifted for a UAV that may retreat, and a pair that
/// moves as one is held to its own rows (AsOneViolation).
double MaxViolation(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities);
/// Largest violation of (5) and (7) alone (no pairs); <= 0 means within both.
double MotionViolation(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities);
/// The same for UAV k alone.
double UavMotionViolation(const StepProblem& problem, const StepGuidance& guidance, std::size_t k,
                          const Vec2& velocity);
/// Keep-out row i's share of MaxViolation, m: how far the UAV's end comes inside its half-plane,
/// or less when one of its faces (miqp) holds at both ends of the step.
double ObstacleRowViolation(const StepProblem& problem, std::size_t i, const Vec2& velocity);
/// Pair i's share of MaxViolation: how far its means come inside `required` at the step's end
/// (and midpoint, with midpoint_checks), m, or AsOneViolation for a pair that moves as one.
double PairViolation(const StepProblem& problem, const StepGuidance& guidance, std::size_t i,
                     const std::vector<Vec2>& velocities);
/// How far a pair that moves as one breaks its rows in the step, m: its drift beyond kAsOneDrift
/// on its worse axis, or how far the drift closes its estimates, whichever is more; <= 0 means
/// its rows hold.
double AsOneViolation(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities);
/// How far a pair's means close along their offset d in the step, -d/|d| . (v_a - v_b) tau, m
/// (0 for d = 0); <= 0 means its no-closing row holds.
double Closing(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities);

/// mu of a pair for given velocities: (p_a - p_b) + (v_a - v_b) tau, m.
Vec2 RelativeMean(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities);
/// mu(f) = (p_a - p_b) + (v_a - v_b) f tau: the pair's relative mean a fraction f into the step, m.
Vec2 RelativeMeanAt(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities,
                    double fraction);

// The vertical channel (StepProblem::three_d): velocities_z parallel to velocities.

/// The climb rates UAV k may take this step: within v_max_vertical, and its planned end within
/// the floor and ceiling (widened to its estimate when that lies outside), m/s. Linear in vz, so
/// the whole step keeps them; hover (0) is always inside.
struct VerticalLimits {
  double low = 0.0;
  double high = 0.0;
};
VerticalLimits VerticalLimitsOf(const StepProblem& problem, std::size_t k);
/// mu(f) in 3D: (p_a - p_b, z_a - z_b) + (v_a - v_b, vz_a - vz_b) f tau, m.
Eigen::Vector3d RelativeMean3At(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities,
                                const std::vector<double>& velocities_z, double fraction);
/// UAV k's share of MaxViolation3: horizontal speed and (5) as in 2D (UavMotionViolation), and
/// its climb rate's distance outside VerticalLimitsOf, m/s.
double UavMotionViolation3(const StepProblem& problem, const StepGuidance& guidance, std::size_t k, const Vec2& velocity,
                           double velocity_z);
/// Keep-out row i's share of MaxViolation3, m: how far the planned 3D end comes inside its row.
double ObstacleRowViolation3(const StepProblem& problem, std::size_t i, const Vec2& velocity, double velocity_z);
/// Pair i's share of MaxViolation3, m: a pair that starts at least `required` apart in 3D must
/// keep its least 3D distance over [0, tau] at least `required` (the whole step, not sampled);
/// one inside it must end (and, with midpoint_checks, pass its midpoint) at least `required`
/// apart and not close, d . (v_a - v_b) >= 0 (the means then never come closer than they start).
/// A pair that moves as one (guidance) must drift at most kAsOneDrift per axis and not close.
double PairViolation3(const StepProblem& problem, const StepGuidance& guidance, std::size_t i,
                      const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z);
/// The 3D exact check: the worst of UavMotionViolation3, PairViolation3 and ObstacleRowViolation3;
/// <= 0 means feasible. (5) is lifted for a UAV the guidance lets retreat.
double MaxViolation3(const StepProblem& problem, const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z);
double MaxViolation3(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities,
                     const std::vector<double>& velocities_z);
/// The stall rule's velocity in 3D: the straight line to the 3D target turned by `turn` (|turn|
/// < pi/2) in the plane at `roll` about it (UavGuidance::roll), as long as at most r cos(turn)
/// (r the 3D distance, so that it still gains), shortened to the horizontal and climb limits.
Vec2 TurnedVelocity3(const PlanningUav& uav, double tau, double turn, double roll, double& velocity_z);
/// Sum over UAVs of |(p, z) + (v, vz) tau - (T, T_z)|^2, m^2.
double StepObjective3(const StepProblem& problem, const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z);
/// The 3D qp (docs/method.md, "qp in 3D"): one vertical column per UAV beside its horizontal ones,
/// the climb limits as rows, pairs on planes tangent to the ball of radius `required`.
std::unique_ptr<GuidedStepPlanner> MakeQp3dPlanner(const PlannerSettings& settings);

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
