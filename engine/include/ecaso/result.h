// What a flown mission returns: status, metrics, per-UAV outcomes, trajectories and diagnostics.
// Units are SI: metres, seconds, metres per second; solver times in milliseconds.
#pragma once

#include "ecaso/controller.h"
#include "ecaso/planner.h"
#include "ecaso/scenario.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace ecaso {

enum class MissionStatus { kCompleted, kMaxSteps, kDeadlock, kTimeout };
const char* AsString(MissionStatus status);

struct SolverStats {
  PlannerMethod method = PlannerMethod::kMiqp;
  int solves = 0;              ///< optimisation problems solved (steps with at least one UAV)
  int failures = 0;            ///< solves that failed or were infeasible and fell back
  /// Solves by the step's SolveStatus, indexed by it (AsString names the keys in JSON).
  std::array<int, kSolveStatusCount> status_counts{};
  int budget_hits = 0;         ///< solves stopped by the node or iteration budget
  int wall_clock_hits = 0;     ///< solves stopped by the wall-clock guard (breaks reproducibility)
  double max_gap = 0.0;        ///< largest relative optimality gap accepted (miqp), 0 when all proven
  int nodes = 0;               ///< branch-and-bound nodes in total (miqp)
  int iterations = 0;          ///< Ipopt iterations in total
  double total_ms = 0.0;       ///< wall clock, not reproducible
  double p50_ms = 0.0;
  double max_ms = 0.0;
  /// Each solve's wall clock in ms, in step order, for percentiles pooled over missions (the
  /// benchmark's); not written to the result JSON, which keeps the summary above.
  std::vector<double> step_ms;
};

struct EstimationRmse {
  double gps = 0.0;     ///< RMS of |fix - true|, m
  double filter = 0.0;  ///< RMS of |estimate - true|, m
};

/// A step whose ledger exceeded its limit under the mission budget.
struct BudgetStepNotKept {
  double t = 0.0;  ///< when it was planned, s
  BudgetShortfall reason = BudgetShortfall::kNone;
  double spent = 0.0;  ///< its ledger
  double share = 0.0;  ///< B_t
  double limit = 0.0;  ///< what it could have spent and been kept
};

/// steps_not_kept keeps the first this many; not_kept counts them all.
inline constexpr int kMaxBudgetStepsListed = 20;

/// A mission budget's account (docs/method.md, "Mission budget").
struct RiskBudgetMetrics {
  double mission = 0.0;  ///< delta
  /// The mission's ledger, the sum of its steps' bounds, is at most delta.
  bool kept = true;
  /// delta less what the steps were charged: each its ledger within its limit, else its share
  double remaining = 0.0;
  /// The marked steps' ledgers beyond their shares, summed: P(any contact) <= delta + overrun.
  double overrun = 0.0;
  double least_step_epsilon = 0.0;   ///< the least eps_t a step was planned at (+inf without a step)
  double greatest_step_epsilon = 0.0;
  int replans = 0;                   ///< steps planned again at a smaller eps_t, summed
  int borrowed = 0;                  ///< kept steps whose ledger exceeded their share
  int not_kept = 0;                  ///< steps whose ledger exceeded their limit
  std::vector<BudgetStepNotKept> steps_not_kept;  ///< the first kMaxBudgetStepsListed of them
};

/// The mission's risk ledger (docs/method.md, "Risk ledger"): the per-step bounds summed. Its mean
/// over noise draws bounds the probability of any contact in the mission.
struct RiskLedgerMetrics {
  double total = 0.0;         ///< pairs + obstacles + intruders + beyond_range
  double pairs = 0.0;
  double obstacles = 0.0;
  double intruders = 0.0;
  double beyond_range = 0.0;
  double worst_step = 0.0;    ///< the largest step's total
  double worst_step_t = 0.0;  ///< when it was planned, s
  int over_epsilon = 0;       ///< events whose bound exceeded their per-step epsilon
  std::optional<double> first_over_epsilon;  ///< the first step with one, s
  std::optional<RiskBudgetMetrics> budget;   ///< with a mission budget
};

struct Metrics {
  int collisions = 0;
  /// Least true centre distance in continuous time, m (inf for one UAV); in 3D the 3D distance,
  /// and collisions, distances and path lengths are 3D too.
  double min_separation = 0.0;
  double min_clearance = 0.0;   ///< least of centre distance minus r_k + r_l, m
  double extra_distance = 0.0;  ///< sum of path length minus straight distance, m
  double straight_distance = 0.0;
  /// Set when the scenario has non-cooperative UAVs: the contacts of a cooperative UAV with one
  /// (counted as collisions are, and not in them), and their least centre distance, m.
  std::optional<int> intruder_collisions;
  std::optional<double> min_intruder_separation;
  /// Set when the fix monitor flagged a UAV: UAV-steps flagged.
  std::optional<int> flagged_steps;
  int incursions = 0;  ///< UAV-obstacle-steps whose body entered the obstacle's keep-out region
  /// Least distance from a body to an obstacle's keep-out region (buffer included) in continuous
  /// time, m; negative inside. Set when a body came within 10 m of a keep-out region.
  std::optional<double> min_obstacle_clearance;
  /// Sum of each UAV's route through its waypoints around the obstacles, m: the baseline of
  /// extra_distance in place of straight_distance, set when a UAV has waypoints or obstacles exist.
  std::optional<double> route_distance;
  int chance_violations = 0;  ///< pair-steps where the planned separation fell short of the requirement
  std::optional<double> safety_distance;  ///< lambda when equal for every pair
  /// paper-l1 only: worst relative shortfall (1 - |mu| / lambda) over separation constraints.
  std::optional<double> l1_worst_shortfall;
  RiskLedgerMetrics risk;
  SolverStats solver;
  EstimationRmse estimation_rmse;
  /// 3D only: RMS of the altitude errors of the fixes and of the vertical filter, m.
  std::optional<EstimationRmse> estimation_rmse_vertical{};
};

struct UavOutcome {
  std::string id;
  bool arrived = false;
  std::optional<double> arrival_time;  ///< s
  double path_length = 0.0;
  double straight_distance = 0.0;
  double extra_distance = 0.0;
  double final_error = 0.0;  ///< |true final position - target|, m
  std::optional<double> route_distance;  ///< see Metrics::route_distance
  int waypoints_passed = 0;
  bool cooperative = true;  ///< false: flown on its own path; not in the fleet's metrics
  int flagged_steps = 0;    ///< steps the fix monitor flagged it
  std::optional<double> first_flagged;  ///< time of its first flag, s
  double risk = 0.0;  ///< the risk ledger's bounds of the events it was in, summed over its steps
};

struct Trajectory {
  std::string id;
  std::vector<double> t;         ///< n + 1 times, s
  std::vector<Vec2> true_pos;    ///< n + 1 true positions
  std::vector<Vec2> gps;         ///< n fixes, taken at t[i]
  std::vector<Vec2> estimate;    ///< n filter estimates after the fix at t[i]
  std::vector<Vec2> velocity;    ///< n commands flown over [t[i], t[i+1]]
  // In 3D, the vertical companions of the above (empty in 2D).
  std::vector<double> true_z{};
  std::vector<double> gps_z{};
  std::vector<double> estimate_z{};
  std::vector<double> velocity_z{};
};

/// One pair-step whose separation constraint was in the problem.
struct PairDiagnostic {
  double t = 0.0;  ///< time the plan was made; distances are at t + tau
  std::string a;
  std::string b;
  double lambda = 0.0;
  double required = 0.0;  ///< max(lambda, D_th) (+ the direction correction under filter), or D_th + margin
  double sigma = 0.0;     ///< relative per-axis sigma s used
  double d_th = 0.0;      ///< r_a + r_b, m
  double planned_distance = 0.0;
  double true_distance = 0.0;
  /// Collision probability of the planned means under the correct Rice law.
  double planned_probability = 0.0;
  bool binding = false;  ///< planned distance in [required, 1.01 required]
  RequirementSource source = RequirementSource::kLambda;  ///< what set `required`
};

/// One step's rules (output.rules): what the controller's rules did, and which stage answered.
struct StepRules {
  double t = 0.0;  ///< s
  std::array<int, kControllerRuleCount> fired{};  ///< StepReport::rules_fired
  std::string stage;  ///< SolverDetail::stage: qp's answering stage, else empty
};

/// A collision: a pair-step whose continuous-time closest approach fell below r_k + r_l.
struct CollisionEvent {
  double t = 0.0;  ///< time of closest approach, s
  std::string a;
  std::string b;
  Vec2 position = Vec2::Zero();  ///< midpoint of the pair at closest approach
  double distance = 0.0;
  double z = 0.0;  ///< the midpoint's altitude, 3D only
};

/// An incursion: a UAV-obstacle-step whose body entered the obstacle's keep-out region.
struct IncursionEvent {
  double t = 0.0;  ///< time of the least clearance, s
  std::string uav;
  std::string obstacle;
  Vec2 position = Vec2::Zero();  ///< the UAV's centre then
  double clearance = 0.0;        ///< m, negative
};

struct ClosestApproach {
  double t = 0.0;
  std::string a;
  std::string b;
  Vec2 position_a = Vec2::Zero();
  Vec2 position_b = Vec2::Zero();
  double distance = 0.0;
  double z_a = 0.0;  ///< altitudes, 3D only
  double z_b = 0.0;
};

/// collision_events keeps the first this many events; metrics.collisions counts all of them. A
/// fleet flown without avoidance could otherwise record one per pair and step.
inline constexpr int kMaxCollisionEvents = 1000;

struct MissionResult {
  std::string name;
  MissionStatus status = MissionStatus::kCompleted;
  int steps = 0;
  double mission_time = 0.0;
  Metrics metrics;
  std::vector<UavOutcome> uavs;
  /// One per UAV when output.trajectories or MissionControl::keep_trajectories (the default) asks
  /// for them, else empty.
  std::vector<Trajectory> trajectories;
  std::vector<PairDiagnostic> diagnostics;  ///< filled when output.diagnostics
  std::vector<StepRules> step_rules;  ///< one per step with an active UAV, when output.rules
  std::vector<CollisionEvent> collision_events;  ///< the first kMaxCollisionEvents collisions
  std::vector<IncursionEvent> incursion_events;  ///< the first kMaxCollisionEvents incursions
  std::optional<ClosestApproach> closest_approach;
};

}  // namespace ecaso
