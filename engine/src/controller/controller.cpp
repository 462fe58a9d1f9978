#include "ecaso/controller.h"

#include "controller/clock_for_testing.h"
#include "controller/controller_core.h"
#include "controller/critical_path.h"
#include "controller/fix_monitor.h"
#include "controller/intruder_rule.h"
#include "controller/roundabout.h"
#include "controller/sides_unknown.h"
#include "ecaso/validation.h"
#include "step/planners_internal.h"

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace ecaso {
namespace {

using Clock = std::chrono::steady_clock;

// A replayed step's solve budget: no clock, in a span the steady clock's arithmetic still holds.
constexpr double kNoClockSeconds = 1e6;

double Milliseconds(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// A UAV's straight-line flight time from `from` to its own target at v_max, s: the landing
// order's key.
double StraightFlightTime(const UavSpec& spec, const Vec2& from) { return (spec.target - from).norm() / spec.v_max; }

// Of a symmetric 2 x 2 matrix, in closed form.
double LargestEigenvalue(const Eigen::Matrix2d& m) {
  const double half_trace = 0.5 * (m(0, 0) + m(1, 1));
  const double half_gap = 0.5 * (m(0, 0) - m(1, 1));
  return half_trace + std::hypot(half_gap, 0.5 * (m(0, 1) + m(1, 0)));
}

}  // namespace

const char* AsString(DeadlineFallback fallback) {
  switch (fallback) {
    case DeadlineFallback::kNone: return "none";
    case DeadlineFallback::kNoSwapPlan: return "no_swap_plan";
    case DeadlineFallback::kBestSoFar: return "best_so_far";
    case DeadlineFallback::kPreviousVelocities: return "previous_velocities";
    case DeadlineFallback::kHover: return "hover";
  }
  return "unknown";
}

RecordedStep RecordOf(const StepReport& report) {
  RecordedStep recorded;
  recorded.solve_ms = report.solve_ms;
  recorded.swap_plan_rungs = report.swap_plan_rungs;
  const StepSolution& s = report.solution;
  if (s.wall_clock_hit || s.clock_previous > 0 || s.clock_hovering > 0) {
    recorded.solution = s;
    // The clock ends a budget's re-plans: the cut plan is the step's last.
    recorded.solution_replan = report.budget.replans;
  }
  return recorded;
}

ControllerSettings ControllerSettingsOf(const Scenario& scenario) {
  ControllerSettings settings;
  settings.epsilon = scenario.epsilon;
  settings.tau = scenario.tau;
  settings.arrival_tolerance = scenario.arrival_tolerance;
  settings.arrival_priority = scenario.arrival_priority;
  settings.planner = scenario.planner;
  settings.filter = scenario.filter;
  settings.obstacles = scenario.obstacles;
  settings.obstacle_epsilon = scenario.ObstacleEpsilon();
  settings.dimensions = scenario.dimensions;
  if (scenario.altitude) settings.altitude = *scenario.altitude;
  settings.separation = scenario.separation;
  settings.step_deadline = scenario.step_deadline;
  settings.mission_risk = scenario.risk.mission;
  return settings;
}

Scenario ScenarioOf(const ControllerSettings& settings) {
  Scenario scenario;
  scenario.epsilon = settings.epsilon;
  scenario.tau = settings.tau;
  scenario.arrival_tolerance = settings.arrival_tolerance;
  scenario.arrival_priority = settings.arrival_priority;
  scenario.planner = settings.planner;
  scenario.filter = settings.filter;
  scenario.obstacles = settings.obstacles;
  // A budget is exclusive with an obstacle_epsilon given: its settings' is the default epsilon's.
  if (settings.mission_risk) scenario.risk.mission = settings.mission_risk;
  else scenario.obstacle_epsilon = settings.obstacle_epsilon;
  scenario.dimensions = settings.dimensions;
  if (settings.dimensions == 3) scenario.altitude = settings.altitude;
  scenario.separation = settings.separation;
  scenario.step_deadline = settings.step_deadline;
  return scenario;
}

Controller::Controller(const ControllerSettings& settings, const std::vector<UavSpec>& uavs)
    : core_(std::make_unique<internal::ControllerCore>(settings, uavs)) {}
Controller::~Controller() = default;
Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;

const StepReport& Controller::Step(const std::vector<std::optional<Vec2>>& fixes) { return core_->Step(fixes); }
const StepReport& Controller::Step(const std::vector<std::optional<Vec2>>& fixes,
                                   const std::vector<std::optional<Vec2>>& velocities) {
  return core_->Step(fixes, &velocities);
}
const StepReport& Controller::Replay(const std::vector<std::optional<Vec2>>& fixes,
                                     const std::vector<std::optional<Vec2>>& velocities, const RecordedStep& recorded) {
  return core_->Step(fixes, &velocities, &recorded);
}
const StepReport& Controller::Step(const StepInput& input) {
  return core_->Step(input.fixes, input.velocities, input.recorded, &input.fixes_z);
}
void Controller::Drop(int slot) { core_->Drop(slot); }
void Controller::Join(const UavSpec& spec) { core_->Join(spec); }
void Controller::Leave(int slot) { core_->Leave(slot); }
void Controller::Retarget(int slot, const Vec2& target) { core_->Retarget(slot, target); }
void Controller::Retarget(int slot, const Vec2& target, double target_z) { core_->Retarget(slot, target, target_z); }
void Controller::SetObstacles(const std::vector<Obstacle>& obstacles) { core_->SetObstacles(obstacles); }
const std::vector<ControlledUav>& Controller::uavs() const { return core_->uavs(); }
const ControllerSettings& Controller::settings() const { return core_->settings(); }
int Controller::steps_taken() const { return core_->steps_taken(); }

int Controller::FindSlot(const std::string& id) const {
  const std::vector<ControlledUav>& all = uavs();
  for (std::size_t k = 0; k < all.size(); ++k)
    if (all[k].spec.id == id) return static_cast<int>(k);
  return -1;
}

bool Controller::AllArrived() const {
  const std::vector<ControlledUav>& all = uavs();
  return std::none_of(all.begin(), all.end(),
                      [](const ControlledUav& u) { return u.active && !u.holding && u.spec.cooperative; });
}

namespace internal {

ControllerCore::ControllerCore(const ControllerSettings& settings, const std::vector<UavSpec>& uavs)
    : settings_(settings),
      rules_(ActiveRules(settings)),
      requirements_(settings, rules_),
      planner_(MakeGuidedStepPlanner(settings.planner)),
      routes_(settings.obstacle_epsilon, settings.planner.rules.opposed_flows),
      keep_out_(settings.obstacle_epsilon),
      step_epsilon_(settings.epsilon),
      step_obstacle_epsilon_(settings.obstacle_epsilon) {
  if (settings.mission_risk) budget_.emplace(*settings.mission_risk);
  if (settings.dimensions == 3) ledger_.SetCylinder(settings.separation);
  uavs_.reserve(uavs.size());
  for (const UavSpec& spec : uavs) Join(spec);
  if (!settings_.obstacles.empty()) SetObstacles(settings_.obstacles);
}

void ControllerCore::SetObstacles(const std::vector<Obstacle>& obstacles) {
  swap_plan_.Drop();
  settings_.obstacles = obstacles;
  if (three_d()) {
    // Routes go round the prisms no UAV of the fleet can pass over or under inside the band.
    const double z = boost::math::quantile(boost::math::complement(boost::math::normal(), settings_.obstacle_epsilon));
    double margin = 0.0;
    for (const ControlledUav& uav : uavs_) margin = std::max(margin, uav.spec.radius + z * uav.spec.SigmaVertical());
    routes_.SetObstacles(RoutedPrisms(obstacles, settings_.altitude, margin));
    prisms_ = ObstacleMap(obstacles);
  } else {
    routes_.SetObstacles(obstacles);
  }
  keep_out_.Reset(KeepOutMap());
  UpdateAirspace();
}

void ControllerCore::UpdateAirspace() {
  // A non-cooperative UAV's waypoints are its own path, not the controller's to route.
  airspace_ = !settings_.obstacles.empty() || std::any_of(uavs_.begin(), uavs_.end(), [](const ControlledUav& u) {
                return u.spec.cooperative && !u.spec.waypoints.empty();
              });
}

void ControllerCore::Join(const UavSpec& spec) {
  swap_plan_.Drop();
  const double process_noise = spec.cooperative ? settings_.filter.process_noise : settings_.filter.intruder_process_noise;
  ControlledUav uav{spec, KalmanFilter(settings_.tau, spec.sigma, process_noise)};
  if (three_d()) uav.vertical = VerticalKalmanFilter(settings_.tau, spec.SigmaVertical(), process_noise);
  uavs_.push_back(std::move(uav));
  uncertainty_.push_back({0.0, spec.radius, true, true});
  landing_order_.Join();
  stall_rule_.Join();
  routes_.Join();
  if (spec.cooperative && !spec.waypoints.empty()) airspace_ = true;
}

void ControllerCore::Drop(int slot) {
  ControlledUav& uav = uavs_[static_cast<std::size_t>(slot)];
  uav.active = false;
  uav.initialized = false;
}

void ControllerCore::Leave(int slot) {
  swap_plan_.Drop();
  uavs_.erase(uavs_.begin() + slot);
  uncertainty_.erase(uncertainty_.begin() + slot);
  landing_order_.Leave(slot);
  stall_rule_.Leave(slot);
  routes_.Leave(slot);
  UpdateAirspace();
}

void ControllerCore::Retarget(int slot, const Vec2& target, std::optional<double> target_z) {
  swap_plan_.Drop();
  ControlledUav& uav = uavs_[slot];
  uav.spec.target = target;
  if (target_z) uav.spec.target_z = *target_z;
  uav.holding = false;
  routes_.Invalidate(slot);
  if (uav.initialized) landing_order_.SetKey(slot, StraightFlightTime(uav.spec, uav.filter.Position()));
  if (!uav.active) {
    // The filter was not tracking the UAV while it was parked: start it again from a fix.
    uav.active = true;
    uav.initialized = false;
    uav.last_velocity = Vec2::Zero();
    uav.last_velocity_z = 0.0;
  }
}

const StepReport& ControllerCore::Step(const std::vector<std::optional<Vec2>>& fixes,
                                      const std::vector<std::optional<Vec2>>* velocities,
                                      const RecordedStep* recorded, const std::vector<std::optional<double>>* fixes_z) {
  recorded_ = recorded;
  report_.step = steps_taken_;
  report_.rules_fired.fill(0);
  report_.deadline_fallback = DeadlineFallback::kNone;
  report_.deadline_hovering = 0;
  // A session's deadline counts from here: filters, rules and the swap plan's search spend it too.
  // Planning stops at kPlanningShare of it; the rest is for the answer's text and the store's
  // commit, and for a solver iteration that runs past the clock.
  constexpr double kPlanningShare = 0.8;
  step_deadline_ = settings_.step_deadline && !recorded
                       ? std::optional<Clock::time_point>(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                                             std::chrono::duration<double>(kPlanningShare * *settings_.step_deadline)))
                       : std::nullopt;
  Filter(fixes, velocities, fixes_z);
  report_.budget = StepBudget{};
  floor_over_share_ = false;
  if (budget_) {
    report_.budget = budget_->Plan(StepsLeft(), static_cast<int>(report_.commands.size()));
    SetStepEpsilon(report_.budget.epsilon);
  }
  BuildProblem();
  if (problem_.uavs.empty()) {
    report_.solution = StepSolution{};
    report_.solve_ms = recorded ? recorded->solve_ms : 0.0;
  } else {
    // The guard bounds the whole step: a swap plan's search (at most kGuardShare of it) counts.
    const Clock::time_point solve_began = Clock::now();
    double budget = settings_.StepTimeLimit() - 1e-3 * swap_plan_search_ms_;
    if (step_deadline_) budget = std::min(budget, std::chrono::duration<double>(*step_deadline_ - solve_began).count());
    // A replayed step that the clock did not cut is planned without one (its deterministic
    // budgets end it as they did); one that it cut takes the answer it gave.
    if (recorded && recorded->solution && recorded->solution_replan == 0) report_.solution = *recorded->solution;
    else report_.solution = planner_->SolveGuided(problem_, guidance_, SolveBudget{SolveSeconds(budget, 0)});
    report_.solve_ms = recorded ? recorded->solve_ms : swap_plan_search_ms_ + Milliseconds(Clock::now() - solve_began);
    const StepSolution& solution = report_.solution;
    report_.deadline_hovering = solution.clock_hovering;
    if (solution.clock_hovering > 0) report_.deadline_fallback = DeadlineFallback::kHover;
    else if (solution.clock_previous > 0) report_.deadline_fallback = DeadlineFallback::kPreviousVelocities;
    else if (solution.wall_clock_hit) report_.deadline_fallback = DeadlineFallback::kBestSoFar;
    if (budget_) KeepBudget(solve_began);
  }
  if (report_.deadline_fallback == DeadlineFallback::kNone && swap_plan_cut_) report_.deadline_fallback = DeadlineFallback::kNoSwapPlan;
  GuardVelocities(report_.solution);
  Command();
  if (three_d()) {
    CommandVertical(report_.solution);
    Account();
  }
  if (budget_) {
    const BudgetShortfall why = report_.risk.Total() > report_.budget.share ? Shortfall() : BudgetShortfall::kNone;
    if (report_.risk.Total() > report_.budget.limit) report_.budget.shortfall = why;
    report_.budget.charged = StepCharge(report_.risk.Total(), report_.budget);
    budget_->Spend(report_.risk, report_.budget, why == BudgetShortfall::kStartSeparation);
  }
  ++steps_taken_;
  recorded_ = nullptr;
  return report_;
}

void ControllerCore::Filter(const std::vector<std::optional<Vec2>>& fixes,
                            const std::vector<std::optional<Vec2>>* velocities,
                            const std::vector<std::optional<double>>* fixes_z) {
  report_.intruders.clear();
  for (std::size_t k = 0; k < uavs_.size(); ++k) {
    ControlledUav& uav = uavs_[k];
    if (!uav.active) continue;
    const std::optional<Vec2>& fix = k < fixes.size() ? fixes[k] : std::nullopt;
    if (!uav.spec.cooperative) {
      // A track at its own velocity: without a report, unknown at the first fix (zero mean, up
      // to v_max in any direction).
      const std::optional<Vec2> velocity =
          velocities && k < velocities->size() ? (*velocities)[k] : std::optional<Vec2>{};
      // A velocity report is as good as two fixes a step apart: sigma / tau per axis.
      const double velocity_sigma = uav.spec.sigma / settings_.tau;
      if (!uav.initialized || (uav.track_lost && fix)) {
        if (!fix) continue;
        if (velocity) uav.filter.InitializeTrack(*fix, *velocity, velocity_sigma * velocity_sigma);
        else uav.filter.InitializeTrack(*fix, Vec2::Zero(), 0.5 * uav.spec.v_max * uav.spec.v_max);
        uav.initialized = true;
        uav.track_lost = false;
      } else if (!uav.track_lost) {
        uav.filter.PredictTrack();
        if (fix && velocity) uav.filter.UpdateWithVelocity(*fix, *velocity, velocity_sigma);
        else if (fix) uav.filter.Update(*fix);
        // lost_track: a guess this much worse than a fix is not a track to keep clear of.
        const double bound = kLostTrackSigmas * uav.spec.sigma;
        if (!fix && On(rules_, ControllerRule::kLostTrack) &&
            LargestEigenvalue(uav.filter.covariance().topLeftCorner<2, 2>()) > bound * bound) {
          uav.track_lost = true;
          Fired(ControllerRule::kLostTrack, 1);
        }
      }
      uav.last_velocity = uav.filter.Velocity();
      report_.intruders.push_back({static_cast<int>(k), uav.filter.Position(), uav.filter.Velocity(),
                                   uav.filter.covariance().topLeftCorner<2, 2>(), fix.has_value(), 0, uav.track_lost});
      continue;
    }
    const bool monitor = settings_.filter.fix_monitor;
    if (!uav.initialized) {
      // Callers check NeedsFix first; without a fix there is nothing to start from.
      if (!fix) continue;
      // Only a UAV on its pad at the first step has pad fixes behind its first fix.
      const int pad_fixes = steps_taken_ == 0 ? settings_.filter.preflight_fixes : 1;
      uav.filter.Initialize(*fix, pad_fixes);
      uav.initialized = true;
      if (three_d()) {
        const std::optional<double> fix_z = fixes_z && k < fixes_z->size() ? (*fixes_z)[k] : std::nullopt;
        uav.vertical.Initialize(fix_z.value_or(uav.spec.start_z), pad_fixes);
      }
      landing_order_.SetKey(static_cast<int>(k), StraightFlightTime(uav.spec, *fix));
      if (monitor) {
        uav.track = KalmanFilter(settings_.tau, uav.spec.sigma, settings_.filter.intruder_process_noise);
        uav.track.InitializeTrack(*fix, Vec2::Zero(), 0.5 * uav.spec.v_max * uav.spec.v_max);
        uav.nis.clear();
        uav.flagged = false;
      }
    } else {
      uav.filter.Predict(uav.last_velocity);
      if (fix && monitor) {
        const Eigen::Matrix2d innovation_covariance =
            uav.filter.covariance().topLeftCorner<2, 2>() + uav.spec.sigma * uav.spec.sigma * Eigen::Matrix2d::Identity();
        uav.flagged = MonitorVerdict(uav.nis, Nis(*fix - uav.filter.Position(), innovation_covariance), uav.flagged);
      }
      if (fix) uav.filter.Update(*fix);
      if (three_d()) {
        uav.vertical.Predict(uav.last_velocity_z);
        if (fixes_z && k < fixes_z->size() && (*fixes_z)[k]) uav.vertical.Update(*(*fixes_z)[k]);
      }
      // The track the others fly against while it is flagged: its fixes alone, not its commands.
      if (monitor) {
        uav.track.PredictTrack();
        if (fix) uav.track.Update(*fix);
      }
    }
    const double plan_sigma = settings_.planner.uncertainty == UncertaintySource::kFilter
                                  ? std::sqrt(uav.filter.PredictedPositionVariance())
                                  : uav.spec.sigma;
    uncertainty_[k] = UncertaintyOf(uav.filter.covariance().topLeftCorner<2, 2>(), uav.spec.sigma, plan_sigma, uav.spec.radius);
  }
  report_.commands.clear();
  for (std::size_t k = 0; k < uavs_.size(); ++k) {
    const ControlledUav& uav = uavs_[k];
    if (!uav.active || !uav.initialized || !uav.spec.cooperative) continue;
    UavCommand command;
    command.slot = static_cast<int>(k);
    command.estimate = uav.filter.Position();
    command.covariance = uav.filter.covariance().topLeftCorner<2, 2>();
    command.had_fix = k < fixes.size() && fixes[k].has_value();
    command.flagged = uav.flagged;
    if (three_d()) {
      command.estimate_z = uav.vertical.Position();
      command.variance_z = uav.vertical.PositionVariance();
    }
    report_.commands.push_back(command);
  }
}

// lambda over every active pair, for the safety_distance metric, without visiting K^2 pairs:
// lambda depends only on the two sigmas and radii, so the pairs of distinct (sigma, radius)
// classes give the same least and greatest value.
void ControllerCore::LambdaRange() {
  report_.lambda_min = std::numeric_limits<double>::infinity();
  report_.lambda_max = -std::numeric_limits<double>::infinity();
  classes_.clear();
  for (const UavCommand& command : report_.commands)
    ++classes_[{uncertainty_[command.slot].sigma, uavs_[command.slot].spec.radius}];
  for (auto first = classes_.begin(); first != classes_.end(); ++first) {
    for (auto second = first; second != classes_.end(); ++second) {
      if (first == second && first->second < 2) continue;
      const double sigma_rel = std::hypot(first->first.first, second->first.first);
      const double lambda = requirements_.Lambda(sigma_rel, first->first.second + second->first.second);
      report_.lambda_min = std::min(report_.lambda_min, lambda);
      report_.lambda_max = std::max(report_.lambda_max, lambda);
    }
  }
}

void ControllerCore::BuildProblem() {
  const PlannerSettings& planner = settings_.planner;
  problem_.tau = settings_.tau;
  swap_plan_search_ms_ = 0.0;
  swap_plan_cut_ = false;
  report_.swap_plan_rungs = -1;
  // A half-plane is convex: a step that starts inside it stays inside, so linearized needs no
  // midpoint rows; the exact and disjunctive forms do (see StepProblem).
  problem_.midpoint_checks = planner.method != PlannerMethod::kLinearized;
  problem_.uavs.clear();
  problem_.pairs.clear();
  problem_.obstacle_rows.clear();
  problem_.obstacle_faces.clear();
  escaping_.assign(report_.commands.size(), 0);
  slot_of_.clear();
  own_targets_.clear();
  covariances_.clear();
  largest_radius_ = 0.0;
  largest_sigma_ = 0.0;
  problem_.three_d = three_d();
  problem_.altitude = settings_.altitude;
  for (const UavCommand& command : report_.commands) {
    slot_of_.push_back(command.slot);
    const UavSpec& spec = uavs_[command.slot].spec;
    problem_.uavs.push_back({command.estimate, spec.target, spec.v_max});
    if (problem_.three_d) {
      PlanningUav& planned = problem_.uavs.back();
      planned.z = command.estimate_z;
      planned.target_z = spec.target_z;
      planned.v_max_vertical = spec.v_max_vertical;
      planned.sigma_vertical = spec.SigmaVertical();
    }
    own_targets_.push_back(spec.target);
    covariances_.push_back(command.covariance);
    largest_radius_ = std::max(largest_radius_, spec.radius);
    largest_sigma_ = std::max(largest_sigma_, uncertainty_[command.slot].sigma);
  }
  guidance_.Reset(problem_.uavs.size());
  guidance_.look_ahead = planner.look_ahead;
  for (const int slot : slot_of_) guidance_.previous.push_back(uavs_[slot].last_velocity);
  LambdaRange();
  if (planner.method == PlannerMethod::kNone) return;
  if (problem_.three_d) {
    guidance_.greedy.clear();  // the 3D planner flies GreedyVelocity3's straight lines
    if (airspace_) ApplyAirspaceRules3();
    BuildPairs3();
    if (On(rules_, ControllerRule::kStallRule)) {
      // A UAV waits rather than turns within the largest R of its pairs from its target.
      bounds_.assign(problem_.uavs.size(), 0.0);
      variances_z_.clear();
      for (const UavCommand& command : report_.commands) variances_z_.push_back(command.variance_z);
      for (const PairConstraint& pair : problem_.pairs)
        for (const int k : {pair.a, pair.b})
          bounds_[static_cast<std::size_t>(k)] = std::max(bounds_[static_cast<std::size_t>(k)], pair.required);
      Fired(ControllerRule::kStallRule, stall_rule_.Apply3(problem_, guidance_, slot_of_, covariances_, variances_z_, bounds_));
    }
    return;
  }
  bounds_.clear();
  for (const int slot : slot_of_) bounds_.push_back(requirements_.Bound(uncertainty_[slot], largest_radius_, largest_sigma_));
  ApplyUavRules();
  fired_before_pairs_ = report_.rules_fired;
  BuildPairs();
  const bool flagged = std::any_of(report_.commands.begin(), report_.commands.end(), [](const UavCommand& c) { return c.flagged; });
  if ((!report_.intruders.empty() || flagged) && On(rules_, ControllerRule::kIntruder)) ApplyIntruderRule();
}

// Each cooperative UAV near a non-cooperative one gets a row that keeps the pair's whole chord,
// with the intruder flying its predicted velocity, outside the pair's required distance; a UAV
// that must move to keep it may end the step farther from its goal.
void ControllerCore::ApplyIntruderRule() {
  const double tau = settings_.tau;
  const double horizon = std::max(tau, settings_.planner.look_ahead);
  // Against one track: every cooperative UAV of the problem but itself.
  auto against = [&](int own_slot, const KalmanFilter& filter, double radius) {
    const double variance = std::max(LargestEigenvalue(filter.PredictedPositionCovariance(0.0)),
                                     LargestEigenvalue(filter.PredictedPositionCovariance(tau)));
    const IntruderPrediction prediction{filter.Position(), filter.Velocity(), variance, radius};
    int rows = 0;
    for (std::size_t i = 0; i < problem_.uavs.size(); ++i) {
      const int slot = slot_of_[i];
      if (slot == own_slot || uavs_[static_cast<std::size_t>(slot)].flagged) continue;
      const PlanningUav& uav = problem_.uavs[i];
      const IntruderUav own{uav.position, guidance_.greedy[i], uncertainty_[static_cast<std::size_t>(slot)].sigma,
                            uavs_[static_cast<std::size_t>(slot)].spec.radius, uav.v_max};
      bool pushed = false;
      if (!AddIntruderRow(static_cast<int>(i), own, prediction, step_epsilon_, tau, horizon, problem_, pushed)) continue;
      ++rows;
      if (pushed) guidance_.uavs[i].may_retreat = true;
    }
    Fired(ControllerRule::kIntruder, rows);
    return rows;
  };
  for (IntruderTrack& track : report_.intruders) {
    if (track.lost) continue;
    const ControlledUav& intruder = uavs_[static_cast<std::size_t>(track.slot)];
    track.rows = against(track.slot, intruder.filter, intruder.spec.radius);
  }
  for (const UavCommand& command : report_.commands) {
    const ControlledUav& uav = uavs_[static_cast<std::size_t>(command.slot)];
    if (uav.flagged) against(command.slot, uav.track, uav.spec.radius);
  }
}

// The rules that act on UAVs, in the order in which each reads what the one before wrote: the
// landing order sets plan targets, the stall rule measures progress to them, the critical path
// weighs flights to the UAVs' own targets, and a swap plan then overrides both the preferred
// velocities and the weights.
void ControllerCore::ApplyUavRules() {
  const std::size_t n = problem_.uavs.size();
  if (On(rules_, ControllerRule::kLandingOrder) && n >= 2) {
    const double reach = *std::max_element(bounds_.begin(), bounds_.end());
    Fired(ControllerRule::kLandingOrder,
          landing_order_.Assign(problem_, slot_of_, reach, settings_.tau, [this](int a, int b, double distance) {
            return Requirement(slot_of_[a], slot_of_[b], distance).required;
          }));
  }
  if (airspace_) ApplyAirspaceRules();
  if (On(rules_, ControllerRule::kStallRule))
    Fired(ControllerRule::kStallRule, stall_rule_.Apply(problem_, guidance_, slot_of_, covariances_, bounds_));
  if (On(rules_, ControllerRule::kCriticalPath) || On(rules_, ControllerRule::kSwapLookAhead) ||
      On(rules_, ControllerRule::kSwapPlan)) {
    const CriticalPath::Verdict verdict =
        CriticalPath::Apply(problem_, guidance_, own_targets_, settings_.tau, On(rules_, ControllerRule::kCriticalPath));
    Fired(ControllerRule::kCriticalPath, verdict.weighted);
    if (verdict.symmetric_swap) {
      if (On(rules_, ControllerRule::kSwapPlan) && steps_taken_ == 0 && !airspace_)
        swap_plan_search_ms_ = swap_plan_.Plan(problem_, slot_of_, uavs_, report_.lambda_max, settings_, steps_taken_,
                                               step_deadline_, recorded_ ? &recorded_->swap_plan_rungs : nullptr,
                                               report_.swap_plan_rungs, swap_plan_cut_);
      if (!swap_plan_.Following(steps_taken_) && On(rules_, ControllerRule::kSwapLookAhead)) {
        guidance_.look_ahead = std::max(guidance_.look_ahead, kSwapLookAhead);
        Fired(ControllerRule::kSwapLookAhead, 1);
      }
    }
  }
  // Each UAV's straight-line velocity, once per step: the roundabout rule compares pairs of them,
  // and every cluster and planner run of the step reuses them.
  GreedyVelocities(problem_, guidance_, guidance_.greedy);
  if (swap_plan_.Following(steps_taken_))
    Fired(ControllerRule::kSwapPlan,
          swap_plan_.Follow(problem_, guidance_, slot_of_, uncertainty_, uavs_.size(), settings_.tau, steps_taken_));
}

// Waypoints and routes set each UAV's goal for the step (after the landing order, whose hold
// points they route to), then the obstacles near it add its keep-out rows: a UAV they push out
// of a margin may end the step farther from its goal, and one inside a keep-out region heads out.
void ControllerCore::ApplyAirspaceRules() {
  if (On(rules_, ControllerRule::kRoute)) Fired(ControllerRule::kRoute, routes_.Apply(problem_, slot_of_, uavs_, settings_.tau));
  if (!On(rules_, ControllerRule::kKeepOut) || routes_.map().empty()) return;
  const bool faces = settings_.planner.method == PlannerMethod::kMiqp;
  for (std::size_t i = 0; i < problem_.uavs.size(); ++i) {
    PlanningUav& uav = problem_.uavs[i];
    const int slot = slot_of_[i];
    const KeepOutUav keep_out{uav.position, uncertainty_[static_cast<std::size_t>(slot)].sigma,
                              uavs_[static_cast<std::size_t>(slot)].spec.radius, uav.v_max};
    const KeepOutOutcome outcome = keep_out_.Apply(routes_.map(), static_cast<int>(i), keep_out, settings_.tau, faces, problem_);
    Fired(ControllerRule::kKeepOut, outcome.rows > 0);
    if (outcome.pushed) guidance_.uavs[i].may_retreat = true;
    if (outcome.escaping && On(rules_, ControllerRule::kEscape)) {
      uav.target = uav.position + outcome.escape_direction * (uav.v_max * settings_.tau);
      escaping_[i] = 1;
      Fired(ControllerRule::kEscape, 1);
    }
  }
}

// The airspace rules in 3D: the route round the routed prisms sets the goal, then each prism
// near a UAV adds its horizontal or vertical keep-out rows (KeepOutRule::Apply3); a prism across
// its way that it can pass over or under sets the altitude its climb aims at.
void ControllerCore::ApplyAirspaceRules3() {
  if (On(rules_, ControllerRule::kRoute)) Fired(ControllerRule::kRoute, routes_.Apply(problem_, slot_of_, uavs_, settings_.tau));
  if (!On(rules_, ControllerRule::kKeepOut) || prisms_.empty()) return;
  const double tau = settings_.tau;
  for (std::size_t i = 0; i < problem_.uavs.size(); ++i) {
    PlanningUav& uav = problem_.uavs[i];
    const std::size_t slot = static_cast<std::size_t>(slot_of_[i]);
    KeepOut3Uav keep_out;
    keep_out.plane = {uav.position, uncertainty_[slot].sigma, uavs_[slot].spec.radius, uav.v_max};
    keep_out.z = uav.z;
    keep_out.sigma_vertical = uav.sigma_vertical;
    keep_out.goal = uav.target;
    double straight_z = 0.0;
    keep_out.straight_end = uav.position + GreedyVelocity3(uav, tau, straight_z) * tau;
    keep_out.straight_end_z = uav.z + straight_z * tau;
    const VerticalLimits limits = VerticalLimitsOf(problem_, i);
    keep_out.climb_low = limits.low;
    keep_out.climb_high = limits.high;
    keep_out.band = settings_.altitude;
    const KeepOutOutcome outcome = keep_out_.Apply3(prisms_, static_cast<int>(i), keep_out, tau, problem_);
    Fired(ControllerRule::kKeepOut, outcome.rows > 0);
    if (outcome.pushed) guidance_.uavs[i].may_retreat = true;
    guidance_.uavs[i].climb_to = outcome.climb_to;
    if (outcome.escaping && On(rules_, ControllerRule::kEscape)) {
      uav.target = uav.position + outcome.escape_direction * (uav.v_max * tau);
      escaping_[i] = 1;
      Fired(ControllerRule::kEscape, 1);
    }
  }
}

// The pairs that can conflict within the look-ahead, each with its requirement and normal.
// Candidates come from a uniform grid at the largest possible cull distance; the exact cull then
// keeps them in (a, b) order.
void ControllerCore::BuildPairs() {
  const PlannerSettings& planner = settings_.planner;
  pair_requirements_.clear();
  const int n = static_cast<int>(problem_.uavs.size());
  if (n < 2) return;
  double cull = *std::max_element(bounds_.begin(), bounds_.end());
  double fastest = 0.0;
  positions_.clear();
  for (const PlanningUav& uav : problem_.uavs) {
    fastest = std::max(fastest, uav.v_max);
    positions_.push_back(uav.position);
  }
  // qp's rows look guidance_.look_ahead ahead, so it needs the pairs that could meet within that
  // time, not only within the step.
  const double look_ahead = planner.method == PlannerMethod::kQp ? std::max(settings_.tau, guidance_.look_ahead) : settings_.tau;
  cull += 2.0 * fastest * look_ahead * (1.0 + 1e-9);
  grid_.Build(positions_, cull);
  grid_.PairsWithin(cull, candidates_);
  const double roundabout = planner.roundabout_deg * M_PI / 180.0;
  for (const IndexPair& candidate : candidates_) {
    const int a = candidate.first, b = candidate.second;
    const PlanningUav& ua = problem_.uavs[a];
    const PlanningUav& ub = problem_.uavs[b];
    // A flagged UAV does not fly its commands: the others keep clear of its track instead.
    if (uavs_[static_cast<std::size_t>(slot_of_[a])].flagged || uavs_[static_cast<std::size_t>(slot_of_[b])].flagged) continue;
    const Vec2 offset = ua.position - ub.position;
    const PairRequirement requirement = Requirement(slot_of_[a], slot_of_[b], offset.norm());
    // Farther apart than the requirement plus both UAVs' reach within look_ahead: no row to hold.
    if (offset.norm() > requirement.required + (ua.v_max + ub.v_max) * look_ahead) continue;
    const Vec2 desired = guidance_.greedy[a] - guidance_.greedy[b];
    PairConstraint pair{a, b, requirement.required, requirement.lambda, requirement.sigma,
                        RoundaboutNormal(offset, desired, roundabout)};
    Fired(ControllerRule::kRoundabout, RoundaboutTurns(offset, desired, roundabout));
    Fired(ControllerRule::kSingleFix, requirement.single_fix);
    Fired(ControllerRule::kYoungFilter, requirement.young_filter);
    const bool moves_as_one = On(rules_, ControllerRule::kSidesUnknown) &&
                              SidesUnknown(covariances_[a], covariances_[b], offset.norm(), requirements_.quantile());
    Fired(ControllerRule::kSidesUnknown, moves_as_one);
    problem_.pairs.push_back(pair);
    guidance_.moves_as_one.push_back(moves_as_one);
    pair_requirements_.push_back(requirement);
  }
}
// BuildPairs in 3D: the pairs whose 3D means can come within their ball within the look-ahead,
// each with its ball's radius (PairRequirements::Of3). The horizontal grid is a superset: the 3D
// distance is at least the horizontal one.
void ControllerCore::BuildPairs3() {
  pair_requirements_.clear();
  const int n = static_cast<int>(problem_.uavs.size());
  if (n < 2) return;
  double largest_sigma_vertical = 0.0, fastest = 0.0;
  positions_.clear();
  for (const PlanningUav& uav : problem_.uavs) {
    largest_sigma_vertical = std::max(largest_sigma_vertical, uav.sigma_vertical);
    fastest = std::max(fastest, uav.v_max);
    positions_.push_back(uav.position);
  }
  const bool cylinder = requirements_.cylinder();
  double cull = 0.0, cull_vertical = 0.0;
  for (int i = 0; i < n; ++i) {
    const UavUncertainty& u = uncertainty_[static_cast<std::size_t>(slot_of_[i])];
    if (cylinder) {
      const CylinderBounds bound = requirements_.BoundCylinder(u, problem_.uavs[i].sigma_vertical, largest_sigma_, largest_sigma_vertical);
      cull = std::max(cull, bound.horizontal);
      cull_vertical = std::max(cull_vertical, bound.vertical);
    } else {
      cull = std::max(cull, requirements_.Bound3(u, problem_.uavs[i].sigma_vertical, largest_radius_, largest_sigma_,
                                                 largest_sigma_vertical));
    }
  }
  const double look_ahead = std::max(settings_.tau, guidance_.look_ahead);
  cull += 2.0 * fastest * look_ahead * (1.0 + 1e-9);
  grid_.Build(positions_, cull);
  grid_.PairsWithin(cull, candidates_);
  for (const IndexPair& candidate : candidates_) {
    const int a = candidate.first, b = candidate.second;
    const PlanningUav& ua = problem_.uavs[a];
    const PlanningUav& ub = problem_.uavs[b];
    const Vec2 offset = ua.position - ub.position;
    const PairRequirement requirement =
        requirements_.Of3(uncertainty_[static_cast<std::size_t>(slot_of_[a])], uncertainty_[static_cast<std::size_t>(slot_of_[b])],
                          ua.sigma_vertical, ub.sigma_vertical);
    const double distance = std::hypot(offset.norm(), ua.z - ub.z);
    if (cylinder) {
      // Safe over the look-ahead when either coordinate cannot come within its bound.
      if (offset.norm() > requirement.required + (ua.v_max + ub.v_max) * look_ahead ||
          std::abs(ua.z - ub.z) > requirement.required_vertical + (ua.v_max_vertical + ub.v_max_vertical) * look_ahead)
        continue;
    } else {
      const double reach = std::hypot(ua.v_max, ua.v_max_vertical) + std::hypot(ub.v_max, ub.v_max_vertical);
      if (distance > requirement.required + reach * look_ahead) continue;
    }
    problem_.pairs.push_back({a, b, requirement.required, requirement.lambda, requirement.sigma, UnturnedNormal(offset), cylinder,
                              requirement.required_vertical});
    Fired(ControllerRule::kSingleFix, requirement.single_fix);
    Fired(ControllerRule::kYoungFilter, requirement.young_filter);
    const bool moves_as_one =
        On(rules_, ControllerRule::kSidesUnknown) &&
        SidesUnknown3(covariances_[a], report_.commands[static_cast<std::size_t>(a)].variance_z, covariances_[b],
                      report_.commands[static_cast<std::size_t>(b)].variance_z, distance, requirements_.quantile());
    Fired(ControllerRule::kSidesUnknown, moves_as_one);
    guidance_.moves_as_one.push_back(moves_as_one);
    pair_requirements_.push_back(requirement);
  }
}


// Guard: a planner must never hand NaN to a UAV; hovering is always admissible. Every method's
// answer passes here, so this is where |v| <= v_max is made exact (solvers meet it to their
// tolerance only).
void ControllerCore::GuardVelocities(const StepSolution& solution) {
  const int n = static_cast<int>(problem_.uavs.size());
  velocities_.assign(n, Vec2::Zero());
  for (int i = 0; i < n && i < static_cast<int>(solution.velocities.size()); ++i)
    if (solution.velocities[i].allFinite()) velocities_[i] = WithinSpeedLimit(solution.velocities[i], problem_.uavs[i].v_max);
}

void ControllerCore::Command() {
  const int n = static_cast<int>(problem_.uavs.size());

  report_.pairs.clear();
  for (std::size_t p = 0; p < problem_.pairs.size(); ++p) {
    const PairConstraint& pair = problem_.pairs[p];
    const bool spatial = three_d() && report_.solution.velocities_z.size() == velocities_.size();
    const Eigen::Vector3d end = spatial ? RelativeMean3At(problem_, pair, velocities_, report_.solution.velocities_z, 1.0)
                                        : Eigen::Vector3d::Zero();
    const double planned = !spatial ? RelativeMean(problem_, pair, velocities_).norm()
                           : pair.cylinder ? std::hypot(end.x(), end.y())
                                           : end.norm();
    report_.pairs.push_back({pair.a, pair.b, pair.lambda, pair.required, pair.sigma, planned, pair_requirements_[p].source,
                             pair.cylinder ? pair.required_vertical : 0.0, pair.cylinder ? std::abs(end.z()) : 0.0});
  }
  for (int i = 0; i < n; ++i) {
    UavCommand& command = report_.commands[i];
    ControlledUav& uav = uavs_[command.slot];
    command.velocity = velocities_[i];
    uav.last_velocity = velocities_[i];
    const PlanningUav& planned = problem_.uavs[i];
    const Vec2 step = velocities_[i] * settings_.tau;
    const Vec2 end = planned.position + step;
    command.escaping = escaping_[static_cast<std::size_t>(i)] != 0;
    if (three_d()) continue;  // waypoints and arrival by 3D distances: CommandVertical
    if (airspace_) {
      routes_.PassAt(command.slot, uav.spec, end);
      command.next_waypoint = routes_.next_waypoint(command.slot);
      command.unreachable = routes_.unreachable(command.slot);
      if (!routes_.WaypointsDone(command.slot, uav.spec)) continue;
    }
    // The UAV's own target, not a hold point it was sent to (LandingOrder).
    if ((end - uav.spec.target).norm() <= settings_.arrival_tolerance && !uav.holding) {
      command.arrived = true;
      if (uav.spec.on_arrival == OnArrival::kHover) uav.holding = true;
      else uav.active = false;
    }
  }
  if (!three_d()) Account();  // 3D: after CommandVertical, which sets the climb rates
}

// The risk ledger's entry for this step: every command as flown, the estimates' covariances
// (the process noise of the step added), and the tracks of UAVs that fly on their own.
void ControllerCore::Account() {
  const double tau = settings_.tau;
  ledger_uavs_.clear();
  ledger_tracks_.clear();
  for (std::size_t i = 0; i < report_.commands.size(); ++i) {
    const UavCommand& command = report_.commands[i];
    const ControlledUav& uav = uavs_[static_cast<std::size_t>(command.slot)];
    // velocities_ are the commands; a budget's re-plan accounts for them before they are given.
    const Vec2 velocity = i < velocities_.size() ? velocities_[i] : Vec2::Zero();
    ledger_uavs_.push_back({command.estimate, velocity, uav.filter.PositionCovarianceWithProcessNoise(),
                            uav.spec.radius, uav.flagged});
    if (three_d()) {
      LedgerUav& spatial = ledger_uavs_.back();
      spatial.z = command.estimate_z;
      spatial.velocity_z = command.velocity_z;
      spatial.variance_z = uav.vertical.PredictedPositionVariance();
    }
    if (uav.flagged)
      ledger_tracks_.push_back({uav.track.Position(), uav.track.Velocity(), uav.track.covariance().topLeftCorner<2, 2>(),
                                uav.track.PredictedPositionCovariance(tau), uav.spec.radius, static_cast<int>(i)});
  }
  for (const IntruderTrack& track : report_.intruders) {
    const ControlledUav& uav = uavs_[static_cast<std::size_t>(track.slot)];
    ledger_tracks_.push_back({track.estimate, track.velocity, track.covariance,
                              uav.filter.PredictedPositionCovariance(tau), uav.spec.radius, -1});
  }
  ledger_.Step(ledger_uavs_, ledger_tracks_, KeepOutMap(), tau, step_epsilon_, step_obstacle_epsilon_,
               report_.risk, ledger_shares_, three_d());
  for (std::size_t i = 0; i < report_.commands.size(); ++i) report_.commands[i].risk = ledger_shares_[i];
}

// The 3D part of Command: each UAV's climb rate within v_max_vertical, and arrival by the 3D
// distance of its planned end to its target.
void ControllerCore::CommandVertical(const StepSolution& solution) {
  for (std::size_t i = 0; i < report_.commands.size(); ++i) {
    UavCommand& command = report_.commands[i];
    ControlledUav& uav = uavs_[static_cast<std::size_t>(command.slot)];
    const double limit = uav.spec.v_max_vertical;
    const double vz = i < solution.velocities_z.size() && std::isfinite(solution.velocities_z[i])
                          ? std::clamp(solution.velocities_z[i], -limit, limit)
                          : 0.0;
    command.velocity_z = vz;
    uav.last_velocity_z = vz;
    const PlanningUav& planned = problem_.uavs[i];
    const Vec2 end = planned.position + command.velocity * settings_.tau;
    const double end_z = planned.z + vz * settings_.tau;
    if (airspace_) {
      // A waypoint is passed within its tolerance in 3D: RouteRule's test then sees its own position.
      const std::size_t next = static_cast<std::size_t>(routes_.next_waypoint(command.slot));
      if (next < uav.spec.waypoints.size()) {
        const Waypoint& w = uav.spec.waypoints[next];
        if (std::hypot((end - w.position).norm(), end_z - w.z) <= w.tolerance) routes_.PassAt(command.slot, uav.spec, w.position);
      }
      command.next_waypoint = routes_.next_waypoint(command.slot);
      command.unreachable = routes_.unreachable(command.slot);
      if (!routes_.WaypointsDone(command.slot, uav.spec)) continue;
    }
    const double miss = std::hypot((end - uav.spec.target).norm(), end_z - uav.spec.target_z);
    if (miss <= settings_.arrival_tolerance && !uav.holding) {
      command.arrived = true;
      if (uav.spec.on_arrival == OnArrival::kHover) uav.holding = true;
      else uav.active = false;
    }
  }
}

void ControllerCore::SetStepEpsilon(double epsilon) {
  step_epsilon_ = epsilon;
  step_obstacle_epsilon_ = epsilon;
  requirements_.SetEpsilon(epsilon);
  keep_out_.SetEpsilon(epsilon);
}

// The budget's forecast of the steps left: the slowest active UAV's straight flight, through its
// waypoints still to pass, at v_max, times the slack; at least one.
double ControllerCore::StepsLeft() const {
  double longest = 0.0;
  for (const UavCommand& command : report_.commands) {
    const ControlledUav& uav = uavs_[static_cast<std::size_t>(command.slot)];
    const UavSpec& spec = uav.spec;
    double length = 0.0;
    Vec2 from = command.estimate;
    const std::size_t next = airspace_ ? static_cast<std::size_t>(routes_.next_waypoint(command.slot)) : spec.waypoints.size();
    for (std::size_t w = next; w < spec.waypoints.size(); ++w) {
      length += (spec.waypoints[w].position - from).norm();
      from = spec.waypoints[w].position;
    }
    length += (spec.target - from).norm();
    longest = std::max(longest, length / spec.v_max);
  }
  return std::max(1.0, std::ceil(kBudgetForecastSlack * longest / settings_.tau));
}

// A re-plan at a smaller step epsilon: the rules' guidance stays, the rows that epsilon sizes
// (keep-out, pairs, tracks) are built again.
void ControllerCore::PlanAgain() {
  problem_.pairs.clear();
  problem_.obstacle_rows.clear();
  problem_.obstacle_faces.clear();
  guidance_.moves_as_one.clear();
  report_.rules_fired = fired_before_pairs_;
  if (airspace_ && On(rules_, ControllerRule::kKeepOut) && !routes_.map().empty()) {
    const bool faces = settings_.planner.method == PlannerMethod::kMiqp;
    for (std::size_t i = 0; i < problem_.uavs.size(); ++i) {
      const int slot = slot_of_[i];
      const PlanningUav& uav = problem_.uavs[i];
      const KeepOutUav keep_out{uav.position, uncertainty_[static_cast<std::size_t>(slot)].sigma,
                                uavs_[static_cast<std::size_t>(slot)].spec.radius, uav.v_max};
      if (keep_out_.Apply(routes_.map(), static_cast<int>(i), keep_out, settings_.tau, faces, problem_).pushed)
        guidance_.uavs[i].may_retreat = true;
    }
  }
  bounds_.clear();
  for (const int slot : slot_of_) bounds_.push_back(requirements_.Bound(uncertainty_[slot], largest_radius_, largest_sigma_));
  BuildPairs();
  const bool flagged = std::any_of(report_.commands.begin(), report_.commands.end(), [](const UavCommand& c) { return c.flagged; });
  if ((!report_.intruders.empty() || flagged) && On(rules_, ControllerRule::kIntruder)) ApplyIntruderRule();
}

// The step's ledger against its share: over it, the step is planned again at a smaller epsilon,
// up to kBudgetReplans times, unless the clock cut it (its answer is then the one it has).
void ControllerCore::KeepBudget(Clock::time_point solve_began) {
  StepBudget& budget = report_.budget;
  GuardVelocities(report_.solution);
  Account();
  floor_over_share_ = report_.risk.Total() > budget.share && HoverFloor() > budget.share;
  while (report_.risk.Total() > budget.share && budget.replans < kBudgetReplans && !floor_over_share_ &&
         report_.deadline_fallback == DeadlineFallback::kNone && settings_.planner.method != PlannerMethod::kNone) {
    const double epsilon = RiskBudget::Replan(budget.epsilon, budget.share, report_.risk.Total());
    if (!(epsilon < budget.epsilon)) break;
    budget.epsilon = epsilon;
    ++budget.replans;
    SetStepEpsilon(epsilon);
    PlanAgain();
    double left = settings_.StepTimeLimit() - std::chrono::duration<double>(Clock::now() - solve_began).count();
    if (step_deadline_) left = std::min(left, std::chrono::duration<double>(*step_deadline_ - Clock::now()).count());
    if (recorded_ && recorded_->solution && recorded_->solution_replan == budget.replans) report_.solution = *recorded_->solution;
    else report_.solution = planner_->SolveGuided(problem_, guidance_, SolveBudget{SolveSeconds(std::max(left, 0.0), budget.replans)});
    const StepSolution& solution = report_.solution;
    report_.deadline_hovering = solution.clock_hovering;
    if (solution.clock_hovering > 0) report_.deadline_fallback = DeadlineFallback::kHover;
    else if (solution.clock_previous > 0) report_.deadline_fallback = DeadlineFallback::kPreviousVelocities;
    else if (solution.wall_clock_hit) report_.deadline_fallback = DeadlineFallback::kBestSoFar;
    GuardVelocities(report_.solution);
    Account();
  }
  if (!recorded_) report_.solve_ms = swap_plan_search_ms_ + Milliseconds(Clock::now() - solve_began);
}

// The wall clock a solve gets: none in a replay, whose record holds any plan the clock cut.
double ControllerCore::SolveSeconds(double left, int replan) const {
  if (recorded_) return kNoClockSeconds;
  return replan == clock_out_at_solve ? -1.0 : left;
}

// What no plan can spend less than on the pairs and obstacles: each chord contains its start,
// so hovering (the chord shrunk to its start) gives every such event its least bound.
double ControllerCore::HoverFloor() {
  const std::vector<Vec2> planned = velocities_;
  velocities_.assign(planned.size(), Vec2::Zero());
  Account();
  const double floor = report_.risk.pairs + report_.risk.obstacles + report_.risk.beyond_range;
  velocities_ = planned;
  Account();
  return floor;
}

// Why a step's ledger exceeded its share, the cause that no smaller epsilon removes first.
BudgetShortfall ControllerCore::Shortfall() const {
  if (report_.budget.share <= kMinEpsilon) return BudgetShortfall::kExhausted;
  if (report_.risk.certain > 0 || floor_over_share_) return BudgetShortfall::kStartSeparation;
  if (report_.deadline_fallback != DeadlineFallback::kNone) return BudgetShortfall::kDeadline;
  const SolveStatus status = report_.solution.status;
  if (status == SolveStatus::kFallback || status == SolveStatus::kFailed) return BudgetShortfall::kFallback;
  if (report_.rules_fired[static_cast<std::size_t>(ControllerRule::kYoungFilter)] > 0 ||
      report_.rules_fired[static_cast<std::size_t>(ControllerRule::kSingleFix)] > 0)
    return BudgetShortfall::kYoungFilter;
  const StepRisk& r = report_.risk;
  if (r.obstacles >= r.pairs && r.obstacles >= r.intruders) return BudgetShortfall::kObstacles;
  if (r.intruders >= r.pairs) return BudgetShortfall::kIntruders;
  return BudgetShortfall::kPairs;
}

}  // namespace internal
}  // namespace ecaso
