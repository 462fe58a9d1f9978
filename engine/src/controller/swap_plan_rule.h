// The swap plan (docs/method.md, "Swap plan"): straight lines cannot land a crowded symmetric
// swap on time, as they all meet in the middle. At a mission's first step a whole-mission plan
// that keeps lambda is searched, and qp then tracks it under its unchanged rows: the plan only
// says where each UAV would like to be, so the chance constraint holds whether or not the UAVs
// keep to it.
#pragma once

#include "controller/pair_requirement.h"
#include "ecaso/controller.h"
#include "step/step_guidance.h"

#include <chrono>
#include <optional>
#include <vector>

namespace ecaso::internal {

class SwapPlanRule {
 public:
  /// Searched for swaps of at least this many UAVs (the paper's 8 land on time without one) ...
  static constexpr int kMinUavs = 16;
  /// ... that one roundabout ring cannot pass on time: where K UAVs lambda apart on a ring about
  /// the middle need arcs more than this fraction longer than the straight lines ...
  static constexpr double kRingExcess = 0.03;
  /// ... in this multiple of the time bound max |T - S| / v_max in whole steps ...
  static constexpr double kTimeRatio = 1.10;
  /// ... at this fraction of v_max, so that a UAV the noise has set back can catch up ...
  static constexpr double kSpeedFraction = 0.99;
  /// ... from arcs that pass these fractions of half the longest chord to the right of its
  /// midpoint, even and odd UAVs in two lanes ...
  static constexpr double kOuterLane = 0.35;
  static constexpr double kInnerLane = 0.29;
  /// ... seeking lambda plus each of these in turn, m, for kIterations each, each warm-started
  /// from the last (a rung the search does not reach still pulls it higher) ...
  static constexpr double kRungs[] = {0.25, 0.5, 0.75, 1.0};
  static constexpr int kIterations = 1500;
  /// ... while the rungs stay within this deterministic budget of UAV-step-iterations ...
  static constexpr double kWork = 8.0e7;
  /// ... and this share of the step's wall-clock guard, past which there is no plan.
  static constexpr double kGuardShare = 0.8;
  /// Followed towards the position this many steps ahead, so that one noisy fix does not turn it.
  static constexpr int kLead = 2;

  /// Searches a plan for the problem's fleet (problem index i is slot slot_of[i] of `uavs`) and
  /// keeps it only if its exact check keeps `lambda`. Returns the search's wall clock, ms.
  /// A step deadline, when given, bounds the search to kGuardShare of the time left to it as well;
  /// `clock_rungs` gets the rungs the clock let finish when it stopped the search (else -1), and
  /// `cut` says whether it stopped it before it kept a plan. With `replay_rungs` (a recorded
  /// clock_rungs) the search runs without a clock and stops where that says.
  double Plan(const StepProblem& problem, const std::vector<int>& slot_of, const std::vector<ControlledUav>& uavs,
              double lambda, const ControllerSettings& settings, int step,
              const std::optional<std::chrono::steady_clock::time_point>& step_deadline, const int* replay_rungs,
              int& clock_rungs, bool& cut);
  bool Following(int step) const { return !plan_.empty() && step - begins_ < steps_; }
  /// Each UAV's preferred velocity (guidance.greedy, one per problem UAV, as guidance.uavs):
  /// towards its plan position kLead steps ahead, from its estimate, or from its plan position
  /// while its filter is young (`uncertainty`, per slot). Every UAV of a plan is on its critical path.
  /// Returns how many UAVs it steered.
  int Follow(const StepProblem& problem, StepGuidance& guidance, const std::vector<int>& slot_of,
             const std::vector<UavUncertainty>& uncertainty, std::size_t fleet, double tau, int step) const;
  void Drop() { plan_.clear(); }

 private:
  void Search(const StepProblem& problem, const std::vector<int>& slot_of, const std::vector<ControlledUav>& uavs,
              double lambda, const ControllerSettings& settings, int step, std::chrono::steady_clock::time_point deadline,
              int rung_limit, int& clock_rungs);

  // Positions at [t * fleet + slot] for t = 0 .. steps_, begun at step begins_; empty when there is none.
  std::vector<Vec2> plan_;
  int steps_ = 0;
  int begins_ = 0;
};

}  // namespace ecaso::internal
