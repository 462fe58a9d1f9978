#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <ostream>

namespace ecaso::cli {

/// The one-screen human summary of a flown mission.
void PrintMissionSummary(std::ostream& out, const Scenario& scenario, const MissionResult& result);

}  // namespace ecaso::cli
