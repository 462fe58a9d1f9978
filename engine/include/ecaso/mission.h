// Fly a whole mission in simulation: the world (truth, GPS noise, true motion, metrics) drives
// the Controller (filters, chance constraint, planner) step by step.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <functional>
#include <optional>
#include <vector>

namespace ecaso {

/// Sees each step's fixes before the controller does: one entry per scenario UAV, in order,
/// empty for a UAV that has arrived. `ecaso run --record-fixes` logs them.
using FixObserver = std::function<void(int step, const std::vector<std::optional<Vec2>>& fixes)>;
/// The same in a 3D mission, with each fix's altitude beside it (`fixes_z` parallel to `fixes`).
using FixObserver3 = std::function<void(int step, const std::vector<std::optional<Vec2>>& fixes,
                                        const std::vector<std::optional<double>>& fixes_z)>;

struct MissionControl {
  /// Wall-clock budget for the whole mission, s; <= 0 means none. When it runs out the mission
  /// stops between steps with status kTimeout and returns what was flown.
  double wall_time_limit = 0.0;
  /// Polled between steps; returning true stops the mission with status kTimeout.
  std::function<bool()> should_stop;
  /// Optional; called once per step with the fixes the world drew.
  FixObserver observe_fixes;
  /// Optional, 3D missions only; called after observe_fixes with the altitudes too.
  FixObserver3 observe_fixes_3d;
  /// Record every UAV's trajectory even when scenario.output.trajectories is off, as a caller
  /// that draws the mission needs them (RenderMissionPng). false records them only when the
  /// output asks, so that a mission without them holds O(UAVs), not O(UAVs x steps).
  bool keep_trajectories = true;
};

/// The mission-time bound in whole steps: the longest straight flight at v_max,
/// max_k |T_k - S_k| / (v_max,k tau), rounded up (in 3D, the horizontal part's and the climb's at
/// v_max_vertical, whichever is longer). No mission lands every UAV in fewer steps.
/// Sweeps report mission time against it; the swap plan and generated fleets are sized by it.
double TimeBoundSteps(const std::vector<UavSpec>& uavs, double tau);

/// Requires a scenario that Validate() accepts. Never throws for a valid scenario: solver
/// failures fall back and are counted in the result.
MissionResult RunMission(const Scenario& scenario, const MissionControl& control = {});

}  // namespace ecaso
