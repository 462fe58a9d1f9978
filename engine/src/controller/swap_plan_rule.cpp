#include "controller/swap_plan_rule.h"

#include "controller/critical_path.h"
#include "ecaso/mission.h"
#include "swap_plan/swap_plan.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

namespace ecaso::internal {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

double SwapPlanRule::Plan(const StepProblem& problem, const std::vector<int>& slot_of,
                          const std::vector<ControlledUav>& uavs, double lambda, const ControllerSettings& settings,
                          int step, const std::optional<Clock::time_point>& step_deadline, const int* replay_rungs,
                          int& clock_rungs, bool& cut) {
  const Clock::time_point began = Clock::now();
  Clock::duration share = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kGuardShare * settings.StepTimeLimit()));
  if (step_deadline) share = std::min(share, std::chrono::duration_cast<Clock::duration>(kGuardShare * (*step_deadline - began)));
  const Clock::time_point deadline = replay_rungs ? Clock::time_point::max() : began + share;
  clock_rungs = -1;
  Search(problem, slot_of, uavs, lambda, settings, step, deadline, replay_rungs ? *replay_rungs : -1, clock_rungs);
  if (replay_rungs) clock_rungs = *replay_rungs;
  cut = plan_.empty() && clock_rungs >= 0;
  return std::chrono::duration<double, std::milli>(Clock::now() - began).count();
}

void SwapPlanRule::Search(const StepProblem& problem, const std::vector<int>& slot_of,
                          const std::vector<ControlledUav>& uavs, double lambda, const ControllerSettings& settings,
                          int step, Clock::time_point deadline, int rung_limit, int& clock_rungs) {
  const std::size_t n = problem.uavs.size();
  // The plan is the whole cooperative fleet's. Non-cooperative UAVs are not in it: it only sets
  // preferred velocities, and the intruder rule's rows, kept every step, steer round them.
  const auto cooperative = static_cast<std::size_t>(
      std::count_if(uavs.begin(), uavs.end(), [](const ControlledUav& u) { return u.spec.cooperative; }));
  if (n < static_cast<std::size_t>(kMinUavs) || n != cooperative) return;
  // The plan runs from the declared starts: from first fixes, a metre off, the search stalled
  // short of lambda; from the declared ones it is the same for every noise seed. A fleet whose
  // fixes disagree with its declared starts (a live session that sent none) gets no plan.
  std::vector<Vec2> starts, targets;
  std::vector<UavSpec> specs;
  double longest_chord = 0.0, least_v_max = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const UavSpec& spec = uavs[static_cast<std::size_t>(slot_of[i])].spec;
    if ((problem.uavs[i].position - spec.start).norm() > 5.0 * spec.sigma) return;
    starts.push_back(spec.start);
    targets.push_back(spec.target);
    specs.push_back(spec);
    longest_chord = std::max(longest_chord, (spec.target - spec.start).norm());
    least_v_max = std::min(least_v_max, spec.v_max);
  }
  // One ring of n UAVs lambda apart about the middle has radius n lambda / (2 pi); the arc
  // through it from a chord's end is that much longer than the chord.
  const double half_chord = 0.5 * longest_chord;
  const double ring = static_cast<double>(n) * lambda / (2.0 * M_PI);
  if (!(half_chord > ring)) return;
  const double arc_radius = (half_chord * half_chord + ring * ring) / (2.0 * ring);
  const double arc = 2.0 * arc_radius * std::asin(half_chord / arc_radius);
  if (arc <= (1.0 + kRingExcess) * longest_chord) return;

  const int bound = static_cast<int>(TimeBoundSteps(specs, settings.tau));
  const int steps = static_cast<int>(std::floor(kTimeRatio * bound + 1e-9));
  const double step_limit = kSpeedFraction * least_v_max * settings.tau;
  if (steps < 2) return;
  SwapPlan plan = ArcPlan(starts, targets, steps, kOuterLane * half_chord, kInnerLane * half_chord);
  SwapPlanCheck best{-1.0, 0.0};
  SwapPlan best_plan;
  const double rung_work = static_cast<double>(kIterations) * static_cast<double>(n) * steps;
  double work = 0.0;
  for (int index = 0; index < static_cast<int>(std::size(kRungs)); ++index) {
    if (work > 0.0 && work + rung_work > kWork) break;
    // The rungs a recorded clock let finish; a stopped rung changes nothing, nor do later ones.
    if (rung_limit >= 0 && index >= rung_limit) break;
    work += rung_work;
    SwapPlanCheck found;
    bool stopped = false;
    plan = SearchSwapPlan(plan, lambda + kRungs[index], step_limit, kIterations, found, deadline, &stopped);
    if (stopped) {
      clock_rungs = index;
      break;
    }
    if (found.least_separation > best.least_separation) {
      best = found;
      best_plan = plan;
    }
  }
  if (!(best.least_separation >= lambda) || best.longest_step > step_limit * (1.0 + 1e-9)) return;
  const std::size_t fleet = uavs.size();  // Follow's stride
  plan_.assign((static_cast<std::size_t>(steps) + 1) * fleet, Vec2::Zero());
  for (int t = 0; t <= steps; ++t)
    for (std::size_t i = 0; i < n; ++i)
      plan_[static_cast<std::size_t>(t) * fleet + static_cast<std::size_t>(slot_of[i])] = best_plan.At(t, static_cast<int>(i));
  steps_ = steps;
  begins_ = step;
}

int SwapPlanRule::Follow(const StepProblem& problem, StepGuidance& guidance, const std::vector<int>& slot_of,
                         const std::vector<UavUncertainty>& uncertainty, std::size_t fleet, double tau, int step) const {
  const int along = step - begins_;
  const int lead = std::min(kLead, steps_ - along);
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) {
    const PlanningUav& uav = problem.uavs[i];
    const std::size_t slot = static_cast<std::size_t>(slot_of[i]);
    const Vec2& aim = plan_[static_cast<std::size_t>(along + lead) * fleet + slot];
    // While its filter is young an estimate's error is the GPS's, and steering it onto the plan
    // would steer the UAV off it by that error. It flies the plan's own velocity instead, which
    // keeps the plan's separation from the declared starts.
    const Vec2& from = uncertainty[slot].young_filter ? plan_[static_cast<std::size_t>(along) * fleet + slot] : uav.position;
    Vec2 velocity = (aim - from) / (lead * tau);
    if (velocity.norm() > uav.v_max) velocity *= uav.v_max / velocity.norm();
    guidance.greedy[i] = velocity;
    // A step's lag has little speed in hand to be made up (kSpeedFraction), so qp turns before it slows.
    guidance.uavs[i].along_track_weight = CriticalPath::kAlongTrackWeight;
  }
  return static_cast<int>(problem.uavs.size());
}

}  // namespace ecaso::internal
