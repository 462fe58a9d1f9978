#include "ecaso/mission.h"

#include "closest_approach.h"
#include "ecaso/chance.h"
#include "ecaso/direction_lean.h"
#include "ecaso/kalman.h"
#include "ecaso/planner.h"
#include "planners_internal.h"
#include "roundabout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

namespace ecaso {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kStallDistance = 0.01;  // m: below this a step does not count as movement
constexpr double kBindingFraction = 0.01;
constexpr double kViolationTolerance = 1e-6;

double Milliseconds(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + middle, values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + middle));
}

// The state of one flight, kept between steps so the loop body allocates only for outputs.
class MissionRun {
 public:
  MissionRun(const Scenario& scenario, const MissionControl& control)
      : s_(scenario), control_(control), rng_(scenario.seed), cache_(scenario.planner.chance_formula),
        planner_(MakeStepPlanner(scenario.planner)) {
    const std::size_t count = s_.uavs.size();
    truth_.reserve(count);
    for (const UavSpec& u : s_.uavs) {
      truth_.push_back(u.start);
      filters_.emplace_back(s_.tau, u.sigma, s_.filter.process_noise);
    }
    active_.assign(count, true);
    last_velocity_.assign(count, Vec2::Zero());
    sigma_.assign(count, 0.0);
    result_.name = s_.name;
    result_.uavs.resize(count);
    result_.trajectories.resize(count);
    for (std::size_t k = 0; k < count; ++k) {
      const UavSpec& u = s_.uavs[k];
      result_.uavs[k].id = u.id;
      result_.uavs[k].straight_distance = (u.target - u.start).norm();
      Trajectory& path = result_.trajectories[k];
      path.id = u.id;
      path.t.push_back(0.0);
      path.true_pos.push_back(u.start);
    }
    result_.metrics.min_separation = std::numeric_limits<double>::infinity();
    result_.metrics.min_clearance = std::numeric_limits<double>::infinity();
    result_.metrics.solver.method = s_.planner.method;
  }

  MissionResult Fly() {
    const Clock::time_point began = Clock::now();
    int stalled_steps = 0;
    result_.status = MissionStatus::kMaxSteps;
    for (int step = 0; step < s_.max_steps; ++step) {
      if (std::none_of(active_.begin(), active_.end(), [](bool a) { return a; })) {
        result_.status = MissionStatus::kCompleted;
        break;
      }
      if (OutOfTime(began)) {
        result_.status = MissionStatus::kTimeout;
        break;
      }
      const double moved = Step(step);
      result_.steps = step + 1;
      stalled_steps = moved > kStallDistance ? 0 : stalled_steps + 1;
      if (stalled_steps >= s_.stall_steps) {
        result_.status = MissionStatus::kDeadlock;
        break;
      }
    }
    if (result_.status == MissionStatus::kMaxSteps && std::none_of(active_.begin(), active_.end(), [](bool a) { return a; }))
      result_.status = MissionStatus::kCompleted;
    Finish();
    return std::move(result_);
  }

 private:
  bool OutOfTime(Clock::time_point began) const {
    if (control_.should_stop && control_.should_stop()) return true;
    if (control_.wall_time_limit <= 0.0) return false;
    return std::chrono::duration<double>(Clock::now() - began).count() >= control_.wall_time_limit;
  }

  // One step at t = step * tau: fix, filter, plan, fly. Returns the largest distance flown, m.
  double Step(int step) {
    const double t = step * s_.tau;
    MeasureAndFilter(step);
    BuildProblem();
    const Clock::time_point solve_began = Clock::now();
    const StepSolution solution = planner_->Solve(problem_, SolveBudget{s_.StepTimeLimit()});
    RecordSolve(solution, Milliseconds(Clock::now() - solve_began));
    return Fly(t, solution);
  }

  void MeasureAndFilter(int step) {
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      if (!active_[k]) continue;
      const UavSpec& u = s_.uavs[k];
      const double noise_x = normal_(rng_), noise_y = normal_(rng_);
      const Vec2 fix = truth_[k] + u.sigma * Vec2(noise_x, noise_y);
      KalmanFilter& filter = filters_[k];
      if (step == 0) {
        filter.Initialize(fix);
      } else {
        filter.Predict(last_velocity_[k]);
        filter.Update(fix);
      }
      gps_error2_ += (fix - truth_[k]).squaredNorm();
      filter_error2_ += (filter.Position() - truth_[k]).squaredNorm();
      ++estimates_;
      result_.trajectories[k].gps.push_back(fix);
      result_.trajectories[k].estimate.push_back(filter.Position());
      sigma_[k] = s_.planner.uncertainty == UncertaintySource::kFilter ? std::sqrt(filter.PredictedPositionVariance())
                                                                         : u.sigma;
    }
  }

  void BuildProblem() {
    problem_.tau = s_.tau;
    // A half-plane is convex: a step that starts inside it stays inside, so linearized needs no
    // midpoint rows; the exact and disjunctive forms do (see StepProblem).
    problem_.midpoint_checks = s_.planner.method != PlannerMethod::kLinearized;
    problem_.uavs.clear();
    problem_.pairs.clear();
    index_of_.clear();
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      if (!active_[k]) continue;
      index_of_.push_back(static_cast<int>(k));
      problem_.uavs.push_back({filters_[k].Position(), s_.uavs[k].target, s_.uavs[k].v_max});
    }
    const double roundabout = s_.planner.roundabout_deg * M_PI / 180.0;
    // Each UAV's straight-line velocity, once per step: the roundabout rule compares pairs of them.
    internal::GreedyVelocities(problem_, greedy_);
    // Under gps the GPS sigma exceeds the filter's error by far more than the lean (the
    // calibration sweep measures that margin), so the paper's requirement is kept as it is.
    const DirectionCorrection correction = s_.planner.uncertainty == UncertaintySource::kFilter
                                               ? s_.planner.direction_correction
                                               : DirectionCorrection::kNone;
    const int n = static_cast<int>(problem_.uavs.size());
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const UavSpec& ua = s_.uavs[index_of_[a]];
        const UavSpec& ub = s_.uavs[index_of_[b]];
        const double d_th = ua.radius + ub.radius;
        const double sigma_rel = std::hypot(sigma_[index_of_[a]], sigma_[index_of_[b]]);
        const SafetyDistance& safety = cache_.Get(s_.epsilon, sigma_rel, d_th);
        lambda_min_ = std::min(lambda_min_, safety.lambda);
        lambda_max_ = std::max(lambda_max_, safety.lambda);
        if (s_.planner.method == PlannerMethod::kNone) continue;
        const Vec2 offset = problem_.uavs[a].position - problem_.uavs[b].position;
        double required = std::max(safety.lambda, d_th);
        if (s_.planner.method == PlannerMethod::kFixedMargin) {
          required = d_th + s_.planner.margin;
        } else if (correction == DirectionCorrection::kLean) {
          required = LeanCorrectedDistance(required, s_.epsilon, sigma_rel, d_th, offset.norm());
        } else if (correction == DirectionCorrection::kDirectionFree) {
          required = std::max(required, DirectionFreeDistance(s_.epsilon, sigma_rel, d_th));
        }
        // Farther apart than the requirement plus both UAVs' reach this step: provably safe.
        if (offset.norm() > required + (ua.v_max + ub.v_max) * s_.tau) continue;
        const Vec2 desired = greedy_[a] - greedy_[b];
        problem_.pairs.push_back(
            {a, b, required, safety.lambda, sigma_rel, internal::RoundaboutNormal(offset, desired, roundabout)});
      }
    }
  }

  void RecordSolve(const StepSolution& solution, double ms) {
    SolverStats& stats = result_.metrics.solver;
    ++stats.solves;
    if (solution.status == SolveStatus::kFallback || solution.status == SolveStatus::kFailed) ++stats.failures;
    if (solution.budget_hit) ++stats.budget_hits;
    if (solution.wall_clock_hit) ++stats.wall_clock_hits;
    stats.max_gap = std::max(stats.max_gap, solution.gap);
    stats.nodes += solution.nodes;
    stats.iterations += solution.iterations;
    stats.total_ms += ms;
    stats.max_ms = std::max(stats.max_ms, ms);
    solve_ms_.push_back(ms);
  }

  double Fly(double t, const StepSolution& solution) {
    const int n = static_cast<int>(problem_.uavs.size());
    // Guard: a planner must never hand NaN to the simulator; hovering is always admissible.
    velocities_.assign(n, Vec2::Zero());
    for (int i = 0; i < n && i < static_cast<int>(solution.velocities.size()); ++i)
      if (solution.velocities[i].allFinite()) velocities_[i] = solution.velocities[i];

    RecordPairs(t);
    CountCollisions(t);

    double moved = 0.0;
    for (int i = 0; i < n; ++i) {
      const int k = index_of_[i];
      const Vec2 step = velocities_[i] * s_.tau;
      truth_[k] += step;
      last_velocity_[k] = velocities_[i];
      moved = std::max(moved, step.norm());
      UavOutcome& outcome = result_.uavs[k];
      outcome.path_length += step.norm();
      Trajectory& path = result_.trajectories[k];
      path.velocity.push_back(velocities_[i]);
      path.t.push_back(t + s_.tau);
      path.true_pos.push_back(truth_[k]);
      const PlanningUav& planned = problem_.uavs[i];
      if ((planned.position + step - planned.target).norm() <= s_.arrival_tolerance) {
        active_[k] = false;
        outcome.arrived = true;
        outcome.arrival_time = t + s_.tau;
      }
    }
    return moved;
  }

  void RecordPairs(double t) {
    Metrics& metrics = result_.metrics;
    const bool paper_l1 = s_.planner.method == PlannerMethod::kMiqp && s_.planner.separation == SeparationForm::kPaperL1;
    for (const PairConstraint& pair : problem_.pairs) {
      const double planned = internal::RelativeMean(problem_, pair, velocities_).norm();
      if (planned < pair.required * (1.0 - kViolationTolerance)) ++metrics.chance_violations;
      if (paper_l1) {
        const double shortfall = 1.0 - planned / pair.required;
        metrics.l1_worst_shortfall = std::max(metrics.l1_worst_shortfall.value_or(0.0), shortfall);
      }
      if (!s_.output.diagnostics) continue;
      const int ka = index_of_[pair.a], kb = index_of_[pair.b];
      const Vec2 next_a = truth_[ka] + velocities_[pair.a] * s_.tau;
      const Vec2 next_b = truth_[kb] + velocities_[pair.b] * s_.tau;
      PairDiagnostic d;
      d.t = t;
      d.a = s_.uavs[ka].id;
      d.b = s_.uavs[kb].id;
      d.lambda = pair.lambda;
      d.required = pair.required;
      d.sigma = pair.sigma;
      d.d_th = s_.uavs[ka].radius + s_.uavs[kb].radius;
      d.planned_distance = planned;
      d.true_distance = (next_a - next_b).norm();
      d.planned_probability = CollisionProbability(planned, pair.sigma, d.d_th);
      // Binding: planned within 1% above the requirement. A pair planned short of it (a fallback
      // step) is a violation, not a binding constraint.
      d.binding = planned >= pair.required * (1.0 - kViolationTolerance) &&
                  planned <= pair.required * (1.0 + kBindingFraction);
      result_.diagnostics.push_back(std::move(d));
    }
  }

  // Every pair flying this step, culled or not, on TRUE positions in continuous time.
  void CountCollisions(double t) {
    Metrics& metrics = result_.metrics;
    const int n = static_cast<int>(problem_.uavs.size());
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const int ka = index_of_[a], kb = index_of_[b];
        const internal::Approach approach =
            internal::ClosestApproachOverStep(truth_[ka], velocities_[a], truth_[kb], velocities_[b], s_.tau);
        const double d_th = s_.uavs[ka].radius + s_.uavs[kb].radius;
        const Vec2 at_a = truth_[ka] + velocities_[a] * approach.time;
        const Vec2 at_b = truth_[kb] + velocities_[b] * approach.time;
        if (approach.distance < metrics.min_separation) {
          metrics.min_separation = approach.distance;
          result_.closest_approach = ClosestApproach{t + approach.time, s_.uavs[ka].id, s_.uavs[kb].id, at_a, at_b,
                                                     approach.distance};
        }
        metrics.min_clearance = std::min(metrics.min_clearance, approach.distance - d_th);
        if (approach.distance < d_th) {
          ++metrics.collisions;
          if (result_.collision_events.size() < static_cast<std::size_t>(kMaxCollisionEvents))
            result_.collision_events.push_back(
                {t + approach.time, s_.uavs[ka].id, s_.uavs[kb].id, 0.5 * (at_a + at_b), approach.distance});
        }
      }
    }
  }

  void Finish() {
    Metrics& metrics = result_.metrics;
    result_.mission_time = result_.steps * s_.tau;
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      UavOutcome& outcome = result_.uavs[k];
      outcome.extra_distance = outcome.path_length - outcome.straight_distance;
      outcome.final_error = (truth_[k] - s_.uavs[k].target).norm();
      metrics.extra_distance += outcome.extra_distance;
      metrics.straight_distance += outcome.straight_distance;
    }
    if (lambda_max_ >= lambda_min_ && lambda_max_ - lambda_min_ <= 1e-12 * std::max(1.0, lambda_max_))
      metrics.safety_distance = lambda_max_;
    if (estimates_ > 0) {
      metrics.estimation_rmse.gps = std::sqrt(gps_error2_ / estimates_);
      metrics.estimation_rmse.filter = std::sqrt(filter_error2_ / estimates_);
    }
    metrics.solver.p50_ms = Median(solve_ms_);
  }

  const Scenario& s_;
  const MissionControl& control_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  SafetyDistanceCache cache_;
  std::unique_ptr<StepPlanner> planner_;
  std::vector<Vec2> truth_;
  std::vector<KalmanFilter> filters_;
  std::vector<bool> active_;
  std::vector<Vec2> last_velocity_;
  std::vector<double> sigma_;
  std::vector<int> index_of_;  // problem index -> scenario index
  std::vector<Vec2> velocities_;
  std::vector<Vec2> greedy_;
  StepProblem problem_;
  std::vector<double> solve_ms_;
  double lambda_min_ = std::numeric_limits<double>::infinity();
  double lambda_max_ = -std::numeric_limits<double>::infinity();
  double gps_error2_ = 0.0, filter_error2_ = 0.0;
  long long estimates_ = 0;
  MissionResult result_;
};

}  // namespace

MissionResult RunMission(const Scenario& scenario, const MissionControl& control) {
  return MissionRun(scenario, control).Fly();
}

}  // namespace ecaso
