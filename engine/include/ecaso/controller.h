// The ground controller of the paper's loop: per-UAV Kalman filters, the chance constraint and
// the step planner. Each step it takes this step's GPS fixes and returns every active UAV's
// commanded velocity for the next tau. It knows nothing of the truth: the simulator (world)
// and a live session drive the same Controller. Units are SI: m, s, m/s.
#pragma once

#include "ecaso/chance.h"
#include "ecaso/kalman.h"
#include "ecaso/planner.h"
#include "ecaso/scenario.h"

#include <Eigen/Core>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ecaso {

/// What the controller needs from a scenario; the rest (starts, seed, step limits) is the world's.
struct ControllerSettings {
  double epsilon = 0.01;           ///< allowed pairwise collision probability per step, (0, 1)
  double tau = 1.0;                ///< step, s
  double arrival_tolerance = 0.1;  ///< m: a UAV whose planned end is this close to its target has arrived
  bool arrival_priority = true;    ///< see Scenario::arrival_priority
  PlannerSettings planner;
  FilterSettings filter;
  std::vector<Obstacle> obstacles;  ///< see Scenario::obstacles
  double obstacle_epsilon = 0.01;   ///< Scenario::ObstacleEpsilon()
  /// Scenario::risk.mission: each step then plans at its own epsilon from the budget left
  /// (docs/method.md, "Mission budget"); epsilon is used only by the route rule's corner margins.
  std::optional<double> mission_risk;
  /// A live session's wall-clock deadline per step, s, from the start of Controller::Step;
  /// absent (missions) leaves only the step_time_limit guard. Past it the swap plan's search
  /// gives up and the clusters not yet planned hover (docs/method.md, "Step deadline").
  std::optional<double> step_deadline;
  int dimensions = 2;     ///< Scenario::dimensions
  AltitudeBand altitude{};  ///< the scenario's, when dimensions == 3
  std::optional<SeparationMinima> separation{};  ///< Scenario::separation (3D only)

  /// The guard each step's solve gets: the explicit step_time_limit, else 10 tau times
  /// StepGuardScale() (1 but in a sanitizer build), s.
  double StepTimeLimit() const { return planner.step_time_limit.value_or(10.0 * StepGuardScale() * tau); }
};

/// The settings of a scenario that Validate() accepts.
ControllerSettings ControllerSettingsOf(const Scenario& scenario);
/// Its inverse: a scenario with these settings, ControllerSettingsOf giving them back; the
/// fields they do not hold (UAVs, steps, seed, output) are left at their defaults.
Scenario ScenarioOf(const ControllerSettings& settings);

/// One active UAV's answer for a step, in slot order.
struct UavCommand {
  int slot = 0;                         ///< index into Controller::uavs()
  Vec2 velocity = Vec2::Zero();         ///< commanded over [t, t + tau], m/s; always finite
  Vec2 estimate = Vec2::Zero();         ///< filter position after this step's fix (if any), m
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< filter position covariance, m^2
  bool had_fix = false;                 ///< false: predicted without an update
  bool arrived = false;                 ///< the planned end is within arrival_tolerance of the target
  int next_waypoint = 0;                ///< index of the waypoint it flies to; waypoints.size() once all are passed
  bool escaping = false;                ///< its estimate is inside an obstacle's keep-out region: it leaves by the shortest way
  bool unreachable = false;             ///< no route around the obstacles reaches its next waypoint or target
  bool flagged = false;                 ///< the fix monitor flagged it: the others treat it as non-cooperative
  double risk = 0.0;                    ///< its share of the step's risk ledger: the bounds of the events it is in
  // 3D only (ControllerSettings::dimensions == 3): the vertical channel.
  double velocity_z = 0.0;  ///< commanded climb rate, m/s
  double estimate_z = 0.0;  ///< vertical filter altitude, m
  double variance_z = 0.0;  ///< its variance, m^2
};

/// What set a pair's required separation (ConflictPair::required): the paper's lambda, or the
/// rule of docs/method.md, "Rules", that raised it above lambda.
enum class RequirementSource {
  kLambda,         ///< max(lambda, D_th) with lambda the larger
  kBodies,         ///< D_th = r_a + r_b, larger than lambda
  kMargin,         ///< the fixed-margin baseline: D_th + margin
  kDirectionLean,  ///< under filter uncertainty, lambda corrected for the direction's lean
  kDirectionFree,  ///< under filter uncertainty, the direction-free distance
  kSingleFix,      ///< the single-fix rule: an estimate rests on one GPS fix
  kYoungFilter,    ///< the young-filter rule: a filter has averaged only a few fixes
};
inline constexpr int kRequirementSourceCount = 7;
const char* AsString(RequirementSource source);

/// The controller's rules (docs/method.md, "Rules"). Each has a switch; each step reports how
/// often each fired.
enum class ControllerRule {
  kSingleFix,      ///< pairs: the direction-free distance while an estimate rests on one fix
  kYoungFilter,    ///< pairs, qp: the chord's risk bounded while a filter is young
  kLandingOrder,   ///< UAVs: sent to a hold point clear of an earlier UAV's pad
  kCriticalPath,   ///< UAVs, qp: slowing weighed against turning on the critical path
  kSwapLookAhead,  ///< qp: the rows look further ahead in a symmetric swap without a plan
  kSwapPlan,       ///< UAVs, qp: steered along a whole-mission swap plan
  kStallRule,      ///< UAVs, qp: may step back, and turn, after stalling
  kSidesUnknown,   ///< pairs, qp: moved as one while the estimates cannot tell the sides
  kRoundabout,     ///< pairs: the separation normal turned for a closing pair
  kRoute,          ///< UAVs: pointed at the next vertex of their route around the obstacles
  kKeepOut,        ///< UAVs: given keep-out rows by obstacles near them
  kEscape,         ///< UAVs: leaving an obstacle's keep-out region by the shortest way
  kIntruder,       ///< UAVs: given a row that keeps them clear of a non-cooperative UAV
  kLostTrack,      ///< tracks: a non-cooperative UAV's, predicted without fixes past its bound, lost
};
inline constexpr int kControllerRuleCount = 14;
const char* AsString(ControllerRule rule);

/// A pair whose separation constraint was in this step's problem.
struct ConflictPair {
  int a = 0;  ///< index into StepReport::commands
  int b = 0;
  double lambda = 0.0;            ///< safety distance, m
  double required = 0.0;          ///< required planned separation at t + tau, m
  double sigma = 0.0;             ///< relative per-axis sigma, m
  double planned_distance = 0.0;  ///< |mu| of the commanded velocities at t + tau, m
  RequirementSource source = RequirementSource::kLambda;  ///< what set `required`
  /// The cylinder form (ControllerSettings::separation): `required` and `planned_distance` are
  /// horizontal, these the vertical ones (0 under the sphere); the pair keeps its requirement when
  /// it keeps either, m.
  double required_vertical = 0.0;
  double planned_vertical = 0.0;
};

/// What a step cut short by the wall clock answered with, mildest first.
enum class DeadlineFallback {
  kNone,          ///< the clock did not cut the step
  kNoSwapPlan,    ///< the swap plan's search ran out of time: the step was planned without a plan
  kBestSoFar,     ///< qp's refinement stopped: the last answer that passed its exact check
  kPreviousVelocities,  ///< clusters not planned in time fly their previous commands, checked against this step's rows
  kHover,         ///< clusters not planned in time hover (v = 0 keeps every pair's distance)
};
const char* AsString(DeadlineFallback fallback);  ///< "none", "no_swap_plan", "best_so_far", "previous_velocities", "hover"
/// A non-cooperative UAV's track this step: it gets no command.
struct IntruderTrack {
  int slot = 0;                  ///< index into Controller::uavs()
  Vec2 estimate = Vec2::Zero();  ///< filter position after this step's fix (if any), m
  Vec2 velocity = Vec2::Zero();  ///< filter velocity, m/s: the motion predicted for the step
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< filter position covariance, m^2
  bool had_fix = false;
  int rows = 0;  ///< cooperative UAVs given a row against it this step
  /// Predicted without fixes past the lost_track rule's bound: no longer avoided (rows 0) until
  /// its next fix starts it again.
  bool lost = false;
};

/// The step's entry in the risk ledger (docs/method.md, "Risk ledger"): sums of upper bounds on
/// the probability, given the controller's estimates, that a contact happens within the step.
struct StepRisk {
  double pairs = 0.0;         ///< pairs of cooperative UAVs
  double obstacles = 0.0;     ///< cooperative UAVs and obstacles
  double intruders = 0.0;     ///< cooperative UAVs and non-cooperative (or flagged) tracks
  double beyond_range = 0.0;  ///< the events farther apart than the ledger's range, bounded together
  int over_epsilon = 0;       ///< events whose bound exceeds their per-step epsilon
  int certain = 0;            ///< events whose bound is 1: a mean path within the bodies or the region
  double Total() const { return pairs + obstacles + intruders + beyond_range; }
};

/// Why a step's ledger exceeded its budget share (docs/method.md, "Mission budget").
enum class BudgetShortfall {
  kNone,         ///< kept
  /// the estimates at the step's start already spend more than the share, whatever the plan
  /// (hovering bounds every plan's pair and obstacle events from below): starts closer than the
  /// GPS can separate, or a mean path within the bodies (bound 1)
  kStartSeparation,
  kDeadline,     ///< the wall clock cut the step
  kFallback,     ///< the planner fell back: its plan falls short of its rows
  kYoungFilter,  ///< the single-fix or young-filter rule raised a pair above what the step could meet
  kPairs,        ///< the remaining cases, by the ledger's largest category
  kObstacles,
  kIntruders,
  kExhausted,    ///< the budget left was below the least epsilon the chance math covers
};
inline constexpr int kBudgetShortfallCount = 9;
const char* AsString(BudgetShortfall reason);  ///< kNone is "none"; results write null for it

/// The step's part of a mission budget; `active` false without one.
struct StepBudget {
  bool active = false;
  double epsilon = 0.0;    ///< eps_t: the per-event epsilon the step was planned at
  double share = 0.0;      ///< B_t = remaining / forecast_steps, what the step's epsilon aims at
  /// The most the step may spend and be kept: max(B_t, kBudgetBorrow R_t) (docs/method.md,
  /// "Mission budget"); a kept step over its share borrows from the steps after it.
  double limit = 0.0;
  /// What the budget booked for the step: its ledger within its limit, else its share (the rest
  /// is overrun).
  double charged = 0.0;
  double remaining = 0.0;  ///< R_t, before this step's ledger
  double forecast_steps = 0.0;  ///< N_t
  int replans = 0;         ///< re-plans at a smaller eps_t
  BudgetShortfall shortfall = BudgetShortfall::kNone;  ///< kNone: the ledger stayed within the limit
};

struct StepReport {
  int step = 0;  ///< 0 for the first step
  std::vector<UavCommand> commands;  ///< one per cooperative UAV active at the start of the step
  std::vector<IntruderTrack> intruders;  ///< one per tracked non-cooperative UAV
  std::vector<ConflictPair> pairs;
  /// The planner's answer (velocities are also in commands). Meaningful when commands is non-empty.
  StepSolution solution;
  double solve_ms = 0.0;  ///< wall clock of the solve, not reproducible
  /// The wall clock (step_deadline or step_time_limit) cut the step short, and with what it
  /// answered instead; kNone when it did not.
  DeadlineFallback deadline_fallback = DeadlineFallback::kNone;
  int deadline_hovering = 0;  ///< UAVs of the clusters the clock left hovering
  /// Least and greatest lambda over every active pair this step (also culled ones); +inf and
  /// -inf when fewer than two UAVs are active.
  double lambda_min = 0.0;
  double lambda_max = 0.0;
  /// Per ControllerRule: the UAVs or pairs it acted on this step (kSwapLookAhead: 1 when it
  /// did); 0 where it did not fire.
  std::array<int, kControllerRuleCount> rules_fired{};
  /// The swap plan's search rungs the clock let finish, when the clock stopped the search; -1
  /// when it did not (or there was no search).
  int swap_plan_rungs = -1;
  StepRisk risk;
  StepBudget budget;
};

/// What the wall clock decided in a step, as a live session records it when it answers: the
/// only facts of a step that its inputs do not determine. Controller::Replay takes them instead
/// of the clock, so that a session rebuilt from its inputs and these is the one that answered.
struct RecordedStep {
  double solve_ms = 0.0;    ///< StepReport::solve_ms
  int swap_plan_rungs = -1;  ///< StepReport::swap_plan_rungs
  /// For a step whose solve the clock cut (its solution's wall_clock_hit, clock_previous or
  /// clock_hovering): the planner's answer as given, taken instead of planning again.
  std::optional<StepSolution> solution;
  /// Which of the step's plans `solution` is: 0 the first, k its k-th budget re-plan
  /// (StepBudget::replans), the ones before it planned again without the clock.
  int solution_replan = 0;
};
/// The record of a step from its report.
RecordedStep RecordOf(const StepReport& report);

/// Per-UAV state the controller keeps.
struct ControlledUav {
  UavSpec spec;               ///< start is ignored: the first fix initialises the filter
  KalmanFilter filter;
  bool initialized = false;   ///< a first fix has been taken
  bool active = true;         ///< false once arrived (until a new target)
  Vec2 last_velocity = Vec2::Zero();
  bool holding = false;       ///< arrived with on_arrival hover: it stays in the airspace at its target
  bool track_lost = false;    ///< a non-cooperative UAV's track, lost (IntruderTrack::lost)
  /// The fix monitor's: a constant-velocity track of its fixes alone, the last window of
  /// normalised innovations squared, and whether their sum fails the test.
  KalmanFilter track{1.0, 1.0, 0.0};
  std::vector<double> nis{};
  bool flagged = false;
  /// 3D only: the altitude filter, and the last climb rate commanded.
  VerticalKalmanFilter vertical{1.0, 1.0, 0.0};
  double last_velocity_z = 0.0;
};

/// One step's input in 3D: fixes as Controller::Step takes them, with their altitudes
/// (one entry per slot, empty where there is no fix).
struct StepInput {
  const std::vector<std::optional<Vec2>>& fixes;
  const std::vector<std::optional<double>>& fixes_z;
  const std::vector<std::optional<Vec2>>* velocities = nullptr;  ///< as Step's second overload
  /// As Replay's: the step as it was answered once, the clock's facts in place of the clock.
  const RecordedStep* recorded = nullptr;
};

namespace internal {
class ControllerCore;
}

/// Not thread-safe per instance; solves of different instances are serialised by the planners.
class Controller {
 public:
  /// Requires settings and UAV specs that Validate() accepts (the start fields are not used).
  Controller(const ControllerSettings& settings, const std::vector<UavSpec>& uavs);
  ~Controller();
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;

  /// One step. `fixes` holds one entry per slot (uavs().size()); an empty entry means no fix
  /// this step: the filter predicts without an update. Entries of inactive UAVs are ignored.
  /// Requires a fix for every active UAV that is not yet initialised (see NeedsFix).
  const StepReport& Step(const std::vector<std::optional<Vec2>>& fixes);
  /// The same with velocity reports (one entry per slot, empty for none); only a
  /// non-cooperative UAV's is used (a cooperative UAV's velocity is its command).
  const StepReport& Step(const std::vector<std::optional<Vec2>>& fixes, const std::vector<std::optional<Vec2>>& velocities);
  /// The step as it was answered once, with `recorded` (RecordOf its report) in place of the
  /// clock: no deadline, and the same report, bit for bit, on any machine and under any load.
  const StepReport& Replay(const std::vector<std::optional<Vec2>>& fixes, const std::vector<std::optional<Vec2>>& velocities,
                           const RecordedStep& recorded);
  /// The step with altitudes (settings().dimensions == 3); the overloads above pass none.
  const StepReport& Step(const StepInput& input);

  /// Stops tracking a non-cooperative UAV that left the airspace; its slot stays.
  void Drop(int slot);
  /// Adds a UAV (a new slot at the end); its first fix initialises its filter.
  void Join(const UavSpec& spec);
  /// Removes a slot; later slots move down by one.
  void Leave(int slot);
  /// Replaces the obstacles (a live session's restriction coming or going): routes are planned
  /// again from each UAV's estimate at its next step.
  void SetObstacles(const std::vector<Obstacle>& obstacles);
  /// Changes a target. An arrived UAV becomes active again, its filter restarted by its next fix.
  void Retarget(int slot, const Vec2& target);
  /// The same in 3D: the target's altitude too, m.
  void Retarget(int slot, const Vec2& target, double target_z);

  int FindSlot(const std::string& id) const;  ///< -1 when absent
  bool NeedsFix(int slot) const {
    const ControlledUav& uav = uavs()[static_cast<std::size_t>(slot)];
    return uav.active && !uav.initialized;
  }
  const std::vector<ControlledUav>& uavs() const;
  const ControllerSettings& settings() const;
  int steps_taken() const;
  /// Every cooperative UAV has arrived (or holds); non-cooperative ones do not count.
  bool AllArrived() const;

 private:
  std::unique_ptr<internal::ControllerCore> core_;
};

}  // namespace ecaso
