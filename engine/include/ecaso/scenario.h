// The mission a user hands over: UAVs, their noise and limits, and how to plan.
// Units are SI throughout: metres, seconds, metres per second.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ecaso {

using Vec2 = Eigen::Vector2d;

/// A point a UAV must pass, in order, before its target: within `tolerance` of `position`.
struct Waypoint {
  Vec2 position = Vec2::Zero();  ///< m
  double tolerance = 1.0;        ///< pass radius, m (> 0)
  double z = 0.0;                ///< altitude, m; read only when Scenario::dimensions == 3
  bool operator==(const Waypoint&) const = default;
};

/// What a UAV does at its target. kLeave: it leaves the airspace (the paper's; the others no
/// longer avoid it). kHover: it stays there, and the others keep clear of it.
enum class OnArrival { kLeave, kHover };

struct UavSpec {
  std::string id;
  Vec2 start = Vec2::Zero();   ///< true start position, m
  Vec2 target = Vec2::Zero();  ///< target position, m
  double radius = 0.5;         ///< body radius r, m (> 0)
  double sigma = 1.0;          ///< GPS standard deviation per axis, m (> 0)
  double v_max = 5.0;          ///< speed limit, m/s (> 0)
  std::vector<Waypoint> waypoints;  ///< passed in order before the target
  OnArrival on_arrival = OnArrival::kLeave;
  /// false: traffic that takes no commands (another operator's drone, a lost link). The
  /// controller tracks it with a constant-velocity filter and the others keep clear of it
  /// (docs/method.md, "Non-cooperative traffic"); in simulation it flies its waypoints, then to
  /// its target, straight at v_max, and leaves the airspace there.
  bool cooperative = true;
  /// Simulation only: a drift the world adds to the UAV's motion, m/s (wind, a fault): it then
  /// does not fly its commands, and the fix monitor (FilterSettings::fix_monitor) can tell.
  Vec2 wind = Vec2::Zero();
  // The vertical channel, read only when Scenario::dimensions == 3 (docs/method.md, "Three dimensions").
  double start_z = 0.0;   ///< m
  double target_z = 0.0;  ///< m
  double wind_z = 0.0;    ///< simulation only, m/s
  /// GPS standard deviation of altitude, m (> 0); absent: 1.5 sigma, GPS being worse vertically.
  std::optional<double> sigma_vertical{};
  double v_max_vertical = 2.0;  ///< climb and descent rate limit, m/s (> 0)
  double SigmaVertical() const { return sigma_vertical.value_or(1.5 * sigma); }
  /// Simulation only: the UAV's link is lost from the start. It still reports fixes and the
  /// controller believes it cooperative, but the world flies it as a non-cooperative one (its
  /// waypoints, then its target, straight at v_max) whatever its commands; only the fix monitor
  /// can tell.
  bool lost_link = false;
  /// false: no target was given, which only a non-cooperative UAV may do (it takes no commands).
  /// A session needs none for it; the simulated world then flies its waypoints and it leaves the
  /// airspace at the last one (target is then unused). Last, so that positional initialisers of
  /// the fields above keep their meaning.
  bool has_target = true;
};

/// The floor and ceiling of a 3D scenario's airspace, m.
struct AltitudeBand {
  double min = 0.0;
  double max = 0.0;
  bool operator==(const AltitudeBand&) const = default;
};

/// The cylinder separation volume of a 3D scenario (the aviation form): a pair is in conflict only
/// when closer than `horizontal` in the plane and than `vertical` in altitude, centre to centre, m.
struct SeparationMinima {
  double horizontal = 0.0;
  double vertical = 0.0;
  bool operator==(const SeparationMinima&) const = default;
};

/// A polygon ring: its vertices in order (either orientation), the first not repeated at the end.
using Ring = std::vector<Vec2>;

enum class ObstacleShape { kPolygon, kCircle };

/// A region no UAV body may enter, in the scenario's frame: a building footprint or a no-fly
/// zone, grown by its buffer (docs/method.md, "Obstacles").
struct Obstacle {
  std::string name;  ///< unique; carried into results and pictures
  ObstacleShape shape = ObstacleShape::kPolygon;
  Ring outer;                  ///< kPolygon: a simple ring of at least 3 vertices, m
  std::vector<Ring> holes;     ///< kPolygon: free areas inside it, each a simple ring inside outer
  Vec2 center = Vec2::Zero();  ///< kCircle, m
  double radius = 0.0;         ///< kCircle, m (> 0)
  double buffer = 0.0;         ///< keep-out margin around it, m (>= 0)
  /// Vertical limits (ED-269's lower and upper), m: unused in the plane; in 3D the prism's bottom
  /// and top (absent: from the ground, unbounded above; docs/method.md, "Prisms in 3D").
  std::optional<double> lower;
  std::optional<double> upper;
};

/// Axis-aligned bounds of the operating area, m.
struct Area {
  Vec2 min = Vec2::Zero();
  Vec2 max = Vec2::Zero();
};

/// Multiplier of the default step guard the controller applies: 1, except in a sanitizer build
/// (CMake ECASO_SANITIZE), where code runs several times slower and the build sets 20 (CMake
/// ECASO_STEP_GUARD_SCALE). Tests that pass a wall-clock budget which some work must fit in scale
/// it by this too.
double StepGuardScale();
/// Whether this build has miqp's Bonmin solver (CMake ECASO_WITH_BONMIN, on by default).
bool HasBonmin();

enum class PlannerMethod { kMiqp, kNlp, kLinearized, kFixedMargin, kNone, kQp };
enum class SeparationForm { kPolygon, kPaperL1 };
/// miqp's solver of the step MIQCP. kBranchAndBound: the engine's own disjunctive
/// branch-and-bound with certified node bounds (docs/method.md, "miqp"). kBonmin: Bonmin B-BB,
/// the paper's solver.
enum class MiqpSolver { kBranchAndBound, kBonmin };
/// Where the per-axis sigma of the chance constraint comes from.
enum class UncertaintySource { kGps, kFilter };
/// Which Marcum-Q order turns epsilon into the safety distance.
/// kPaperQ2 exists only to reproduce the paper's under-estimate (errata section 1).
enum class ChanceFormula { kCorrectQ1, kPaperQ2 };

/// kDirectionFree requires D_th + s sqrt(2 ln(1/eps)) (at least lambda): safe whatever the
/// direction, so the guarantee holds in closed loop. kLean adds only the lean's first-order mean,
/// s^2 / |estimated offset| (capped at the direction-free distance): less detour, but measured
/// 1.1 to 1.4 times eps when pairs start pressed together. kNone keeps lambda, as the paper does.
enum class DirectionCorrection { kLean, kDirectionFree, kNone };

const char* AsString(PlannerMethod method);
const char* AsString(SeparationForm form);
const char* AsString(MiqpSolver solver);
const char* AsString(UncertaintySource source);
const char* AsString(ChanceFormula formula);
const char* AsString(DirectionCorrection correction);
const char* AsString(OnArrival on_arrival);
const char* AsString(ObstacleShape shape);

/// Switches of the controller's rules (docs/method.md, "Rules"), each on by default but opposed_flows. A rule also
/// needs its method: those marked qp act only under method qp. The landing order's switch is
/// Scenario::arrival_priority, the swap plan's PlannerSettings::swap_plan, the roundabout's
/// roundabout_deg = 0.
struct RuleSwitches {
  bool single_fix = true;       ///< the direction-free distance while an estimate rests on one fix
  bool young_filter = true;     ///< qp: the chord's risk bounded while a filter is young
  bool critical_path = true;    ///< qp: slowing weighs more than turning on the critical path
  bool swap_look_ahead = true;  ///< qp: the rows look further ahead in a symmetric swap
  bool stall_rule = true;       ///< qp: a stalled UAV may step back and turn
  bool sides_unknown = true;    ///< qp: a pair whose sides are unknown moves as one
  bool no_closing_rows = true;  ///< qp: a pair inside its circle may not close
  bool intruder = true;         ///< the fleet keeps clear of non-cooperative UAVs (off: for comparison only)
  bool opposed_flows = false;   ///< routes avoid legs that run against other routes' legs at the same time (off by default)
  bool operator==(const RuleSwitches&) const = default;
};

/// Settings of the per-step planner. Each field's default is the documented one.
struct PlannerSettings {
  PlannerMethod method = PlannerMethod::kQp;  ///< chosen by measurement (README "Which method")
  SeparationForm separation = SeparationForm::kPolygon;  ///< miqp only
  MiqpSolver miqp_solver = MiqpSolver::kBranchAndBound;  ///< miqp only
  int faces = 8;                                         ///< polygon faces N, 3..64
  UncertaintySource uncertainty = UncertaintySource::kGps;
  ChanceFormula chance_formula = ChanceFormula::kCorrectQ1;
  double margin = 1.0;  ///< fixed-margin baseline: required |mu| = D_th + margin, m (>= 0)
  /// Wall-clock guard per step, s: a safety net, absent means 10 tau. Set it (e.g. tau / 2) for
  /// real-time use; a step it stops depends on the machine's speed, so results then stop being
  /// reproducible, and each such step is counted in metrics.solver.wall_clock_hits.
  std::optional<double> step_time_limit;
  /// Deterministic primary budgets: results depend on these, never on the clock
  /// unless the wall-clock guard fires (then it is reported).
  int max_iterations = 300;        ///< Ipopt iterations per solve
  int node_limit = 1000;           ///< miqp nodes per cluster: relaxations solved (a QCQP, or a Bonmin NLP)
  int tree_iteration_limit = 150;  ///< miqp_solver bonmin: Ipopt iterations per cluster, summed over its tree
  /// Anticlockwise "roundabout" rotation of the separation normal for closing pairs, degrees.
  /// Breaks symmetric head-on stalls; 0 disables it.
  double roundabout_deg = 20.0;
  /// Under uncertainty = filter, how the required distance allows for the separation direction
  /// being taken from the same noisy estimate (docs/method.md, "Direction lean"). No effect under
  /// gps, whose sigma exceeds the filter's error by far more than the lean.
  DirectionCorrection direction_correction = DirectionCorrection::kDirectionFree;
  /// qp only: how far ahead each pair's half-plane must hold under the planned velocities, s, in
  /// [0, 30]; values up to tau mean the step alone. Pairs that would meet within it turn early,
  /// by a little, instead of late, by a lot (ORCA's time horizon); docs/method.md, "qp".
  double look_ahead = 3.0;
  /// qp only: at the start of a mission that is a symmetric swap of at least 16 UAVs too
  /// crowded for one roundabout ring (circle-K), search a whole-mission plan that keeps lambda
  /// within 1.10 of the time bound, and steer each UAV along it under the unchanged chance
  /// constraint (docs/method.md, "Swap plan"). It lands such swaps on time for more distance;
  /// false turns out of the crowd step by step instead.
  bool swap_plan = true;
  RuleSwitches rules;
};

struct FilterSettings {
  /// Process noise q: Q = q * G * G^T, (m/s^2)^2. 0 is the paper's choice.
  double process_noise = 0.0;
  /// The same q for a non-cooperative UAV's constant-velocity track, (m/s^2)^2: its velocity is
  /// not known, so its filter allows it to change by about sqrt(q) m/s^2.
  double intruder_process_noise = 1.0;
  /// Tests each fix against the filter's prediction (docs/method.md, "Fix monitor"): a UAV
  /// whose fixes disagree is flagged, and treated as non-cooperative until they agree again.
  bool fix_monitor = false;
  /// Fixes each UAV takes at rest on its pad before t = 0: its filter starts from their mean,
  /// P0 = sigma^2 / n. 1 (the paper's) starts from one fix. UAVs that join later start from one.
  int preflight_fixes = 1;
};

struct OutputSettings {
  bool trajectories = true;
  bool diagnostics = false;
  /// Per step, the controller's rules that fired and the qp stage that answered
  /// (MissionResult::steps), and each diagnostic's requirement source.
  bool rules = false;
};

/// A mission-level risk budget (docs/method.md, "Mission budget").
struct RiskSettings {
  /// Allowed probability of any contact (pairs, obstacles, tracks) over the whole mission, (0, 1);
  /// absent: every step plans at `epsilon`.
  std::optional<double> mission;
};

struct Scenario {
  std::string name = "scenario";
  double epsilon = 0.01;  ///< allowed pairwise collision probability per step, (0, 1)
  /// The input set `epsilon` (a reader's or a sweep's): a mission budget refuses it.
  bool epsilon_set = false;
  RiskSettings risk;
  double tau = 1.0;       ///< time step, s
  std::uint64_t seed = 1;
  int max_steps = 2000;
  double arrival_tolerance = 0.1;  ///< m
  /// `deadlock` after this many steps in which no UAV got closer to its target (by its estimate)
  /// than its last mark by more than max(0.5 m, 3 sigma of its estimate), and none arrived.
  int stall_steps = 20;
  /// Pads closer than the required separation: the lower-indexed UAV lands first and the other
  /// holds clear of its pad meanwhile (docs/method.md, "Landing order"). False is the old
  /// behaviour, in which both hover short of their pads until the stall detector fires.
  bool arrival_priority = true;
  std::optional<Area> area;
  PlannerSettings planner;
  FilterSettings filter;
  OutputSettings output;
  std::vector<UavSpec> uavs;
  std::vector<Obstacle> obstacles;
  /// Allowed probability that a UAV's body touches one obstacle within a step; absent: epsilon.
  std::optional<double> obstacle_epsilon;
  /// Live sessions only (a mission refuses it): the wall clock a step must answer within, s;
  /// absent means tau / 2 (StepDeadline). See ControllerSettings::step_deadline.
  std::optional<double> step_deadline;
  /// 2: the plane (the paper's); 3: each UAV also has an altitude and a vertical channel
  /// (docs/method.md, "Three dimensions"). Every 3D field is unread in 2D.
  int dimensions = 2;
  std::optional<AltitudeBand> altitude{};  ///< required in 3D
  /// 3D only: the cylinder separation volume; absent, a pair conflicts inside the sphere of
  /// radius r_a + r_b (docs/method.md, "Cylinder separation").
  std::optional<SeparationMinima> separation{};

  double ObstacleEpsilon() const { return obstacle_epsilon.value_or(epsilon); }
  /// The explicit step_time_limit, else 10 tau, s: what the scenario asks for, as results report it
  /// and the service's cap checks it. The guard the controller applies stretches the default by
  /// StepGuardScale() (ControllerSettings::StepTimeLimit), which is the build's doing, so a sanitizer
  /// build's results keep the bytes of a normal build's.
  double StepTimeLimit() const { return planner.step_time_limit.value_or(10.0 * tau); }
  double StepDeadline() const { return step_deadline.value_or(0.5 * tau); }
};

}  // namespace ecaso
