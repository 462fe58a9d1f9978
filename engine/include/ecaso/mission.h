// Fly a whole mission in simulation: GPS fix, Kalman filter, plan, true motion, step by step.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <functional>

namespace ecaso {

struct MissionControl {
  /// Wall-clock budget for the whole mission, s; <= 0 means none. When it runs out the mission
  /// stops between steps with status kTimeout and returns what was flown.
  double wall_time_limit = 0.0;
  /// Polled between steps; returning true stops the mission with status kTimeout.
  std::function<bool()> should_stop;
};

/// Requires a scenario that Validate() accepts. Never throws for a valid scenario: solver
/// failures fall back and are counted in the result.
MissionResult RunMission(const Scenario& scenario, const MissionControl& control = {});

}  // namespace ecaso
