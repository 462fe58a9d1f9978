// One planning step: choose every active UAV's velocity for the next tau seconds.
// The public surface is solver-free; Ipopt and Bonmin types live in the src/planners/*/*_internal.h adapters.
#pragma once

#include "ecaso/scenario.h"

#include <memory>
#include <string>
#include <vector>

namespace ecaso {

/// A UAV as the planner sees it: its estimated position, not the truth.
struct PlanningUav {
  Vec2 position = Vec2::Zero();  ///< estimate, m
  Vec2 target = Vec2::Zero();    ///< m
  double v_max = 0.0;            ///< m/s
  // Read only when StepProblem::three_d.
  double z = 0.0;               ///< estimated altitude, m
  double target_z = 0.0;        ///< m
  double v_max_vertical = 0.0;  ///< m/s
  double sigma_vertical = 0.0;  ///< m
};

/// A pair that can conflict this step, with the separation its means must keep at t + tau.
struct PairConstraint {
  int a = 0;  ///< index into StepProblem::uavs
  int b = 0;
  double required = 0.0;  ///< required |mu|, m: max(lambda, D_th), or D_th + margin
  double lambda = 0.0;    ///< safety distance of the pair, m
  double sigma = 0.0;     ///< relative per-axis sigma s, m
  /// Unit separation normal, from b towards a: the current estimated direction, turned by the
  /// roundabout rule. Linearised half-planes use it; polygons align their first face with it.
  Vec2 normal = Vec2::UnitX();
  /// 3D, the cylinder form (docs/method.md, "Cylinder separation"): the pair is safe while its
  /// horizontal offset is at least `required` or its vertical offset at least `required_vertical`.
  bool cylinder = false;
  double required_vertical = 0.0;  ///< m, with `cylinder`
};

/// A UAV's keep-out half-plane this step, set by an obstacle near it: its planned end must keep
/// normal . (p + v tau) >= offset. The start holds it too (or the UAV is leaving the obstacle), and
/// a half-plane is convex, so the whole step does: no tunnelling (docs/method.md, "Obstacles").
struct ObstacleRow {
  int uav = 0;       ///< index into StepProblem::uavs
  int obstacle = 0;  ///< index into the scenario's obstacles; -1: a row against a non-cooperative UAV
  Vec2 normal = Vec2::UnitX();  ///< unit, pointing away from the obstacle
  double offset = 0.0;          ///< m
  /// 3D (StepProblem::three_d): the row's vertical part, normal . (p + v tau) + normal_z (z + vz
  /// tau) >= offset. A prism's row is horizontal (normal_z 0) or vertical (normal 0, normal_z +-1:
  /// over its top or under its bottom); docs/method.md, "Prisms in 3D".
  double normal_z = 0.0;
  /// miqp: the faces of a convex obstacle's keep-out polygon (StepProblem::obstacle_faces), of
  /// which the UAV may keep any one at both ends of the step in place of this row; 0: none.
  int first_face = 0;
  int face_count = 0;
};

/// One face of a convex obstacle's keep-out polygon: normal . x >= offset keeps the body out.
struct ObstacleFace {
  Vec2 normal = Vec2::UnitX();
  double offset = 0.0;
};

/// mu = (p_a - p_b) + (v_a - v_b) tau must satisfy |mu| >= required for every pair;
/// each UAV keeps |v| <= v_max and does not end farther from its target (Eqs. 5, 7).
///
/// With `midpoint_checks`, the means must also keep |mu(1/2)| >= required at t + tau/2, where
/// mu(f) = (p_a - p_b) + (v_a - v_b) f tau. An end-of-step constraint alone lets two UAVs that
/// close at up to (v_max_a + v_max_b) tau per step swap sides inside one step ("tunnel")
/// with both endpoints safe. With the midpoint held too, each half-step chord of length at
/// most L/2 stays at least sqrt(required^2 - (L/4)^2) from the other mean.
///
/// A planner solves the problem as stated. The controller's rules (docs/method.md, "Rules") also
/// steer its own steps, through guidance internal to the engine.
struct StepProblem {
  double tau = 1.0;
  std::vector<PlanningUav> uavs;
  std::vector<PairConstraint> pairs;
  bool midpoint_checks = true;
  std::vector<ObstacleRow> obstacle_rows;
  std::vector<ObstacleFace> obstacle_faces;
  /// A 3D step: each UAV also has a vertical velocity (StepSolution::velocities_z), planned by
  /// methods none and qp; `required` is then the radius of a ball about the pair's 3D offset,
  /// or of a cylinder's (PairConstraint::cylinder).
  bool three_d = false;
  AltitudeBand altitude{};  ///< the floor and ceiling, when three_d
};

enum class SolveStatus {
  kOptimal,         ///< solved to the method's optimality (proven, for miqp)
  kBudgetReached,   ///< budget hit; velocities are the best feasible incumbent
  /// the method failed or was infeasible, or the step's clock ran out first: velocities come from
  /// the slack fallback, or are zero (hover) for a cluster the clock left no time for
  kFallback,
  kFailed,          ///< even the fallback failed; velocities are zero (hover), always within (5) and (7)
};
inline constexpr int kSolveStatusCount = 4;
const char* AsString(SolveStatus status);

/// The solve's budget. Deterministic limits come from PlannerSettings; this is the clock guard.
/// It bounds the whole Solve call, wall clock from entry: every cluster, every solver run and
/// the fallback share it. Once it has passed, the clusters not yet solved hover (kFallback,
/// wall_clock_hit). A solver run in progress stops at its next iteration (Ipopt, the QP) or,
/// for Bonmin (which checks its own CPU-time limit between nodes), at its next node.
struct SolveBudget {
  double wall_clock_seconds = 0.5;
};

/// What the solver behind a step answered, in its own terms (as Drake's solver details): for
/// logs and tests, not part of a result's bytes. The step's status (SolveStatus) is the
/// method-independent verdict; this says why.
struct SolverDetail {
  /// The solver's own status code: Ipopt's SolverReturn, BranchAndBoundOutcome or BonminOutcome (miqp), QpStatus (qp);
  /// 0 when no solver ran (closed form, or hover with no time left).
  int code = 0;
  /// "<solver>: <status>[: <what failed>]", e.g. "ipopt: SUCCESS", "bonmin: proven optimal";
  /// empty when no solver ran.
  std::string message;
  /// qp: the stage of its fallback chain that answered (docs/method.md, "Fallback chain"), e.g.
  /// "look-ahead rows", "slack", "hover"; empty for the other methods and when no solver ran.
  std::string stage{};
};

struct StepSolution {
  SolveStatus status = SolveStatus::kOptimal;
  /// Of the run whose answer was taken; over clusters, of the first cluster with the worst status.
  SolverDetail detail;
  std::vector<Vec2> velocities;  ///< one per StepProblem::uavs, m/s
  std::vector<double> velocities_z{};///< parallel to velocities when StepProblem::three_d, else empty, m/s
  double objective = 0.0;        ///< sum |p + v tau - T|^2, m^2
  double gap = 0.0;              ///< largest relative gap over the clusters (miqp); bounds the step's
  int nodes = 0;       ///< summed over the step's clusters
  int iterations = 0;  ///< summed over the step's clusters and solver runs
  int clusters = 0;         ///< connected components of the pair graph (each solved on its own)
  int largest_cluster = 0;  ///< UAVs in the largest one
  bool wall_clock_hit = false;
  bool budget_hit = false;
  /// UAVs of the clusters the clock left unplanned: flying their previous commands, which hold
  /// the step's rows, or else hovering.
  int clock_previous = 0;
  int clock_hovering = 0;
};

/// A per-step planner. Keeps a preallocated workspace between steps; not thread-safe per
/// instance. Solves from different instances are serialised internally (Ipopt 3.11 with MUMPS
/// crashes on concurrent solves in one process).
class StepPlanner {
 public:
  virtual ~StepPlanner() = default;
  virtual StepSolution Solve(const StepProblem& problem, const SolveBudget& budget) = 0;
};

std::unique_ptr<StepPlanner> MakeStepPlanner(const PlannerSettings& settings);

/// Objective of a candidate: sum over UAVs of |p + v tau - T|^2.
double StepObjective(const StepProblem& problem, const std::vector<Vec2>& velocities);

/// Largest violation of (5), (7), the exact separation |mu| >= required and the obstacle rows;
/// <= 0 means feasible.
double MaxViolation(const StepProblem& problem, const std::vector<Vec2>& velocities);
/// The same for a 3D step (StepProblem::three_d): horizontal speed and (5) as in 2D, each climb
/// rate within v_max_vertical and its planned end within the floor and ceiling, and every pair's
/// least 3D distance over the whole step at least `required`, and the keep-out rows in 3D
/// (docs/method.md, "qp in 3D").
double MaxViolation(const StepProblem& problem, const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z);

}  // namespace ecaso
