// Whole-mission plans for a fleet (circle-K): every UAV's positions at whole steps,
// with straight flight at constant velocity within each step. The search finds plans that keep
// every pair a separation apart at every instant and every step within a length; it backs
// bench/swap_plan_search.cpp and the controller's swap plan (docs/method.md "Swap plan").
#pragma once

#include "ecaso/scenario.h"

#include <chrono>
#include <vector>

namespace ecaso::internal {

/// positions[t * uavs + k]: UAV k at t = 0 .. steps (t in steps of tau), m.
struct SwapPlan {
  int uavs = 0;
  int steps = 0;
  std::vector<Vec2> positions;

  Vec2& At(int t, int k) { return positions[static_cast<std::size_t>(t * uavs + k)]; }
  const Vec2& At(int t, int k) const { return positions[static_cast<std::size_t>(t * uavs + k)]; }
};

struct SwapPlanCheck {
  double least_separation = 0.0;  ///< m: the closest any two UAVs come, at any instant
  double longest_step = 0.0;      ///< m: the longest distance a UAV flies in one step
};

/// Closest approach within a step of two straight flights whose offset a - b is d0 at its start
/// and d1 at its end (m). Writes where it falls, s in [0, 1].
double ClosestApproachInStep(const Vec2& d0, const Vec2& d1, double& s);

/// The exact least separation and longest step of a plan, over every pair and every step.
SwapPlanCheck CheckSwapPlan(const SwapPlan& plan);

/// Starts and targets (m, one each per UAV) joined by circular arcs flown at constant speed over
/// `steps`: each arc passes `offset` (m) to the right of its chord's midpoint, odd UAVs'
/// `odd_offset` (a second lane). Offset 0 is the straight line.
SwapPlan ArcPlan(const std::vector<Vec2>& starts, const std::vector<Vec2>& targets, int steps, double offset,
                 double odd_offset);

/// From `start`, Adam on the squared shortfalls of every step's length below `step_limit` (m)
/// and of every pair's closest approach in every step below `separation` (m), `iterations`
/// times. Every 200 iterations the iterate is projected onto the step limit and checked
/// exactly; the best plan that passes is returned, with its check in `best` (least_separation
/// -1 if none passed). Starts and targets stay fixed. Deterministic: no randomness, and the
/// clock only as a guard: past `deadline` (read at those checks) it gives up, returning `start`
/// with least_separation -1, and sets `*stopped` (when given) to whether it did.
SwapPlan SearchSwapPlan(SwapPlan start, double separation, double step_limit, int iterations, SwapPlanCheck& best,
                        std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max(),
                        bool* stopped = nullptr);

}  // namespace ecaso::internal
