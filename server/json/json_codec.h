// Where JSON meets the engine's structs: scenario in, result out. Shared by the CLI and HTTP.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"
#include "ecaso/validation.h"
#include "geo_frame.h"
#include "json_bounded.h"
#include "obstacle_paths.h"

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
  /// Why the text was not read as a document (kNone when it was and the field checks ran).
  JsonFailure json_failure = JsonFailure::kNone;
  /// Set when the document gave `frame`: its positions were [lon, lat] and `scenario` holds them
  /// in the local east-north metres of this origin.
  std::optional<GeoFrame> frame;
  /// With zones: one entry per obstacle of `scenario`, the name of the zone it came from (a
  /// MultiPolygon's pieces share theirs), empty for the document's own `obstacles`.
  std::vector<std::string> obstacle_zones;
};

/// Reads a scenario document. Every key but "uavs" has a default; unknown keys are errors.
/// Under ValidationScope::kSession it reads a live session's create document instead: the keys a
/// session shares with a scenario (no seed, max_steps, area or output), UAV starts optional, and
/// Validate's session checks.
ScenarioParse ParseScenario(const nlohmann::json& document, const ValidationLimits& limits = {},
                            ValidationScope scope = ValidationScope::kMission);

struct UavParse {
  std::optional<UavSpec> uav;      ///< set only when `errors` is empty
  std::vector<FieldError> errors;  ///< unknown keys, wrong types, then ValidateUav()
};

/// Reads one UAV object of a live session (a joining one), as a session's create reads each:
/// start optional, the fields checked by ValidateSessionUav against the session's settings
/// `session` (its positions have session.dimensions coordinates). `path` names it in errors
/// ("join[0]"). With `projection` (a session's frame) its positions are [lon, lat], read as a
/// scenario's are.
UavParse ParseSessionUav(const nlohmann::json& value, const std::string& path, const Scenario& session,
                         const GeoProjection* projection = nullptr);

/// One position at `path`, read as a scenario's are: [x, y] m without `projection` (the bounds
/// are then Validate's), else [lon, lat] degrees checked for range and distance from the origin
/// and returned in the frame's local metres. nullopt with `errors` appended when refused.
std::optional<Vec2> ParsePosition(const nlohmann::json& value, const std::string& path, const GeoProjection* projection,
                                  std::vector<FieldError>& errors);

/// A local position as the documents write it: [lon, lat] with `projection`, else [x, y] m.
Document PositionToJson(const Vec2& position, const GeoProjection* projection);
/// A 3D position: the above with its altitude z (m) as the third number, in either frame.
Document PositionToJson(const Vec2& position, double z, const GeoProjection* projection);

struct ObstacleParse {
  std::optional<Obstacle> obstacle;  ///< set only when `errors` is empty
  std::vector<FieldError> errors;    ///< unknown keys and wrong types; the geometry is Validate's
};

/// Reads one obstacle object in local metres, as a scenario's `obstacles[k]` is read (a live
/// session's added ones). `path` names it in errors ("obstacles.add[0]").
/// With `projection` its positions are [lon, lat].
ObstacleParse ParseObstacle(const nlohmann::json& value, const std::string& path, const GeoProjection* projection = nullptr);

struct ZonesParse {
  std::vector<Obstacle> obstacles;       ///< in document order; set only when `errors` is empty
  std::vector<std::string> zone_names;   ///< per obstacle, the zone it came from
  std::vector<ObstacleSource> sources;   ///< per obstacle, its input path (for InputPaths)
  std::vector<FieldError> errors;        ///< unknown shapes, wrong types; the geometry is Validate's
};

/// Reads a `zones` value (a GeoJSON FeatureCollection or an ED-269 document) as a scenario's
/// `zones` is read; `path` names it in errors ("zones.add" gives "zones.add.features[2]...").
ZonesParse ParseZones(const nlohmann::json& zones, const std::string& path, const GeoProjection& projection);

/// An obstacle as a scenario document holds it (ParseObstacle reads it back); with `projection`
/// its positions are written as [lon, lat].
Document ObstacleToJson(const Obstacle& obstacle, const GeoProjection* projection = nullptr);

/// The one entry point from text to Scenario (CLI files, HTTP bodies, mission workers, tests).
/// Parses text through ParseJsonBounded first; a text that is not a document gives one error with
/// the parser's path and position, and `json_failure` says why. `overrides` (an object, or null
/// for none) is laid over the document before it is read, key by key into nested objects, so that
/// command-line settings pass the same checks as the file; a key whose value in the document is
/// not an object is left for the reader to report.
ScenarioParse ParseScenarioText(const std::string& text, const ValidationLimits& limits = {},
                                const nlohmann::json& overrides = nullptr);

/// The result document (openapi/openapi.yaml, MissionResult). Honours scenario.output for trajectories/diagnostics.
/// With a frame, positions are written back as [lon, lat] and the frame is echoed.
Document ResultToJson(const MissionResult& result, const Scenario& scenario,
                      const std::optional<GeoFrame>& frame = std::nullopt);

/// The result as an RFC 7946 FeatureCollection in the frame's [lon, lat]: one LineString per UAV
/// (its true path, its outcome as properties) and one Point per collision. Needs the trajectories.
Document ResultToGeoJson(const MissionResult& result, const Scenario& scenario, const GeoFrame& frame);

/// The scenario document ParseScenario() reads back to an equal Scenario (every setting
/// written out, doubles at round-trip precision). Used by `ecaso scenario`.
Document ScenarioToJson(const Scenario& scenario);

/// Deterministic text of a document: same input, same bytes.
std::string Dump(const Document& document);

/// JSON numbers for non-finite doubles would be invalid; the codec writes null instead.
Document Number(double value);

/// The rules that fired in a step, by name, with how many UAVs or pairs each acted on; rules that
/// did not fire are left out.
Document RulesFiredJson(const std::array<int, kControllerRuleCount>& fired);

/// The planner settings as a scenario or session document holds them, keys in the README's
/// order. `step_time_limit` (s) is written only when given: the documents keep "absent" (10 tau),
/// the result writes the resolved value.
Document PlannerSettingsToJson(const PlannerSettings& settings, std::optional<double> step_time_limit);

/// Scenario-level keys the result echoes: the effective planner settings, labelled.
Document PlannerToJson(const Scenario& scenario);

}  // namespace ecaso::json
