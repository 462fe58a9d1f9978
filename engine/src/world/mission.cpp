#include "ecaso/mission.h"

#include "airspace/obstacle_map.h"
#include "airspace/route_map.h"
#include "step/closest_approach.h"
#include "ecaso/chance.h"
#include "ecaso/controller.h"
#include "ecaso/paper_variants.h"
#include "step/spatial_grid.h"
#include "ecaso/stall_detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <random>

namespace ecaso {
namespace {

using Clock = std::chrono::steady_clock;

// A step makes progress when a UAV arrives, or gets closer to its target (by its estimate) than
// its last mark by more than ProgressThreshold.
constexpr double kBindingFraction = 0.01;
constexpr double kViolationTolerance = 1e-6;
// min_obstacle_clearance looks this far from each body, m: nearer clearances are the ones that
// matter, and a wider look would visit most obstacles every step.
constexpr double kClearanceHorizon = 10.0;

// The vertical GPS stream's seed: a second stream, so that the horizontal one draws what it
// draws in 2D (a 3D scenario's x, y noise is its 2D twin's).
std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

using Vec3 = Eigen::Vector3d;

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + middle, values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + middle));
}

// The world of a simulated flight: truth, GPS noise, true motion and metrics. It draws each
// active UAV's fix and hands the fixes to the same Controller a live session drives.
class MissionRun {
 public:
  MissionRun(const Scenario& scenario, const MissionControl& control)
      : s_(scenario),
        control_(control),
        record_paths_(scenario.output.trajectories || control.keep_trajectories),
        rng_(scenario.seed),
        three_d_(scenario.dimensions == 3),
        rng_vertical_(SplitMix64(scenario.seed)),
        controller_(ControllerSettingsOf(scenario), scenario.uavs) {
    const std::size_t count = s_.uavs.size();
    truth_.reserve(count);
    for (const UavSpec& u : s_.uavs) truth_.push_back(u.start);
    fixes_.assign(count, std::nullopt);
    if (three_d_) {
      fixes_z_.assign(count, std::nullopt);
      for (const UavSpec& u : s_.uavs) truth_z_.push_back(u.start_z);
    }
    intruder_velocity_.assign(count, Vec2::Zero());
    intruder_leg_.assign(count, 0);
    lost_leg_.assign(count, 0);
    for (std::size_t k = 0; k < count; ++k)
      if (!s_.uavs[k].cooperative) intruders_.push_back(static_cast<int>(k));
      else if (s_.uavs[k].lost_link) lost_links_.push_back(static_cast<int>(k));
    result_.name = s_.name;
    if (s_.risk.mission) {
      result_.metrics.risk.budget.emplace();
      result_.metrics.risk.budget->mission = *s_.risk.mission;
      result_.metrics.risk.budget->remaining = *s_.risk.mission;
      result_.metrics.risk.budget->least_step_epsilon = std::numeric_limits<double>::infinity();
    }
    result_.uavs.resize(count);
    if (record_paths_) result_.trajectories.resize(count);
    for (std::size_t k = 0; k < count; ++k) {
      const UavSpec& u = s_.uavs[k];
      result_.uavs[k].id = u.id;
      result_.uavs[k].straight_distance =
          three_d_ ? std::hypot((u.target - u.start).norm(), u.target_z - u.start_z) : (PathOf(u).back() - u.start).norm();
      result_.uavs[k].cooperative = u.cooperative;
      if (!record_paths_) continue;
      Trajectory& path = result_.trajectories[k];
      path.id = u.id;
      path.t.push_back(0.0);
      path.true_pos.push_back(u.start);
      if (three_d_) path.true_z.push_back(u.start_z);
    }
    result_.metrics.min_separation = std::numeric_limits<double>::infinity();
    result_.metrics.min_clearance = std::numeric_limits<double>::infinity();
    result_.metrics.solver.method = s_.planner.method;
    airspace_ = !s_.obstacles.empty() || std::any_of(s_.uavs.begin(), s_.uavs.end(), [](const UavSpec& u) {
                  return u.cooperative && !u.waypoints.empty();
                });
    if (airspace_) RouteBaselines();
    if (!intruders_.empty()) {
      result_.metrics.intruder_collisions = 0;
      result_.metrics.min_intruder_separation = std::numeric_limits<double>::infinity();
    }
  }

  MissionResult Fly(const FixObserver& observe_fixes) {
    const Clock::time_point began = Clock::now();
    int stalled_steps = 0;
    result_.status = MissionStatus::kMaxSteps;
    for (int step = 0; step < s_.max_steps; ++step) {
      if (controller_.AllArrived()) {
        result_.status = MissionStatus::kCompleted;
        break;
      }
      if (OutOfTime(began)) {
        result_.status = MissionStatus::kTimeout;
        break;
      }
      const bool progressed = Step(step, observe_fixes);
      result_.steps = step + 1;
      stalled_steps = progressed ? 0 : stalled_steps + 1;
      if (stalled_steps >= s_.stall_steps) {
        result_.status = MissionStatus::kDeadlock;
        break;
      }
    }
    if (result_.status == MissionStatus::kMaxSteps && controller_.AllArrived())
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

  // One step at t = step * tau: fix, control, fly. Returns whether the fleet made progress.
  bool Step(int step, const FixObserver& observe_fixes) {
    const double t = step * s_.tau;
    DrawFixes();
    if (step == 0 && s_.filter.preflight_fixes > 1) AveragePadFixes();
    if (observe_fixes) observe_fixes(step, fixes_);
    if (three_d_ && control_.observe_fixes_3d) control_.observe_fixes_3d(step, fixes_, fixes_z_);
    const StepReport& report = three_d_ ? controller_.Step(StepInput{fixes_, fixes_z_}) : controller_.Step(fixes_);
    if (!intruders_.empty()) IntruderVelocities();
    if (!lost_links_.empty()) LostLinkVelocities();
    RecordEstimates(report);
    RecordSolve(report.solution, report.solve_ms);
    lambda_min_ = std::min(lambda_min_, report.lambda_min);
    lambda_max_ = std::max(lambda_max_, report.lambda_max);
    RecordPairs(t, report);
    RecordRisk(t, report);
    RecordRules(t, report);
    CountCollisions(t, report);
    if (!intruders_.empty()) CountIntruderContacts(t, report);
    if (!s_.obstacles.empty()) CountIncursions(t, report);
    Move(t, report);
    if (!intruders_.empty()) MoveIntruders(t, report);
    return stall_detector_.Progressed(report, controller_.uavs());
  }

  // The RNG draws x then y for each active UAV in scenario order, as the results depend on it.
  void DrawFixes() {
    const std::vector<ControlledUav>& uavs = controller_.uavs();
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      fixes_[k].reset();
      if (!uavs[k].active) continue;
      const double noise_x = normal_(rng_), noise_y = normal_(rng_);
      fixes_[k] = truth_[k] + s_.uavs[k].sigma * Vec2(noise_x, noise_y);
    }
    if (!three_d_) return;
    // Altitude from its own stream, one draw per active UAV in scenario order.
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      fixes_z_[k].reset();
      if (!uavs[k].active) continue;
      fixes_z_[k] = truth_z_[k] + s_.uavs[k].SigmaVertical() * normal_vertical_(rng_vertical_);
    }
  }

  // Before t = 0 each UAV rests on its pad: its first fix is the mean of its n pad fixes, of
  // which the first is the step's own draw and the rest come from a third stream, so that every
  // later fix is the one a single-fix flight draws.
  void AveragePadFixes() {
    const double n = s_.filter.preflight_fixes;
    std::mt19937_64 rng(SplitMix64(SplitMix64(s_.seed) ^ 0x70616466697865ULL));
    std::normal_distribution<double> normal{0.0, 1.0};
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      if (!fixes_[k]) continue;
      Vec2 sum = *fixes_[k] - truth_[k];
      double sum_z = three_d_ ? *fixes_z_[k] - truth_z_[k] : 0.0;
      for (int draw = 1; draw < s_.filter.preflight_fixes; ++draw) {
        const double noise_x = normal(rng), noise_y = normal(rng);
        sum += s_.uavs[k].sigma * Vec2(noise_x, noise_y);
        if (three_d_) sum_z += s_.uavs[k].SigmaVertical() * normal(rng);
      }
      fixes_[k] = truth_[k] + sum / n;
      if (three_d_) fixes_z_[k] = truth_z_[k] + sum_z / n;
    }
  }

  // A UAV's true position in space (3D only).
  Vec3 Truth3(std::size_t k) const { return {truth_[k].x(), truth_[k].y(), truth_z_[k]}; }
  Vec3 Flown3(const UavCommand& command) const {
    const Vec2 h = Flown(command);
    return {h.x(), h.y(), command.velocity_z + s_.uavs[static_cast<std::size_t>(command.slot)].wind_z};
  }
  // The closest approach of two commanded UAVs over the step: spheres in 3D.
  internal::Approach PairApproach(const UavCommand& ca, const UavCommand& cb) const {
    const std::size_t ka = static_cast<std::size_t>(ca.slot), kb = static_cast<std::size_t>(cb.slot);
    if (three_d_) return internal::ClosestApproachOverStep3(Truth3(ka), Flown3(ca), Truth3(kb), Flown3(cb), s_.tau);
    return internal::ClosestApproachOverStep(truth_[ka], Flown(ca), truth_[kb], Flown(cb), s_.tau);
  }
  double StartDistance(std::size_t ka, std::size_t kb) const {
    return three_d_ ? (Truth3(ka) - Truth3(kb)).norm() : (truth_[ka] - truth_[kb]).norm();
  }

  void RecordEstimates(const StepReport& report) {
    for (const UavCommand& command : report.commands) {
      const int k = command.slot;
      const Vec2& fix = *fixes_[k];
      gps_error2_ += (fix - truth_[k]).squaredNorm();
      filter_error2_ += (command.estimate - truth_[k]).squaredNorm();
      ++estimates_;
      if (three_d_) {
        const double fix_z = *fixes_z_[k];
        gps_error2_z_ += (fix_z - truth_z_[k]) * (fix_z - truth_z_[k]);
        filter_error2_z_ += (command.estimate_z - truth_z_[k]) * (command.estimate_z - truth_z_[k]);
        if (record_paths_) {
          result_.trajectories[k].gps_z.push_back(fix_z);
          result_.trajectories[k].estimate_z.push_back(command.estimate_z);
        }
      }
      if (!record_paths_) continue;
      result_.trajectories[k].gps.push_back(fix);
      result_.trajectories[k].estimate.push_back(command.estimate);
    }
  }

  // What a UAV truly flies over the step: its command, plus its wind (a fault) when it has one.
  // A UAV whose link is lost flies its own path instead.
  Vec2 Flown(const UavCommand& command) const {
    const UavSpec& u = s_.uavs[static_cast<std::size_t>(command.slot)];
    if (u.lost_link) return intruder_velocity_[static_cast<std::size_t>(command.slot)];
    return u.wind.isZero() ? command.velocity : Vec2(command.velocity + u.wind);
  }

  // The velocity along its own path of a UAV whose link is lost, as a non-cooperative UAV's
  // (IntruderVelocities), except that at the end of its path it hovers: the controller, which
  // believes it cooperative, sees it arrive.
  void LostLinkVelocities() {
    for (const int k : lost_links_) {
      const std::size_t slot = static_cast<std::size_t>(k);
      const UavSpec& u = s_.uavs[slot];
      const std::vector<Vec2> path = PathOf(u);
      const Vec2 to = path[lost_leg_[slot]] - truth_[slot];
      const double reach = u.v_max * s_.tau;
      intruder_velocity_[slot] = to.norm() <= reach ? Vec2(to / s_.tau) : Vec2(to / to.norm() * u.v_max);
    }
  }

  // A non-cooperative UAV flies its own path: each waypoint, then its target (if it has one),
  // straight at v_max, reaching a point at the end of a step (slower on that step); at the end of
  // its path it leaves.
  static std::vector<Vec2> PathOf(const UavSpec& u) {
    std::vector<Vec2> points;
    for (const Waypoint& w : u.waypoints) points.push_back(w.position);
    if (u.has_target) points.push_back(u.target);
    return points;
  }

  void IntruderVelocities() {
    for (const int k : intruders_) {
      intruder_velocity_[static_cast<std::size_t>(k)] = Vec2::Zero();
      if (!controller_.uavs()[static_cast<std::size_t>(k)].active) continue;
      const UavSpec& u = s_.uavs[static_cast<std::size_t>(k)];
      const std::vector<Vec2> path = PathOf(u);
      const Vec2 to = path[static_cast<std::size_t>(intruder_leg_[static_cast<std::size_t>(k)])] - truth_[static_cast<std::size_t>(k)];
      const double reach = u.v_max * s_.tau;
      intruder_velocity_[static_cast<std::size_t>(k)] = to.norm() <= reach ? Vec2(to / s_.tau) : Vec2(to / to.norm() * u.v_max);
    }
  }

  void MoveIntruders(double t, const StepReport& report) {
    for (const IntruderTrack& track : report.intruders) {
      const std::size_t k = static_cast<std::size_t>(track.slot);
      const UavSpec& u = s_.uavs[k];
      const std::vector<Vec2> path = PathOf(u);
      const Vec2 step = intruder_velocity_[k] * s_.tau;
      const bool reaches = (path[static_cast<std::size_t>(intruder_leg_[k])] - truth_[k]).norm() <= u.v_max * s_.tau;
      truth_[k] += step;
      UavOutcome& outcome = result_.uavs[k];
      outcome.path_length += step.norm();
      if (reaches && ++intruder_leg_[k] == static_cast<int>(path.size())) {
        truth_[k] = path.back();
        outcome.arrived = true;
        outcome.arrival_time = t + s_.tau;
        controller_.Drop(static_cast<int>(k));
      }
      outcome.waypoints_passed = std::min(intruder_leg_[k], static_cast<int>(u.waypoints.size()));
      if (!record_paths_) continue;
      Trajectory& path_record = result_.trajectories[k];
      path_record.gps.push_back(*fixes_[k]);
      path_record.estimate.push_back(track.estimate);
      path_record.velocity.push_back(intruder_velocity_[k]);
      path_record.t.push_back(t + s_.tau);
      path_record.true_pos.push_back(truth_[k]);
    }
  }

  // Each cooperative UAV against each non-cooperative one, on true positions in continuous
  // time, as CountCollisions counts the fleet's pairs (one contact, one collision).
  void CountIntruderContacts(double t, const StepReport& report) {
    Metrics& metrics = result_.metrics;
    for (const IntruderTrack& track : report.intruders) {
      const std::size_t j = static_cast<std::size_t>(track.slot);
      for (const UavCommand& command : report.commands) {
        const std::size_t k = static_cast<std::size_t>(command.slot);
        const internal::Approach approach =
            internal::ClosestApproachOverStep(truth_[k], Flown(command), truth_[j], intruder_velocity_[j], s_.tau);
        const double d_th = s_.uavs[k].radius + s_.uavs[j].radius;
        metrics.min_intruder_separation = std::min(*metrics.min_intruder_separation, approach.distance);
        const bool in_contact_already = t > 0.0 && (truth_[k] - truth_[j]).norm() < d_th;
        if (approach.distance < d_th && !in_contact_already) ++*metrics.intruder_collisions;
      }
    }
  }

  void RecordSolve(const StepSolution& solution, double ms) {
    SolverStats& stats = result_.metrics.solver;
    ++stats.solves;
    if (solution.status == SolveStatus::kFallback || solution.status == SolveStatus::kFailed) ++stats.failures;
    ++stats.status_counts[static_cast<std::size_t>(solution.status)];
    if (solution.budget_hit) ++stats.budget_hits;
    if (solution.wall_clock_hit) ++stats.wall_clock_hits;
    stats.max_gap = std::max(stats.max_gap, solution.gap);
    stats.nodes += solution.nodes;
    stats.iterations += solution.iterations;
    stats.total_ms += ms;
    stats.max_ms = std::max(stats.max_ms, ms);
    solve_ms_.push_back(ms);
  }

  void Move(double t, const StepReport& report) {
    for (const UavCommand& command : report.commands) {
      const int k = command.slot;
      const Vec2 step = Flown(command) * s_.tau;
      if (s_.uavs[k].lost_link) {
        // A point of its path reached ends the step there; the next leg begins.
        const std::vector<Vec2> path = PathOf(s_.uavs[k]);
        std::size_t& leg = lost_leg_[static_cast<std::size_t>(k)];
        const bool reaches = (path[leg] - truth_[k]).norm() <= s_.uavs[k].v_max * s_.tau;
        truth_[k] += step;
        if (reaches) {
          truth_[k] = path[leg];
          leg = std::min(leg + 1, path.size() - 1);
        }
      } else {
        truth_[k] += step;
      }
      double climb = 0.0;
      if (three_d_) {
        climb = (command.velocity_z + s_.uavs[static_cast<std::size_t>(k)].wind_z) * s_.tau;
        truth_z_[k] += climb;
      }
      if (command.flagged) {
        UavOutcome& flagged = result_.uavs[k];
        if (flagged.flagged_steps++ == 0) flagged.first_flagged = t;
        result_.metrics.flagged_steps = result_.metrics.flagged_steps.value_or(0) + 1;
      }
      UavOutcome& outcome = result_.uavs[k];
      outcome.path_length += three_d_ ? std::hypot(step.norm(), climb) : step.norm();
      if (command.arrived) {
        outcome.arrived = true;
        outcome.arrival_time = t + s_.tau;
      }
      outcome.waypoints_passed = command.next_waypoint;
      if (!record_paths_) continue;
      Trajectory& path = result_.trajectories[k];
      path.velocity.push_back(command.velocity);
      path.t.push_back(t + s_.tau);
      path.true_pos.push_back(truth_[k]);
      if (three_d_) {
        path.velocity_z.push_back(command.velocity_z);
        path.true_z.push_back(truth_z_[k]);
      }
    }
  }

  void RecordRisk(double t, const StepReport& report) {
    RiskLedgerMetrics& ledger = result_.metrics.risk;
    const StepRisk& risk = report.risk;
    ledger.pairs += risk.pairs;
    ledger.obstacles += risk.obstacles;
    ledger.intruders += risk.intruders;
    ledger.beyond_range += risk.beyond_range;
    ledger.total += risk.Total();
    if (risk.Total() > ledger.worst_step) {
      ledger.worst_step = risk.Total();
      ledger.worst_step_t = t;
    }
    if (risk.over_epsilon > 0 && ledger.over_epsilon == 0) ledger.first_over_epsilon = t;
    ledger.over_epsilon += risk.over_epsilon;
    for (const UavCommand& command : report.commands) result_.uavs[static_cast<std::size_t>(command.slot)].risk += command.risk;
    if (!s_.risk.mission) return;
    RiskBudgetMetrics& budget = *ledger.budget;
    const StepBudget& step = report.budget;
    if (!step.active) return;
    budget.remaining = step.remaining - step.charged;
    budget.overrun += risk.Total() - step.charged;
    if (risk.Total() > step.share && step.shortfall == BudgetShortfall::kNone) ++budget.borrowed;
    budget.least_step_epsilon = std::min(budget.least_step_epsilon, step.epsilon);
    budget.greatest_step_epsilon = std::max(budget.greatest_step_epsilon, step.epsilon);
    budget.replans += step.replans;
    if (step.shortfall != BudgetShortfall::kNone) {
      ++budget.not_kept;
      if (static_cast<int>(budget.steps_not_kept.size()) < kMaxBudgetStepsListed)
        budget.steps_not_kept.push_back({t, step.shortfall, risk.Total(), step.share, step.limit});
    }
    // The flight's own account: what its steps spent, against delta.
    budget.kept = ledger.total <= budget.mission;
  }

  void RecordRules(double t, const StepReport& report) {
    if (!s_.output.rules || report.commands.empty()) return;
    result_.step_rules.push_back({t, report.rules_fired, report.solution.detail.stage});
  }

  void RecordPairs(double t, const StepReport& report) {
    Metrics& metrics = result_.metrics;
    const bool paper_l1 = PaperVariantsOf(s_.planner).l1_separation;
    for (const ConflictPair& pair : report.pairs) {
      const double planned = pair.planned_distance;
      // The cylinder form's pair keeps its requirement by either coordinate.
      if (planned < pair.required * (1.0 - kViolationTolerance) &&
          !(pair.required_vertical > 0.0 && pair.planned_vertical >= pair.required_vertical * (1.0 - kViolationTolerance)))
        ++metrics.chance_violations;
      if (paper_l1) {
        const double shortfall = 1.0 - planned / pair.required;
        metrics.l1_worst_shortfall = std::max(metrics.l1_worst_shortfall.value_or(0.0), shortfall);
      }
      if (!s_.output.diagnostics) continue;
      const UavCommand& a = report.commands[pair.a];
      const UavCommand& b = report.commands[pair.b];
      const int ka = a.slot, kb = b.slot;
      const Vec2 next_a = truth_[ka] + Flown(a) * s_.tau;
      const Vec2 next_b = truth_[kb] + Flown(b) * s_.tau;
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
      d.source = pair.source;
      // Binding: planned within 1% above the requirement. A pair planned short of it (a fallback
      // step) is a violation, not a binding constraint.
      d.binding = planned >= pair.required * (1.0 - kViolationTolerance) &&
                  planned <= pair.required * (1.0 + kBindingFraction);
      result_.diagnostics.push_back(std::move(d));
    }
  }

  // Every pair flying this step, culled or not, on TRUE positions in continuous time. A pair
  // whose start offset exceeds R cannot come closer than R - reach over the step, so a uniform
  // grid at radius R finds every pair that can collide or lower min_separation or
  // min_clearance; R grows until that holds (the first steps, when nothing is close yet).
  void CountCollisions(double t, const StepReport& report) {
    Metrics& metrics = result_.metrics;
    const int n = static_cast<int>(report.commands.size());
    if (n < 2) return;
    positions_.clear();
    double fastest = 0.0, largest_d_th = 0.0, smallest_d_th = std::numeric_limits<double>::infinity();
    Vec2 low = truth_[report.commands[0].slot], high = low;
    for (const UavCommand& command : report.commands) {
      const Vec2& p = truth_[command.slot];
      positions_.push_back(p);
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
      fastest = std::max(fastest, Flown(command).norm());
      largest_d_th = std::max(largest_d_th, 2.0 * s_.uavs[command.slot].radius);
      smallest_d_th = std::min(smallest_d_th, 2.0 * s_.uavs[command.slot].radius);
    }
    // Upper bounds of both radii sums, the relative reach over the step, and the fleet's extent.
    const double reach = 2.0 * fastest * s_.tau * (1.0 + 1e-9) + 1e-9;
    const double extent = (high - low).norm();
    auto enough = [&](double radius, double separation, double clearance) {
      const double floor = radius - reach;
      return floor >= largest_d_th && floor >= separation && floor >= clearance + largest_d_th;
    };
    double radius = std::max(largest_d_th, std::isfinite(metrics.min_separation)
                                               ? metrics.min_separation + (largest_d_th - smallest_d_th)
                                               : 4.0 * largest_d_th) +
                    reach;
    while (true) {
      if (radius > extent) {
        all_pairs_.clear();
        for (int a = 0; a < n; ++a)
          for (int b = a + 1; b < n; ++b) all_pairs_.emplace_back(a, b);
        ScanPairs(t, report, all_pairs_);
        return;
      }
      world_grid_.Build(positions_, radius);
      world_grid_.PairsWithin(radius, candidates_);
      // Dry run on the candidates: would every pair outside the radius have been irrelevant?
      double separation = metrics.min_separation, clearance = metrics.min_clearance;
      for (const IndexPair& pair : candidates_) {
        const UavCommand& ca = report.commands[pair.first];
        const UavCommand& cb = report.commands[pair.second];
        // In 3D the grid is on horizontal positions: a superset, as 3D distances are no shorter.
        const double distance = PairApproach(ca, cb).distance;
        separation = std::min(separation, distance);
        clearance = std::min(clearance, distance - s_.uavs[ca.slot].radius - s_.uavs[cb.slot].radius);
      }
      if (enough(radius, separation, clearance)) break;
      radius *= 2.0;
    }
    ScanPairs(t, report, candidates_);
  }

  // The double loop's body over `pairs`, sorted by (a, b) as the double loop visited them.
  void ScanPairs(double t, const StepReport& report, const std::vector<IndexPair>& pairs) {
    Metrics& metrics = result_.metrics;
    for (const IndexPair& pair : pairs) {
      const UavCommand& ca = report.commands[pair.first];
      const UavCommand& cb = report.commands[pair.second];
      const int ka = ca.slot, kb = cb.slot;
      const internal::Approach approach = PairApproach(ca, cb);
      const double d_th = s_.uavs[ka].radius + s_.uavs[kb].radius;
      const Vec2 at_a = truth_[ka] + Flown(ca) * approach.time;
      const Vec2 at_b = truth_[kb] + Flown(cb) * approach.time;
      if (approach.distance < metrics.min_separation) {
        metrics.min_separation = approach.distance;
        result_.closest_approach =
            ClosestApproach{t + approach.time, s_.uavs[ka].id, s_.uavs[kb].id, at_a, at_b, approach.distance};
        if (three_d_) {
          result_.closest_approach->z_a = truth_z_[ka] + (ca.velocity_z + s_.uavs[ka].wind_z) * approach.time;
          result_.closest_approach->z_b = truth_z_[kb] + (cb.velocity_z + s_.uavs[kb].wind_z) * approach.time;
        }
      }
      metrics.min_clearance = std::min(metrics.min_clearance, approach.distance - d_th);
      // One contact, one collision: a pair already in contact when the step starts was counted
      // when the contact began (random-512 seed 3 counted one contact twice, once each side of
      // the instant between two steps).
      if (three_d_ && s_.separation) {
        CountCylinderConflict(t, ca, cb);
        continue;
      }
      const bool in_contact_already = t > 0.0 && StartDistance(ka, kb) < d_th;
      if (approach.distance < d_th && !in_contact_already) {
        ++metrics.collisions;
        if (result_.collision_events.size() < static_cast<std::size_t>(kMaxCollisionEvents)) {
          result_.collision_events.push_back(
              {t + approach.time, s_.uavs[ka].id, s_.uavs[kb].id, 0.5 * (at_a + at_b), approach.distance});
          if (three_d_)
            result_.collision_events.back().z = 0.5 * (truth_z_[ka] + truth_z_[kb] +
                                                       (ca.velocity_z + s_.uavs[ka].wind_z + cb.velocity_z + s_.uavs[kb].wind_z) *
                                                           approach.time);
        }
      }
    }
  }

  // The cylinder form: a collision is a pair inside both minima at some instant of the step
  // (counted once per entry, as a contact is), its event at the entry.
  void CountCylinderConflict(double t, const UavCommand& ca, const UavCommand& cb) {
    const std::size_t ka = static_cast<std::size_t>(ca.slot), kb = static_cast<std::size_t>(cb.slot);
    const Vec3 offset = Truth3(ka) - Truth3(kb), closing = Flown3(ca) - Flown3(cb);
    const double h_min = s_.separation->horizontal, v_min = s_.separation->vertical;
    const bool inside_already = t > 0.0 && std::hypot(offset.x(), offset.y()) < h_min && std::abs(offset.z()) < v_min;
    const std::optional<double> entry = internal::CylinderEntryOverStep(offset, closing, s_.tau, h_min, v_min);
    if (!entry || inside_already) return;
    ++result_.metrics.collisions;
    if (result_.collision_events.size() >= static_cast<std::size_t>(kMaxCollisionEvents)) return;
    const Vec3 at_a = Truth3(ka) + Flown3(ca) * *entry, at_b = Truth3(kb) + Flown3(cb) * *entry;
    const Vec3 middle = 0.5 * (at_a + at_b);
    result_.collision_events.push_back({t + *entry, s_.uavs[ka].id, s_.uavs[kb].id, Vec2(middle.x(), middle.y()), (at_a - at_b).norm()});
    result_.collision_events.back().z = middle.z();
  }

  // Each UAV's shortest route from its start through its waypoints to its target, around the
  // obstacles with its body's clearance: the baseline its extra distance is measured over.
  void RouteBaselines() {
    if (!s_.obstacles.empty()) obstacle_map_ = internal::ObstacleMap(s_.obstacles);
    std::map<double, std::unique_ptr<internal::RouteMap>> maps;  // by radius
    double total = 0.0;
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      const UavSpec& u = s_.uavs[k];
      if (!u.cooperative) continue;
      std::vector<Vec2> points{u.start};
      for (const Waypoint& w : u.waypoints) points.push_back(w.position);
      points.push_back(u.target);
      double length = 0.0;
      if (three_d_) {
        // The legs through the waypoints in space; round the prisms that leave the body no room
        // over or under inside the band, each leg's climb spread along its route in the plane.
        std::vector<double> heights{u.start_z};
        for (const Waypoint& w : u.waypoints) heights.push_back(w.z);
        heights.push_back(u.target_z);
        std::unique_ptr<internal::RouteMap>& map = maps[u.radius];
        if (!map && !s_.obstacles.empty() && s_.altitude) {
          const std::vector<Obstacle> routed = internal::RoutedPrisms(s_.obstacles, *s_.altitude, u.radius);
          if (!routed.empty()) map = std::make_unique<internal::RouteMap>(routed, u.radius);
        }
        for (std::size_t i = 0; i + 1 < points.size(); ++i) {
          double across = (points[i + 1] - points[i]).norm();
          if (map)
            if (const std::optional<std::vector<Vec2>> route = map->Route(points[i], points[i + 1])) {
              across = 0.0;
              for (std::size_t j = 0; j + 1 < route->size(); ++j) across += ((*route)[j + 1] - (*route)[j]).norm();
            }
          length += std::hypot(across, heights[i + 1] - heights[i]);
        }
        result_.uavs[k].route_distance = length;
        total += length;
        continue;
      }
      for (std::size_t i = 0; i + 1 < points.size(); ++i) {
        double leg = (points[i + 1] - points[i]).norm();
        if (!s_.obstacles.empty()) {
          std::unique_ptr<internal::RouteMap>& map = maps[u.radius];
          if (!map) map = std::make_unique<internal::RouteMap>(s_.obstacles, u.radius);
          if (const std::optional<std::vector<Vec2>> route = map->Route(points[i], points[i + 1])) {
            leg = 0.0;
            for (std::size_t j = 0; j + 1 < route->size(); ++j) leg += ((*route)[j + 1] - (*route)[j]).norm();
          }
        }
        length += leg;
      }
      result_.uavs[k].route_distance = length;
      total += length;
    }
    result_.metrics.route_distance = total;
    if (!s_.obstacles.empty()) result_.metrics.min_obstacle_clearance = std::numeric_limits<double>::infinity();
  }

  // Each UAV's true step against the obstacles whose boxes it comes near: the least clearance of
  // its body to each keep-out region over the step. One incursion per contact, as collisions.
  void CountIncursions(double t, const StepReport& report) {
    Metrics& metrics = result_.metrics;
    for (const UavCommand& command : report.commands) {
      const int k = command.slot;
      const UavSpec& u = s_.uavs[static_cast<std::size_t>(k)];
      const Vec2 a = truth_[k];
      const Vec2 b = a + Flown(command) * s_.tau;
      // 3D: the body against the prism, over the whole straight step in space.
      const double za = three_d_ ? truth_z_[k] : 0.0;
      const double zb = three_d_ ? za + (command.velocity_z + u.wind_z) * s_.tau : 0.0;
      obstacle_map_.Candidates(a, b, u.radius + kClearanceHorizon, obstacle_candidates_);
      for (const int o : obstacle_candidates_) {
        const Obstacle& obstacle = obstacle_map_.obstacle(o);
        const double keep_out = obstacle.buffer + u.radius;
        const double clearance =
            three_d_ ? obstacle_map_.PrismClearance(o, a, za, b, zb, internal::PrismLow(obstacle), internal::PrismHigh(obstacle), keep_out)
                     : obstacle_map_.SegmentClearance(o, a, b) - keep_out;
        metrics.min_obstacle_clearance = std::min(*metrics.min_obstacle_clearance, clearance);
        if (clearance >= 0.0) continue;
        const bool inside_already =
            t > 0.0 && (three_d_ ? obstacle_map_.PrismClearance(o, a, za, a, za, internal::PrismLow(obstacle),
                                                                internal::PrismHigh(obstacle), keep_out) < 0.0
                                 : obstacle_map_.SignedDistance(o, a) - keep_out < 0.0);
        if (inside_already) continue;
        ++metrics.incursions;
        if (result_.incursion_events.size() >= static_cast<std::size_t>(kMaxCollisionEvents)) continue;
        const bool end_deeper = obstacle_map_.SignedDistance(o, b) < obstacle_map_.SignedDistance(o, a);
        result_.incursion_events.push_back(
            {end_deeper ? t + s_.tau : t, u.id, obstacle_map_.obstacle(o).name, end_deeper ? b : a, clearance});
      }
    }
  }

  void Finish() {
    Metrics& metrics = result_.metrics;
    result_.mission_time = result_.steps * s_.tau;
    if (metrics.min_obstacle_clearance && !std::isfinite(*metrics.min_obstacle_clearance))
      metrics.min_obstacle_clearance.reset();
    if (metrics.min_intruder_separation && !std::isfinite(*metrics.min_intruder_separation))
      metrics.min_intruder_separation.reset();
    for (std::size_t k = 0; k < s_.uavs.size(); ++k) {
      UavOutcome& outcome = result_.uavs[k];
      outcome.extra_distance = outcome.path_length - outcome.route_distance.value_or(outcome.straight_distance);
      outcome.final_error = three_d_ ? std::hypot((truth_[k] - s_.uavs[k].target).norm(), truth_z_[k] - s_.uavs[k].target_z)
                                     : (truth_[k] - PathOf(s_.uavs[k]).back()).norm();
      if (!outcome.cooperative) continue;
      metrics.extra_distance += outcome.extra_distance;
      metrics.straight_distance += outcome.straight_distance;
    }
    if (lambda_max_ >= lambda_min_ && lambda_max_ - lambda_min_ <= 1e-12 * std::max(1.0, lambda_max_))
      metrics.safety_distance = lambda_max_;
    if (estimates_ > 0) {
      metrics.estimation_rmse.gps = std::sqrt(gps_error2_ / static_cast<double>(estimates_));
      metrics.estimation_rmse.filter = std::sqrt(filter_error2_ / static_cast<double>(estimates_));
      if (three_d_)
        metrics.estimation_rmse_vertical = EstimationRmse{std::sqrt(gps_error2_z_ / static_cast<double>(estimates_)),
                                                          std::sqrt(filter_error2_z_ / static_cast<double>(estimates_))};
    }
    metrics.solver.p50_ms = Median(solve_ms_);
    metrics.solver.step_ms = std::move(solve_ms_);
  }

  const Scenario& s_;
  const MissionControl& control_;
  const bool record_paths_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  const bool three_d_;
  std::mt19937_64 rng_vertical_;
  std::normal_distribution<double> normal_vertical_{0.0, 1.0};
  Controller controller_;
  std::vector<double> truth_z_;                // 3D only, per UAV
  std::vector<std::optional<double>> fixes_z_;  // 3D only: this step's altitude fixes
  std::vector<Vec2> truth_;
  std::vector<std::optional<Vec2>> fixes_;  // per UAV, this step's draw; empty once arrived
  std::vector<int> intruders_;              // the non-cooperative UAVs' indices
  std::vector<Vec2> intruder_velocity_;     // per UAV: a non-cooperative one's true velocity this step
  std::vector<int> intruder_leg_;           // per UAV: the point of its path it flies to
  std::vector<int> lost_links_;             // the indices of cooperative UAVs whose link is lost
  std::vector<std::size_t> lost_leg_;       // per UAV: the point of a lost one's path it flies to
  std::vector<double> solve_ms_;
  StallDetector stall_detector_{s_.uavs.size(), three_d_};
  // Reused by CountCollisions: true positions of this step's fleet, its grid and candidate pairs.
  std::vector<Vec2> positions_;
  UniformGrid world_grid_;
  std::vector<IndexPair> candidates_, all_pairs_;
  double lambda_min_ = std::numeric_limits<double>::infinity();
  double lambda_max_ = -std::numeric_limits<double>::infinity();
  double gps_error2_ = 0.0, filter_error2_ = 0.0;
  double gps_error2_z_ = 0.0, filter_error2_z_ = 0.0;
  long long estimates_ = 0;
  MissionResult result_;
  bool airspace_ = false;  // obstacles or waypoints: routes are the baseline
  internal::ObstacleMap obstacle_map_;
  std::vector<int> obstacle_candidates_;
};

}  // namespace

double TimeBoundSteps(const std::vector<UavSpec>& uavs, double tau) {
  double longest = 0.0;
  // In 3D the climb may take longer; in 2D both altitudes are 0 and the climb's term is 0.
  for (const UavSpec& u : uavs)
    if (u.has_target)
      longest = std::max({longest, (u.target - u.start).norm() / (u.v_max * tau),
                          std::abs(u.target_z - u.start_z) / (u.v_max_vertical * tau)});
  // An exact multiple of the step is not rounded past itself.
  return std::ceil(longest - 1e-9);
}

MissionResult RunMission(const Scenario& scenario, const MissionControl& control) {
  return MissionRun(scenario, control).Fly(control.observe_fixes);
}

}  // namespace ecaso
