// Scenario JSON text -> Scenario + validation + the up-front result-size bound: the path every CLI
// file and HTTP body takes before a mission flies. Any crash, sanitizer report or broken
// invariant (a parse that yields both a scenario and errors, an error without a message, a zone
// outside [lon, lat], an echo that does not read back) fails.
#include "json_bounded.h"
#include "json_codec.h"
#include "result_size.h"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(text);
  if (parse.scenario.has_value() == !parse.errors.empty()) __builtin_trap();
  for (const ecaso::FieldError& error : parse.errors) {
    if (error.message.empty()) __builtin_trap();
    // Messages quote input through Excerpt: nothing a client sends is echoed without bound.
    if (error.message.size() > 2048) __builtin_trap();
  }
  if (parse.scenario) {
    const auto estimate = ecaso::json::EstimateResultSize(*parse.scenario, 1024 * 1024);
    if (estimate.json_bytes == 0 || estimate.memory_bytes == 0) __builtin_trap();
    (void)ecaso::json::CheckResultSize(*parse.scenario, ecaso::json::kDefaultMaxResponseBytes, "--max-response");
    (void)ecaso::json::Dump(ecaso::json::PlannerToJson(*parse.scenario));
    // A geodetic scenario's positions, zones included, map back to [lon, lat] in range.
    if (parse.frame) {
      const ecaso::json::GeoProjection projection(*parse.frame);
      const auto in_range = [&](const ecaso::Vec2& local) {
        const ecaso::Vec2 back = projection.ToLonLat(local);
        if (!ecaso::json::LonLatProblem(back.x(), back.y()).empty()) __builtin_trap();
      };
      for (const ecaso::UavSpec& uav : parse.scenario->uavs) in_range(uav.start);
      for (const ecaso::Obstacle& obstacle : parse.scenario->obstacles) {
        if (obstacle.shape == ecaso::ObstacleShape::kCircle) in_range(obstacle.center);
        for (const ecaso::Vec2& vertex : obstacle.outer) in_range(vertex);
      }
      // The GeoJSON result draws every obstacle and zone.
      (void)ecaso::json::Dump(ecaso::json::ResultToGeoJson(ecaso::MissionResult{}, *parse.scenario, *parse.frame));
    } else {
      // The echo of a local scenario reads back with the same airspace.
      const ecaso::json::ScenarioParse again = ecaso::json::ParseScenarioText(ecaso::json::Dump(ecaso::json::ScenarioToJson(*parse.scenario)));
      if (!again.scenario || again.scenario->obstacles.size() != parse.scenario->obstacles.size()) __builtin_trap();
      for (std::size_t k = 0; k < parse.scenario->uavs.size(); ++k)
        if (again.scenario->uavs[k].waypoints != parse.scenario->uavs[k].waypoints) __builtin_trap();
    }
  }
  return 0;
}
