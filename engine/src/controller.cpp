#include "ecaso/controller.h"

#include "ecaso/direction_lean.h"
#include "planners_internal.h"
#include "roundabout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace ecaso {
namespace {

using Clock = std::chrono::steady_clock;

double Milliseconds(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

}  // namespace

ControllerSettings ControllerSettingsOf(const Scenario& scenario) {
  ControllerSettings settings;
  settings.epsilon = scenario.epsilon;
  settings.tau = scenario.tau;
  settings.arrival_tolerance = scenario.arrival_tolerance;
  settings.planner = scenario.planner;
  settings.filter = scenario.filter;
  return settings;
}

Controller::Controller(const ControllerSettings& settings, const std::vector<UavSpec>& uavs)
    : settings_(settings), cache_(settings.planner.chance_formula), planner_(MakeStepPlanner(settings.planner)) {
  uavs_.reserve(uavs.size());
  for (const UavSpec& spec : uavs) Join(spec);
}

void Controller::Join(const UavSpec& spec) {
  uavs_.push_back({spec, KalmanFilter(settings_.tau, spec.sigma, settings_.filter.process_noise), false, true,
                   Vec2::Zero()});
  sigma_.push_back(0.0);
}

void Controller::Leave(int slot) {
  uavs_.erase(uavs_.begin() + slot);
  sigma_.erase(sigma_.begin() + slot);
}

void Controller::Retarget(int slot, const Vec2& target) {
  ControlledUav& uav = uavs_[slot];
  uav.spec.target = target;
  if (!uav.active) {
    // The filter was not tracking the UAV while it was parked: start it again from a fix.
    uav.active = true;
    uav.initialized = false;
    uav.last_velocity = Vec2::Zero();
  }
}

int Controller::FindSlot(const std::string& id) const {
  for (std::size_t k = 0; k < uavs_.size(); ++k)
    if (uavs_[k].spec.id == id) return static_cast<int>(k);
  return -1;
}

bool Controller::AllArrived() const {
  return std::none_of(uavs_.begin(), uavs_.end(), [](const ControlledUav& u) { return u.active; });
}

const StepReport& Controller::Step(const std::vector<std::optional<Vec2>>& fixes) {
  report_.step = steps_taken_;
  Filter(fixes);
  BuildProblem();
  if (problem_.uavs.empty()) {
    report_.solution = StepSolution{};
    report_.solve_ms = 0.0;
  } else {
    const Clock::time_point solve_began = Clock::now();
    report_.solution = planner_->Solve(problem_, SolveBudget{settings_.StepTimeLimit()});
    report_.solve_ms = Milliseconds(Clock::now() - solve_began);
  }
  Command(report_.solution);
  ++steps_taken_;
  return report_;
}

void Controller::Filter(const std::vector<std::optional<Vec2>>& fixes) {
  for (std::size_t k = 0; k < uavs_.size(); ++k) {
    ControlledUav& uav = uavs_[k];
    if (!uav.active) continue;
    const std::optional<Vec2>& fix = k < fixes.size() ? fixes[k] : std::nullopt;
    if (!uav.initialized) {
      // Callers check NeedsFix first; without a fix there is nothing to start from.
      if (!fix) continue;
      uav.filter.Initialize(*fix);
      uav.initialized = true;
    } else {
      uav.filter.Predict(uav.last_velocity);
      if (fix) uav.filter.Update(*fix);
    }
    sigma_[k] = settings_.planner.uncertainty == UncertaintySource::kFilter
                    ? std::sqrt(uav.filter.PredictedPositionVariance())
                    : uav.spec.sigma;
  }
  report_.commands.clear();
  for (std::size_t k = 0; k < uavs_.size(); ++k) {
    const ControlledUav& uav = uavs_[k];
    if (!uav.active || !uav.initialized) continue;
    UavCommand command;
    command.slot = static_cast<int>(k);
    command.estimate = uav.filter.Position();
    command.covariance = uav.filter.covariance().topLeftCorner<2, 2>();
    command.had_fix = k < fixes.size() && fixes[k].has_value();
    report_.commands.push_back(command);
  }
}

void Controller::BuildProblem() {
  const PlannerSettings& planner = settings_.planner;
  problem_.tau = settings_.tau;
  // A half-plane is convex: a step that starts inside it stays inside, so linearized needs no
  // midpoint rows; the exact and disjunctive forms do (see StepProblem).
  problem_.midpoint_checks = planner.method != PlannerMethod::kLinearized;
  problem_.uavs.clear();
  problem_.pairs.clear();
  slot_of_.clear();
  for (const UavCommand& command : report_.commands) {
    slot_of_.push_back(command.slot);
    const UavSpec& spec = uavs_[command.slot].spec;
    problem_.uavs.push_back({command.estimate, spec.target, spec.v_max});
  }
  report_.lambda_min = std::numeric_limits<double>::infinity();
  report_.lambda_max = -std::numeric_limits<double>::infinity();
  const double roundabout = planner.roundabout_deg * M_PI / 180.0;
  // Each UAV's straight-line velocity, once per step: the roundabout rule compares pairs of them.
  internal::GreedyVelocities(problem_, greedy_);
  // Under gps the GPS sigma exceeds the filter's error by far more than the lean (the
  // calibration sweep measures that margin), so the paper's requirement is kept as it is.
  const DirectionCorrection correction =
      planner.uncertainty == UncertaintySource::kFilter ? planner.direction_correction : DirectionCorrection::kNone;
  const double epsilon = settings_.epsilon;
  const int n = static_cast<int>(problem_.uavs.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const UavSpec& ua = uavs_[slot_of_[a]].spec;
      const UavSpec& ub = uavs_[slot_of_[b]].spec;
      const double d_th = ua.radius + ub.radius;
      const double sigma_rel = std::hypot(sigma_[slot_of_[a]], sigma_[slot_of_[b]]);
      const SafetyDistance& safety = cache_.Get(epsilon, sigma_rel, d_th);
      report_.lambda_min = std::min(report_.lambda_min, safety.lambda);
      report_.lambda_max = std::max(report_.lambda_max, safety.lambda);
      if (planner.method == PlannerMethod::kNone) continue;
      const Vec2 offset = problem_.uavs[a].position - problem_.uavs[b].position;
      double required = std::max(safety.lambda, d_th);
      if (planner.method == PlannerMethod::kFixedMargin) {
        required = d_th + planner.margin;
      } else if (correction == DirectionCorrection::kLean) {
        required = LeanCorrectedDistance(required, epsilon, sigma_rel, d_th, offset.norm());
      } else if (correction == DirectionCorrection::kDirectionFree) {
        required = std::max(required, DirectionFreeDistance(epsilon, sigma_rel, d_th));
      }
      // Farther apart than the requirement plus both UAVs' reach this step: provably safe.
      if (offset.norm() > required + (ua.v_max + ub.v_max) * settings_.tau) continue;
      const Vec2 desired = greedy_[a] - greedy_[b];
      problem_.pairs.push_back(
          {a, b, required, safety.lambda, sigma_rel, internal::RoundaboutNormal(offset, desired, roundabout)});
    }
  }
}

void Controller::Command(const StepSolution& solution) {
  const int n = static_cast<int>(problem_.uavs.size());
  // Guard: a planner must never hand NaN to a UAV; hovering is always admissible.
  velocities_.assign(n, Vec2::Zero());
  for (int i = 0; i < n && i < static_cast<int>(solution.velocities.size()); ++i)
    if (solution.velocities[i].allFinite()) velocities_[i] = solution.velocities[i];

  report_.pairs.clear();
  for (const PairConstraint& pair : problem_.pairs) {
    const double planned = internal::RelativeMean(problem_, pair, velocities_).norm();
    report_.pairs.push_back({pair.a, pair.b, pair.lambda, pair.required, pair.sigma, planned});
  }
  for (int i = 0; i < n; ++i) {
    UavCommand& command = report_.commands[i];
    ControlledUav& uav = uavs_[command.slot];
    command.velocity = velocities_[i];
    uav.last_velocity = velocities_[i];
    const PlanningUav& planned = problem_.uavs[i];
    const Vec2 step = velocities_[i] * settings_.tau;
    if ((planned.position + step - planned.target).norm() <= settings_.arrival_tolerance) {
      uav.active = false;
      command.arrived = true;
    }
  }
}

}  // namespace ecaso
