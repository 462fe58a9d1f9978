// The airspace at the JSON edge: obstacles, waypoints and on_arrival read in local metres, GeoJSON
// and ED-269 zones read through the geodetic frame (distances checked with GeographicLib's
// Geodesic, independent of the frame's LocalCartesian), zone paths translated back to the input,
// the echo and result writers, and the result-size guard's incursion events.
#include "json_codec.h"
#include "obstacle_paths.h"
#include "result_size.h"

#include <GeographicLib/Geodesic.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <utility>
#include <string>
#include <vector>

namespace {

using ecaso::Obstacle;
using ecaso::ObstacleShape;
using ecaso::Vec2;
using nlohmann::json;
namespace j = ecaso::json;

constexpr double kLon = 8.5417, kLat = 47.3769;

json Geodetic(const json& zones) {
  json doc = json::parse(R"({"frame": {"origin": [8.5417, 47.3769]},
    "uavs": [{"id": "A", "start": [8.5404, 47.3769], "target": [8.5430, 47.3769]}]})");
  doc["zones"] = zones;
  return doc;
}

ecaso::UavSpec Uav(const std::string& id, const Vec2& start, const Vec2& target) {
  ecaso::UavSpec u;
  u.id = id;
  u.start = start;
  u.target = target;
  return u;
}

std::vector<std::string> Paths(const j::ScenarioParse& parse) {
  std::vector<std::string> out;
  for (const ecaso::FieldError& e : parse.errors) out.push_back(e.path);
  return out;
}

// [lon, lat] of the point `east`, `north` metres from the origin along the geodesic of that bearing.
std::pair<double, double> Offset(double east, double north) {
  double lat = 0.0, lon = 0.0;
  GeographicLib::Geodesic::WGS84().Direct(kLat, kLon, std::atan2(east, north) * 180.0 / std::numbers::pi, std::hypot(east, north), lat, lon);
  return {lon, lat};
}

// Geodesic distance from the origin to [lon, lat], m.
double FromOrigin(double lon, double lat) {
  double s = 0.0;
  GeographicLib::Geodesic::WGS84().Inverse(kLat, kLon, lat, lon, s);
  return s;
}

TEST(AirspaceJson, ReadsLocalObstaclesWaypointsAndOnArrival) {
  const j::ScenarioParse parse = j::ParseScenario(json::parse(R"({
    "obstacle_epsilon": 0.001,
    "obstacles": [
      {"name": "B1", "polygon": [[0, 20], [20, 20], [20, 40], [0, 40], [0, 20]], "holes": [[[5, 25], [8, 25], [8, 28]]], "buffer": 2},
      {"name": "mast", "circle": {"center": [50, -20], "radius": 4}, "lower": 0, "upper": 60}],
    "uavs": [{"id": "u0", "start": [-10, 0], "target": [80, 0], "on_arrival": "hover",
              "waypoints": [{"position": [30, 5], "tolerance": 2}, {"position": [60, 0]}]}]})"));
  ASSERT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors[0].message);
  const ecaso::Scenario& s = *parse.scenario;
  EXPECT_EQ(s.obstacle_epsilon, 0.001);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_EQ(s.obstacles[0].shape, ObstacleShape::kPolygon);
  EXPECT_EQ(s.obstacles[0].outer.size(), 4u) << "the closing vertex is dropped";
  ASSERT_EQ(s.obstacles[0].holes.size(), 1u);
  EXPECT_EQ(s.obstacles[0].holes[0][2], Vec2(8, 28));
  EXPECT_EQ(s.obstacles[0].buffer, 2.0);
  EXPECT_EQ(s.obstacles[1].shape, ObstacleShape::kCircle);
  EXPECT_EQ(s.obstacles[1].center, Vec2(50, -20));
  EXPECT_EQ(s.obstacles[1].radius, 4.0);
  EXPECT_EQ(s.obstacles[1].upper, 60.0);
  EXPECT_FALSE(s.obstacles[0].lower.has_value());
  ASSERT_EQ(s.uavs[0].waypoints.size(), 2u);
  EXPECT_EQ(s.uavs[0].waypoints[0].tolerance, 2.0);
  EXPECT_EQ(s.uavs[0].waypoints[1].tolerance, 1.0) << "the documented default";
  EXPECT_EQ(s.uavs[0].on_arrival, ecaso::OnArrival::kHover);

  // The echo reads back to the same airspace, and a scenario without it keeps its keys.
  const j::ScenarioParse again = j::ParseScenario(json::parse(j::Dump(j::ScenarioToJson(s))));
  ASSERT_TRUE(again.scenario);
  EXPECT_EQ(again.scenario->obstacles[0].outer, s.obstacles[0].outer);
  EXPECT_EQ(again.scenario->obstacles[0].holes, s.obstacles[0].holes);
  EXPECT_EQ(again.scenario->obstacles[1].radius, 4.0);
  EXPECT_EQ(again.scenario->obstacles[1].upper, 60.0);
  EXPECT_EQ(again.scenario->uavs[0].waypoints, s.uavs[0].waypoints);
  EXPECT_EQ(again.scenario->obstacle_epsilon, 0.001);
  EXPECT_EQ(again.scenario->uavs[0].on_arrival, ecaso::OnArrival::kHover);
  ecaso::Scenario plain;
  plain.uavs = {Uav("A", Vec2(0, 0), Vec2(10, 0))};
  const j::Document echo = j::ScenarioToJson(plain);
  EXPECT_FALSE(echo.contains("obstacles") || echo.contains("obstacle_epsilon"));
  EXPECT_FALSE(echo["uavs"][0].contains("waypoints") || echo["uavs"][0].contains("on_arrival"));
}

TEST(AirspaceJson, GeoJsonZonesBecomeObstaclesAfterTheScenariosOwn) {
  json doc = Geodetic(json::parse(R"({"type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"name": "school", "buffer": 3},
     "geometry": {"type": "Polygon", "coordinates": [[[8.5417, 47.3779], [8.5427, 47.3779], [8.5427, 47.3789], [8.5417, 47.3779]]]}},
    {"type": "Feature", "properties": null,
     "geometry": {"type": "MultiPolygon", "coordinates": [
        [[[8.5400, 47.3790], [8.5405, 47.3790], [8.5405, 47.3795, 400], [8.5400, 47.3790]]],
        [[[8.5430, 47.3790], [8.5435, 47.3790], [8.5435, 47.3795], [8.5430, 47.3790]]]]}},
    {"type": "Feature", "properties": {"name": "mast", "radius": 20}, "geometry": {"type": "Point", "coordinates": [8.5417, 47.3759]}}]})"));
  doc["obstacles"] = json::parse(R"([{"name": "kiosk", "circle": {"center": [8.5410, 47.3765], "radius": 3}}])");
  const j::ScenarioParse parse = j::ParseScenario(doc);
  ASSERT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors[0].message);
  const std::vector<Obstacle>& o = parse.scenario->obstacles;
  ASSERT_EQ(o.size(), 5u);
  std::vector<std::string> names;
  for (const Obstacle& obstacle : o) names.push_back(obstacle.name);
  EXPECT_EQ(names, (std::vector<std::string>{"kiosk", "school", "zone-1#1", "zone-1#2", "mast"}));
  EXPECT_EQ(o[1].outer.size(), 3u) << "the closed ring's last position is dropped";
  EXPECT_EQ(o[1].buffer, 3.0);
  // The school's first vertex lies 0.001 degrees north of the origin: its local position is the
  // geodesic distance due north (the plane's error is below 1e-6 relative at 111 m).
  const double north = FromOrigin(kLon, 47.3779);
  EXPECT_NEAR(o[1].outer[0].x(), 0.0, 1e-6);
  EXPECT_NEAR(o[1].outer[0].y(), north, 1e-4);
  const Vec2 corner = o[1].outer[1];
  EXPECT_NEAR(corner.norm(), FromOrigin(8.5427, 47.3779), 1e-3);
  EXPECT_EQ(o[4].shape, ObstacleShape::kCircle);
  EXPECT_EQ(o[4].radius, 20.0);
  EXPECT_NEAR(o[4].center.y(), -FromOrigin(kLon, 47.3759), 1e-3);
}

TEST(AirspaceJson, Ed269ZonesKeepTheirLimitsInMetres) {
  const j::ScenarioParse parse = j::ParseScenario(Geodetic(json::parse(R"({"title": "t", "features": [
    {"identifier": "CTR-1", "name": "tower", "restriction": "PROHIBITED",
     "geometry": [{"uomDimensions": "FT", "lowerLimit": 0, "upperLimit": 400,
                   "horizontalProjection": {"type": "Polygon", "coordinates": [[[8.5417, 47.3779], [8.5427, 47.3779], [8.5427, 47.3789]]]}},
                  {"uomDimensions": "FT", "upperLimit": 100, "horizontalProjection": {"type": "Circle", "center": [8.5417, 47.3759], "radius": 100}}]},
    {"identifier": "R-12", "geometry": [{"horizontalProjection": {"type": "Circle", "center": [8.5440, 47.3759], "radius": 25}}]}]})")));
  ASSERT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors[0].message);
  const std::vector<Obstacle>& o = parse.scenario->obstacles;
  ASSERT_EQ(o.size(), 3u);
  EXPECT_EQ(o[0].name, "tower#1");
  EXPECT_EQ(o[1].name, "tower#2");
  EXPECT_EQ(o[2].name, "R-12");
  EXPECT_DOUBLE_EQ(*o[0].upper, 121.92);  // 400 ft
  EXPECT_EQ(*o[0].lower, 0.0);
  EXPECT_DOUBLE_EQ(o[1].radius, 30.48);  // 100 ft
  EXPECT_EQ(o[2].radius, 25.0);
  EXPECT_FALSE(o[2].upper.has_value());
}

TEST(AirspaceJson, ReaderErrorsNameTheZonesPath) {
  const auto paths = [](const char* zones) { return Paths(j::ParseScenario(Geodetic(json::parse(zones)))); };
  EXPECT_EQ(paths(R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
      "geometry": {"type": "Point", "coordinates": [8.5417, 47.3759]}}]})"),
            std::vector<std::string>{"zones.features[0].properties.radius"});
  EXPECT_EQ(paths(R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
      "geometry": {"type": "GeometryCollection", "geometries": []}}]})"),
            std::vector<std::string>{"zones.features[0].geometry.type"});
  EXPECT_EQ(paths(R"({"features": [{"geometry": [{"uomDimensions": "NM",
      "horizontalProjection": {"type": "Circle", "center": [8.5417, 47.3759], "radius": 1}}]}]})"),
            std::vector<std::string>{"zones.features[0].geometry[0].uomDimensions"});
  EXPECT_EQ(paths(R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": 7},
      "geometry": {"type": "Polygon", "coordinates": [[[8.5417, 47.3779], [8.5427, 47.3779], [8.5427, 91]]]}}]})"),
            (std::vector<std::string>{"zones.features[0].properties.name", "zones.features[0].geometry.coordinates[0][2]"}));
  json local = json::parse(R"({"uavs": [{"id": "A", "start": [0, 0], "target": [10, 0]}]})");
  local["zones"] = json::parse(R"({"type": "FeatureCollection", "features": []})");
  EXPECT_EQ(Paths(j::ParseScenario(local)), std::vector<std::string>{"zones"});
  EXPECT_EQ(Paths(j::ParseScenario(local, {}, ecaso::ValidationScope::kSession)), std::vector<std::string>{"zones"});
}

TEST(AirspaceJson, EnginePathsOfZonesMapBackToTheInput) {
  // Two own obstacles, then a GeoJSON polygon with a hole and an ED-269 circle.
  const std::vector<j::ObstacleSource> sources = {
      {"zones.features[0]", "", {{".polygon", ".geometry.coordinates[0]"}, {".holes[0]", ".geometry.coordinates[1]"},
                                 {".holes", ".geometry.coordinates"}, {".name", ".properties.name"}}},
      {"zones.features[1]", ".geometry[0]", {{".circle.radius", ".geometry[0].horizontalProjection.radius"}, {".name", ".name"}}},
  };
  const auto map = [&](const std::string& text) { return j::InputPaths(text, 2, sources); };
  EXPECT_EQ(map("obstacles[1].polygon[3]"), "obstacles[1].polygon[3]") << "the scenario's own keep their paths";
  EXPECT_EQ(map("obstacles[2].polygon[3]"), "zones.features[0].geometry.coordinates[0][3]");
  EXPECT_EQ(map("obstacles[2].holes[0][1]"), "zones.features[0].geometry.coordinates[1][1]");
  EXPECT_EQ(map("obstacles[2].holes"), "zones.features[0].geometry.coordinates");
  EXPECT_EQ(map("obstacles[3].circle.radius"), "zones.features[1].geometry[0].horizontalProjection.radius");
  EXPECT_EQ(map("obstacles[3].buffer"), "zones.features[1].geometry[0].buffer") << "an unlisted suffix goes under the fallback";
  EXPECT_EQ(map("obstacles[3]"), "zones.features[1].geometry[0]");
  EXPECT_EQ(map("uavs[0].target lies inside obstacles[2] (\"school\") and obstacles[0]"),
            "uavs[0].target lies inside zones.features[0] (\"school\") and obstacles[0]");
  EXPECT_EQ(map("obstacles[2].name repeats obstacles[3].name"), "zones.features[0].properties.name repeats zones.features[1].name");
  EXPECT_EQ(map("obstacles[9].name"), "obstacles[9].name") << "out of range: unchanged";
  EXPECT_EQ(map("xobstacles[2]"), "xobstacles[2]");
  EXPECT_EQ(map("obstacles[99999999999999999999999]"), "obstacles[99999999999999999999999]");
}

ecaso::MissionResult OneIncursion() {
  ecaso::MissionResult r;
  r.name = "r";
  r.uavs.push_back({});
  r.uavs[0].id = "A";
  r.uavs[0].route_distance = 123.5;
  r.uavs[0].waypoints_passed = 1;
  r.metrics.incursions = 1;
  r.metrics.min_obstacle_clearance = -0.25;
  r.metrics.route_distance = 123.5;
  r.incursion_events.push_back({2.5, "A", "B1", Vec2(0, 111.178), -0.25});
  return r;
}

TEST(AirspaceJson, ResultsCarryTheAirspaceOnlyWhenTheScenarioHasSome) {
  const ecaso::MissionResult r = OneIncursion();
  ecaso::Scenario plain;
  plain.uavs = {Uav("A", Vec2(0, 0), Vec2(10, 0))};
  const j::Document without = j::ResultToJson(r, plain);
  EXPECT_FALSE(without.contains("incursion_events"));
  EXPECT_FALSE(without["metrics"].contains("incursions") || without["metrics"].contains("route_distance"));
  EXPECT_FALSE(without["uavs"][0].contains("waypoints_passed"));

  ecaso::Scenario routed = plain;
  routed.uavs[0].waypoints = {ecaso::Waypoint{Vec2(5, 5), 1.0}};
  const j::Document with = j::ResultToJson(r, routed);
  EXPECT_EQ(with["metrics"]["incursions"], 1);
  EXPECT_EQ(with["metrics"]["min_obstacle_clearance"], -0.25);
  EXPECT_EQ(with["metrics"]["route_distance"], 123.5);
  EXPECT_EQ(with["uavs"][0]["route_distance"], 123.5);
  EXPECT_EQ(with["uavs"][0]["waypoints_passed"], 1);
  ASSERT_EQ(with["incursion_events"].size(), 1u);
  EXPECT_EQ(with["incursion_events"][0]["obstacle"], "B1");
  EXPECT_EQ(with["incursion_events"][0]["position"].dump(), "[0.0,111.178]");

  // In a geodetic scenario, the incursion is [lon, lat] (1e-9 degrees is 0.1 mm).
  const j::GeoFrame frame{kLon, kLat};
  const j::Document geo = j::ResultToJson(r, routed, frame);
  const auto [lon, lat] = Offset(0, 111.178);
  EXPECT_NEAR(geo["incursion_events"][0]["position"][0].get<double>(), lon, 1e-9);
  EXPECT_NEAR(geo["incursion_events"][0]["position"][1].get<double>(), lat, 1e-9);
}

TEST(AirspaceJson, GeoJsonResultHasObstaclePolygonsAndIncursionPoints) {
  ecaso::Scenario s;
  s.uavs = {Uav("A", Vec2(0, 0), Vec2(10, 0))};
  Obstacle square;
  square.name = "B1";
  // Clockwise outer ring, anticlockwise hole: the writer turns both to the right-hand rule.
  square.outer = {Vec2(0, 20), Vec2(0, 40), Vec2(20, 40), Vec2(20, 20)};
  square.holes = {{Vec2(5, 25), Vec2(8, 25), Vec2(8, 28)}};
  Obstacle mast;
  mast.name = "mast";
  mast.shape = ObstacleShape::kCircle;
  mast.center = Vec2(50, -20);
  mast.radius = 4;
  s.obstacles = {square, mast};
  const j::GeoFrame frame{kLon, kLat};
  const j::Document geo = j::ResultToGeoJson(OneIncursion(), s, frame);
  std::vector<j::Document> obstacles, incursions;
  for (const j::Document& f : geo["features"]) {
    if (f["properties"]["kind"] == "obstacle") obstacles.push_back(f);
    if (f["properties"]["kind"] == "incursion") incursions.push_back(f);
  }
  ASSERT_EQ(obstacles.size(), 2u);
  ASSERT_EQ(incursions.size(), 1u);
  EXPECT_EQ(incursions[0]["properties"]["obstacle"], "B1");
  EXPECT_EQ(incursions[0]["geometry"]["type"], "Point");
  // Signed area of a [lon, lat] ring: > 0 anticlockwise.
  const auto area = [](const j::Document& ring) {
    double twice = 0.0;
    for (std::size_t i = 0; i + 1 < ring.size(); ++i)
      twice += ring[i][0].get<double>() * ring[i + 1][1].get<double>() - ring[i + 1][0].get<double>() * ring[i][1].get<double>();
    return twice / 2.0;
  };
  const j::Document& rings = obstacles[0]["geometry"]["coordinates"];
  ASSERT_EQ(rings.size(), 2u);
  EXPECT_EQ(rings[0].size(), 5u);
  EXPECT_EQ(rings[0].front(), rings[0].back());
  EXPECT_GT(area(rings[0]), 0.0);
  EXPECT_LT(area(rings[1]), 0.0);
  const j::Document& circle = obstacles[1]["geometry"]["coordinates"][0];
  ASSERT_EQ(circle.size(), 65u);
  // Every vertex of the 64-gon on the circle: its geodesic distance from the centre is 4 m.
  const auto [clon, clat] = Offset(50, -20);
  for (const j::Document& p : circle) {
    double d = 0.0;
    GeographicLib::Geodesic::WGS84().Inverse(clat, clon, p[1].get<double>(), p[0].get<double>(), d);
    EXPECT_NEAR(d, 4.0, 1e-3);
  }
}

TEST(AirspaceJson, ResultSizeCountsIncursionEvents) {
  ecaso::Scenario s;
  s.max_steps = 2000;
  s.output.trajectories = false;
  for (int k = 0; k < 10; ++k) s.uavs.push_back(Uav("U" + std::to_string(k), Vec2(10.0 * k, 0), Vec2(10.0 * k, 50)));
  const std::uint64_t without = j::EstimateResultSize(s).json_bytes;
  Obstacle o;
  o.name = std::string(200, 'n');
  o.shape = ObstacleShape::kCircle;
  o.center = Vec2(0, 1000);
  o.radius = 1;
  s.obstacles = {o};
  // At most 1000 events, each with the obstacle's 200-character name.
  EXPECT_GE(j::EstimateResultSize(s).json_bytes, without + 1000 * 200);
}

}  // namespace
