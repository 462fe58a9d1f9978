// The geodetic frame: [lon, lat] in, local metres inside, [lon, lat] out. Errors are measured
// with GeographicLib's Geodesic (exact ellipsoidal distances), independent of LocalCartesian.
#include "ecaso/mission.h"
#include "geo_frame.h"
#include "json_codec.h"

#include <GeographicLib/Geodesic.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace {

using ecaso::json::GeoFrame;
using ecaso::json::GeoProjection;
using nlohmann::json;

const GeographicLib::Geodesic& Wgs84() { return GeographicLib::Geodesic::WGS84(); }

// The point `east`, `north` metres from the origin along the geodesic of that bearing.
std::array<double, 2> Offset(const GeoFrame& origin, double east, double north) {
  double lat = 0.0, lon = 0.0;
  Wgs84().Direct(origin.lat, origin.lon, std::atan2(east, north) * 180.0 / std::numbers::pi, std::hypot(east, north),
                 lat, lon);
  return {lon, lat};
}

double Geodesic(const std::array<double, 2>& a, const std::array<double, 2>& b) {
  double s12 = 0.0;
  Wgs84().Inverse(a[1], a[0], b[1], b[0], s12);
  return s12;
}

// Over a 50 km square: the round trip lands within 1e-6 m of the start, and plane distances match
// geodesic ones within 0.5 m over up to 70 km (the plane's (d/R)^2/2 shortening) and 1 mm over 10 m.
TEST(GeoFrame, RoundTripAndDistancesOverA50KmArea) {
  for (const GeoFrame origin : {GeoFrame{2.3522, 48.8566}, GeoFrame{151.2093, -33.8688}, GeoFrame{179.99, 64.0}}) {
    const GeoProjection plane(origin);
    double round_trip = 0.0, distance = 0.0, separation = 0.0;
    std::vector<std::array<double, 2>> points;
    for (int i = -5; i <= 5; ++i)
      for (int j = -5; j <= 5; ++j) {
        const auto p = Offset(origin, 5000.0 * i, 5000.0 * j);
        points.push_back(p);
        const ecaso::Vec2 local = plane.ToLocal(p[0], p[1]);
        const ecaso::Vec2 back = plane.ToLonLat(local);
        round_trip = std::max(round_trip, Geodesic(p, {back.x(), back.y()}));
        double lat = 0.0, lon = 0.0;
        Wgs84().Direct(p[1], p[0], 60.0, 10.0, lat, lon);
        separation = std::max(separation, std::abs((plane.ToLocal(lon, lat) - local).norm() - 10.0));
      }
    for (std::size_t a = 0; a < points.size(); a += 5)
      for (std::size_t b = a + 1; b < points.size(); b += 3) {
        const double plane_distance =
            (plane.ToLocal(points[a][0], points[a][1]) - plane.ToLocal(points[b][0], points[b][1])).norm();
        distance = std::max(distance, std::abs(plane_distance - Geodesic(points[a], points[b])));
      }
    EXPECT_LT(round_trip, 1e-6) << origin.lon << ", " << origin.lat;
    EXPECT_LT(distance, 0.5) << origin.lon << ", " << origin.lat;
    EXPECT_LT(separation, 1e-3) << origin.lon << ", " << origin.lat;
  }
}

json Geodetic() {
  const GeoFrame origin{8.5417, 47.3769};
  const auto a = Offset(origin, -100.0, 0.0), b = Offset(origin, 100.0, 0.0);
  return {{"frame", {{"origin", {origin.lon, origin.lat}}}},
          {"max_steps", 200},
          {"uavs", json::array({{{"id", "A"}, {"start", {a[0], a[1]}}, {"target", {b[0], b[1]}}},
                                {{"id", "B"}, {"start", {b[0], b[1]}}, {"target", {a[0], a[1]}}}})}};
}

bool Names(const ecaso::json::ScenarioParse& parse, const std::string& path, const std::string& part) {
  for (const auto& e : parse.errors)
    if (e.path == path && e.message.find(part) != std::string::npos) return true;
  return false;
}

TEST(GeoFrame, BadFramesAndPositionsNameTheirField) {
  json bad = Geodetic();
  bad["frame"]["origin"] = {200.0, 47.0};
  auto parse = ecaso::json::ParseScenario(bad);
  EXPECT_TRUE(Names(parse, "frame.origin", "lon in [-180, 180]"));
  EXPECT_EQ(parse.errors.size(), 1u) << "positions wait for a valid origin";

  bad = Geodetic();
  bad["frame"] = json::object();
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(bad), "frame.origin", "is required"));

  bad = Geodetic();
  bad["uavs"][1]["start"] = {8.5, 91.0};
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(bad), "uavs[1].start", "lat in [-90, 90]"));

  bad = Geodetic();
  const auto far = Offset({8.5417, 47.3769}, 0.0, 150000.0);
  bad["uavs"][0]["target"] = {far[0], far[1]};
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(bad), "uavs[0].target", "150 km from frame.origin"));

  // An area with a corner missing or malformed is named, not read as a box.
  bad = Geodetic();
  bad["area"] = {{"max", {9.0, 48.0}}};
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(bad), "area.min", "is required"));
  bad["area"] = {{"min", {8.0, "47"}}, {"max", {9.0, 48.0}}};
  EXPECT_TRUE(Names(ecaso::json::ParseScenario(bad), "area.min", "[lon, lat]"));
}

// The mission flies in metres: its straight distance is the geodesic one, and its paths come back
// in [lon, lat], starting where the UAVs did.
TEST(GeoFrame, MissionResultsComeBackInLonLat) {
  const json document = Geodetic();
  const auto parse = ecaso::json::ParseScenario(document);
  ASSERT_TRUE(parse.scenario) << parse.errors.front().message;
  const std::array<double, 2> a = document["uavs"][0]["start"], b = document["uavs"][0]["target"];
  EXPECT_NEAR((parse.scenario->uavs[0].target - parse.scenario->uavs[0].start).norm(), Geodesic(a, b), 1e-3);

  const ecaso::MissionResult result = ecaso::RunMission(*parse.scenario);
  const json out = json::parse(ecaso::json::Dump(ecaso::json::ResultToJson(result, *parse.scenario, parse.frame)));
  EXPECT_EQ(out["frame"]["origin"], document["frame"]["origin"]);
  const std::array<double, 2> first = out["trajectories"][0]["true"][0];
  EXPECT_LT(Geodesic(first, a), 1e-6);

  const json geo = json::parse(ecaso::json::Dump(ecaso::json::ResultToGeoJson(result, *parse.scenario, *parse.frame)));
  EXPECT_EQ(geo["type"], "FeatureCollection");
  ASSERT_EQ(geo["features"].size(), 2u + out["collisions"].size());
  EXPECT_EQ(geo["features"][1]["geometry"]["type"], "LineString");
  EXPECT_EQ(geo["features"][1]["properties"]["id"], "B");
  EXPECT_EQ(geo["features"][1]["geometry"]["coordinates"], out["trajectories"][1]["true"]);
}

}  // namespace
