// Scenarios for engine tests from the checkout's example files. This goes through the JSON room
// (ecaso_json), so a test using it links ecaso_test_scenarios and says so in tests/CMakeLists.txt;
// engine tests that build their scenario in code or with the scenario generator need neither.
#pragma once

#include "ecaso/scenario.h"

#include <string>

namespace ecaso::test {

/// The scenario of a JSON text; a parse failure is a test failure naming the first error, and an
/// empty Scenario comes back.
Scenario ScenarioFromText(const std::string& text);

/// The same for a file (path inside the checkout or absolute).
Scenario ScenarioFromFile(const std::string& path);

/// examples/<name>.
Scenario ExampleScenario(const std::string& name);

}  // namespace ecaso::test
