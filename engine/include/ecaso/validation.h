// Field-named validation of a scenario, done once at entry (OSQP style).
#pragma once

#include "ecaso/scenario.h"

#include <string>
#include <vector>

namespace ecaso {

/// One problem with one input field. `path` uses the JSON spelling, e.g. "uavs[3].sigma".
struct FieldError {
  std::string path;
  std::string message;  ///< full sentence naming the field, e.g. "uavs[3].sigma must be > 0 (got -1)"
};

/// Hard limits that an embedding service may tighten.
struct ValidationLimits {
  int max_uavs = 100000;  ///< the engine scales to 10,000 (issue 9); the HTTP service sets its own
  int max_steps = 100000;
};

/// Every problem in the scenario, not just the first. Empty means valid.
std::vector<FieldError> Validate(const Scenario& scenario, const ValidationLimits& limits = {});

}  // namespace ecaso
