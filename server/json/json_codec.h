// Where JSON meets the engine's structs: scenario in, result out. Shared by the CLI and HTTP.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"
#include "ecaso/validation.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace ecaso::json {

/// Output documents keep the documented key order, so they read like the spec.
using Document = nlohmann::ordered_json;

struct ScenarioParse {
  std::optional<Scenario> scenario;  ///< set only when `errors` is empty
  std::vector<FieldError> errors;    ///< every problem: unknown keys, wrong types, then Validate()
  bool malformed_json = false;       ///< the text was not JSON at all (HTTP 400 rather than 422)
};

/// Reads a scenario document. Every key but "uavs" has a default; unknown keys are errors.
ScenarioParse ParseScenario(const nlohmann::json& document, const ValidationLimits& limits = {});

/// Parses text first; malformed JSON gives one error with path "" and the parser's position.
ScenarioParse ParseScenarioText(const std::string& text, const ValidationLimits& limits = {});

/// The result document (issue 2's schema). Honours scenario.output for trajectories/diagnostics.
Document ResultToJson(const MissionResult& result, const Scenario& scenario);

/// The scenario document ParseScenario() reads back to an equal Scenario (every setting
/// written out, doubles at round-trip precision). Used by `ecaso scenario`.
Document ScenarioToJson(const Scenario& scenario);

/// Deterministic text of a document: same input, same bytes.
std::string Dump(const Document& document);

/// JSON numbers for non-finite doubles would be invalid; the codec writes null instead.
Document Number(double value);

/// Scenario-level keys the result echoes: the effective planner settings, labelled.
Document PlannerToJson(const Scenario& scenario);

}  // namespace ecaso::json
