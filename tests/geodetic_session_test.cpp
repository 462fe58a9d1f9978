// Live sessions in a geodetic frame: positions in and out are [lon, lat], the controller flies in
// the local metres GeographicLib's LocalCartesian gives (computed here, independently of the
// service's code), and zones come at create and by PATCH with their own error paths.
#include "live_session.h"

#include <GeographicLib/LocalCartesian.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace ecaso {
namespace {

using Json = nlohmann::json;

constexpr double kLon0 = 2.35, kLat0 = 48.85;

// East, north of a [lon, lat] point on the ellipsoid, m: the tangent plane at the origin.
Vec2 Local(double lon, double lat) {
  const GeographicLib::LocalCartesian plane(kLat0, kLon0, 0.0);
  double x = 0.0, y = 0.0, z = 0.0;
  plane.Forward(lat, lon, 0.0, x, y, z);
  return {x, y};
}

// [lon, lat] of a point `east`, `north` metres from the origin, to first order in d / R (the
// ellipsoid's radii of curvature at the origin): within 1 mm of the plane's point at 100 m.
Json LonLat(double east, double north) {
  const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
  const double phi = kLat0 * std::numbers::pi / 180, w = std::sqrt(1 - e2 * std::sin(phi) * std::sin(phi));
  const double n = a / w, m = a * (1 - e2) / (w * w * w);
  return {kLon0 + east / (n * std::cos(phi)) * 180 / std::numbers::pi, kLat0 + north / m * 180 / std::numbers::pi};
}

Vec2 Local(const Json& lon_lat) { return Local(lon_lat[0].get<double>(), lon_lat[1].get<double>()); }

live::Session MakeSession(const Json& document) {
  const live::SessionSpecParse parsed = live::ParseSessionSpec(document, 64);
  EXPECT_TRUE(parsed.spec) << (parsed.errors.empty() ? "" : parsed.errors[0].message);
  return live::Session("test", parsed.spec.value(), 64);
}

std::vector<std::string> Paths(const std::vector<FieldError>& errors) {
  std::vector<std::string> out;
  for (const FieldError& e : errors) out.push_back(e.path);
  return out;
}

Json LocalPoint(double lon, double lat) {
  const Vec2 p = Local(lon, lat);
  return {p.x(), p.y()};
}

Json LocalPoint(const Json& lon, const Json& lat) { return LocalPoint(lon.get<double>(), lat.get<double>()); }

TEST(GeodeticSession, FliesAsItsTwinInTheMetresGeographicLibGives) {
  // The same fleet, obstacle and zone, once in [lon, lat] and once in the metres of each point.
  const Json a_target = {2.3512, 48.8501}, b_target = {2.3499, 48.8507};
  const std::vector<Json> ring = {{2.3504, 48.8502}, {2.3507, 48.8502}, {2.3507, 48.8504}, {2.3504, 48.8504}};
  const Json mast = {2.3496, 48.8498};
  Json geo = Json::parse(R"({"planner": {"method": "qp"}, "frame": {"origin": [2.35, 48.85]}})");
  geo["uavs"] = {{{"id", "A"}, {"target", a_target}, {"sigma", 0.5}}, {{"id", "B"}, {"target", b_target}, {"sigma", 0.5}}};
  geo["obstacles"] = {{{"name", "mast"}, {"circle", {{"center", mast}, {"radius", 3}}}}};
  geo["zones"] = {{"type", "FeatureCollection"},
                  {"features", {{{"type", "Feature"}, {"properties", {{"name", "roof"}}},
                                 {"geometry", {{"type", "Polygon"}, {"coordinates", {ring}}}}}}}};
  Json metres = Json::parse(R"({"planner": {"method": "qp"}})");
  metres["uavs"] = {{{"id", "A"}, {"target", LocalPoint(a_target[0], a_target[1])}, {"sigma", 0.5}},
                    {{"id", "B"}, {"target", LocalPoint(b_target[0], b_target[1])}, {"sigma", 0.5}}};
  Json polygon = Json::array();
  for (const Json& p : ring) polygon.push_back(LocalPoint(p[0], p[1]));
  metres["obstacles"] = {{{"name", "mast"}, {"circle", {{"center", LocalPoint(mast[0], mast[1])}, {"radius", 3}}}},
                         {{"name", "roof"}, {"polygon", polygon}}};
  live::Session geodetic = MakeSession(geo);
  live::Session local = MakeSession(metres);

  std::mt19937_64 rng(91);
  std::normal_distribution<double> noise(0.0, 2e-6);  // degrees, about 0.2 m
  for (int step = 0; step < 6; ++step) {
    Json geo_fixes = Json::array(), local_fixes = Json::array();
    for (const auto& [id, lon, lat] : {std::tuple{"A", 2.3500 + 1e-4 * step, 48.8500}, std::tuple{"B", 2.3508 - 1e-4 * step, 48.8500}}) {
      const double fix_lon = lon + noise(rng), fix_lat = lat + noise(rng);
      geo_fixes.push_back({{"id", id}, {"position", {fix_lon, fix_lat}}});
      local_fixes.push_back({{"id", id}, {"position", LocalPoint(fix_lon, fix_lat)}});
    }
    const live::StepAnswer g = geodetic.Step({{"step", step}, {"fixes", geo_fixes}});
    const live::StepAnswer m = local.Step({{"step", step}, {"fixes", local_fixes}});
    ASSERT_EQ(g.outcome, live::StepOutcome::kAnswered) << (g.errors.empty() ? "" : g.errors[0].message);
    ASSERT_EQ(m.outcome, live::StepOutcome::kAnswered);
    ASSERT_EQ(g.document["uavs"].size(), m.document["uavs"].size());
    for (std::size_t k = 0; k < g.document["uavs"].size(); ++k) {
      const auto& gu = g.document["uavs"][k];
      const auto& mu = m.document["uavs"][k];
      // Velocities are m/s east-north in either frame: the same doubles.
      EXPECT_EQ(gu["velocity"].dump(), mu["velocity"].dump()) << "step " << step;
      EXPECT_EQ(gu["covariance"].dump(), mu["covariance"].dump());
      const Vec2 estimate = Local(gu["estimate"][0].get<double>(), gu["estimate"][1].get<double>());
      EXPECT_NEAR(estimate.x(), mu["estimate"][0].get<double>(), 1e-6);
      EXPECT_NEAR(estimate.y(), mu["estimate"][1].get<double>(), 1e-6);
      EXPECT_EQ(gu["escaping"], mu["escaping"]);
    }
    EXPECT_EQ(g.document["pairs"].dump(), m.document["pairs"].dump());
  }
  // The state gives targets and obstacles back in [lon, lat], the zone among them by name.
  const json::Document state = geodetic.State();
  EXPECT_EQ(state["frame"]["origin"].dump(), "[2.35,48.85]");
  EXPECT_EQ(state["zones"].dump(), R"(["roof"])");
  EXPECT_NEAR(state["uavs"][0]["target"][0].get<double>(), 2.3512, 1e-11);
  EXPECT_NEAR(state["uavs"][0]["target"][1].get<double>(), 48.8501, 1e-11);
  ASSERT_EQ(state["obstacles"].size(), 2u);
  EXPECT_EQ(state["obstacles"][1]["name"], "roof");
  for (std::size_t i = 0; i < ring.size(); ++i) {
    EXPECT_NEAR(state["obstacles"][1]["polygon"][i][0].get<double>(), ring[i][0].get<double>(), 1e-11);
    EXPECT_NEAR(state["obstacles"][1]["polygon"][i][1].get<double>(), ring[i][1].get<double>(), 1e-11);
  }
  EXPECT_NEAR(state["obstacles"][0]["circle"]["center"][0].get<double>(), 2.3496, 1e-11);
  EXPECT_EQ(state["obstacles"][0]["circle"]["radius"], 3.0);
}

// A UAV flies east along the origin's parallel; a zone patched on its way makes it go around,
// and a UAV caught inside a second one leaves it by the shortest way.
TEST(GeodeticSession, APatchedZoneInFrontOfTheFleetIsAvoidedAndOneCaughtInsideEscapes) {
  Json create = Json::parse(R"({"planner": {"method": "qp"}, "frame": {"origin": [2.35, 48.85]}})");
  create["uavs"] = {{{"id", "A"}, {"target", LonLat(80, 0)}, {"sigma", 0.2}, {"v_max", 4}},
                    {{"id", "B"}, {"target", LonLat(0, 60)}, {"sigma", 0.2}, {"v_max", 4}}};
  live::Session session = MakeSession(create);
  std::map<std::string, Vec2> truth = {{"A", {0, 0}}, {"B", {-40, 30}}};
  const Json wall = LonLat(30, 0);
  const Vec2 wall_local = Local(wall);
  Json crane;
  Vec2 crane_local = Vec2::Zero();
  double closest = 1e9;
  for (int step = 0; step < 40; ++step) {
    if (step == 2) {
      // The crane goes up 2.5 m south-west of B.
      crane = LonLat(truth["B"].x() - 2.0, truth["B"].y() - 1.5);
      crane_local = Local(crane);
      Json zones = {{"type", "FeatureCollection"}, {"features", Json::array()}};
      zones["features"].push_back({{"type", "Feature"}, {"properties", {{"name", "wall"}, {"radius", 6}}},
                                   {"geometry", {{"type", "Point"}, {"coordinates", wall}}}});
      zones["features"].push_back({{"type", "Feature"}, {"properties", {{"name", "crane"}, {"radius", 5}}},
                                   {"geometry", {{"type", "Point"}, {"coordinates", crane}}}});
      const live::PatchAnswer patch = session.Patch({{"zones", {{"add", zones}}}});
      ASSERT_TRUE(patch.errors.empty()) << patch.errors[0].message;
    }
    Json fixes = Json::array();
    for (const auto& [id, p] : truth) fixes.push_back({{"id", id}, {"position", LonLat(p.x(), p.y())}});
    const live::StepAnswer answer = session.Step({{"step", step}, {"fixes", fixes}});
    ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered) << (answer.errors.empty() ? "" : answer.errors[0].message);
    for (const auto& u : answer.document["uavs"]) {
      const std::string id = u["id"];
      const Vec2 v(u["velocity"][0].get<double>(), u["velocity"][1].get<double>());
      if (step == 2 && id == "B") {
        // Inside the crane's disc: it escapes, away from its centre.
        EXPECT_TRUE(u["escaping"].get<bool>());
        EXPECT_GT(v.dot((truth["B"] - crane_local).normalized()), 0.5 * v.norm());
      }
      if (step == 2 && id == "A") {
        EXPECT_FALSE(u["escaping"].get<bool>());
      }
      truth[id] += v;  // tau = 1 s
    }
    if (step >= 2) closest = std::min(closest, (truth["A"] - wall_local).norm());
  }
  // The straight path crosses the wall's centre; A's body (0.5 m) kept out of its 6 m disc.
  EXPECT_GT(closest, 6.5);
  EXPECT_LT((truth["A"] - Local(LonLat(80, 0))).norm(), 1.0) << "A arrives";
  EXPECT_GT((truth["B"] - crane_local).norm(), 5.5) << "B left the crane's disc";
  EXPECT_EQ(session.State()["zones"].dump(), R"(["wall","crane"])");
  // Removing a zone by name takes it away; its pieces are not obstacles to remove.
  EXPECT_EQ(Paths(session.Patch(Json::parse(R"({"obstacles": {"remove": ["wall"]}})")).errors),
            (std::vector<std::string>{"obstacles.remove[0]"}));
  EXPECT_TRUE(session.Patch(Json::parse(R"({"zones": {"remove": ["wall"]}})")).errors.empty());
  EXPECT_EQ(session.State()["zones"].dump(), R"(["crane"])");
}

TEST(GeodeticSession, BadZonesAndPositionsAreNamedByTheirOwnPaths) {
  // Zones need a frame, at create and by PATCH.
  const live::SessionSpecParse no_frame = live::ParseSessionSpec(Json::parse(R"({"uavs": [{"id": "A", "target": [10, 0]}],
      "zones": {"type": "FeatureCollection", "features": []}})"), 64);
  EXPECT_EQ(Paths(no_frame.errors), (std::vector<std::string>{"zones"}));
  const live::SessionSpecParse metres = live::ParseSessionSpec(Json::parse(R"({"uavs": [{"id": "A", "target": [10, 0]}]})"), 64);
  live::Session local("local", metres.spec.value(), 64);
  EXPECT_EQ(Paths(local.Patch(Json::parse(R"({"zones": {"add": {"type": "FeatureCollection", "features": []}}})")).errors),
            (std::vector<std::string>{"zones"}));

  // Out of range at create: a target beyond the frame's 100 km, a zone vertex past lat 90.
  const live::SessionSpecParse far = live::ParseSessionSpec(Json::parse(R"({"frame": {"origin": [2.35, 48.85]},
      "uavs": [{"id": "A", "target": [4.0, 48.85]}],
      "zones": {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": "Z"},
        "geometry": {"type": "Polygon", "coordinates": [[[2.35, 48.86], [2.36, 95], [2.36, 48.87]]]}}]}})"), 64);
  EXPECT_EQ(Paths(far.errors), (std::vector<std::string>{"uavs[0].target", "zones.features[0].geometry.coordinates[0][1]"}));

  Json create = Json::parse(R"({"frame": {"origin": [2.35, 48.85]}, "planner": {"method": "qp"}})");
  create["uavs"] = {{{"id", "A"}, {"target", LonLat(50, 0)}}};
  live::Session session = MakeSession(create);
  // A fix in metres, one past lon 180, one 120 km away.
  const live::StepAnswer bad = session.Step(Json::parse(R"({"step": 0, "fixes": [{"id": "A", "position": [200, 0]}]})"));
  EXPECT_EQ(bad.outcome, live::StepOutcome::kInvalid);
  ASSERT_EQ(Paths(bad.errors), (std::vector<std::string>{"fixes[0].position"}));
  EXPECT_NE(bad.errors[0].message.find("lon in [-180, 180]"), std::string::npos) << bad.errors[0].message;
  const live::StepAnswer away = session.Step(Json::parse(R"({"step": 0, "fixes": [{"id": "A", "position": [4.0, 48.85]}]})"));
  ASSERT_EQ(Paths(away.errors), (std::vector<std::string>{"fixes[0].position"}));
  EXPECT_NE(away.errors[0].message.find("km from frame.origin"), std::string::npos) << away.errors[0].message;

  // A bad zone in a patch, named by its path under zones.add; a zone on a target; unknown names.
  const live::PatchAnswer patch = session.Patch(Json::parse(R"({"zones": {"add": {"type": "FeatureCollection", "features": [
      {"type": "Feature", "properties": {"name": "P"}, "geometry": {"type": "Polygon", "coordinates": [[[2.3501, 48.8501], [2.3502, 48.8501], [2.3502, 91]]]}},
      {"type": "Feature", "properties": {"name": "Q"}, "geometry": {"type": "Point", "coordinates": [2.3502, 48.85]}}]},
      "remove": ["nothing"]}})"));
  EXPECT_EQ(Paths(patch.errors), (std::vector<std::string>{"zones.remove[0]", "zones.add.features[0].geometry.coordinates[0][2]",
                                                           "zones.add.features[1].properties.radius"}));
  const Json target = LonLat(50, 0);
  Json on_target = {{"zones", {{"add", {{"type", "FeatureCollection"}, {"features", Json::array()}}}}}};
  on_target["zones"]["add"]["features"].push_back({{"type", "Feature"}, {"properties", {{"name", "T"}, {"radius", 4}}},
                                                   {"geometry", {{"type", "Point"}, {"coordinates", target}}}});
  const live::PatchAnswer covered = session.Patch(on_target);
  ASSERT_FALSE(covered.errors.empty());
  EXPECT_EQ(covered.errors[0].path, "uavs[0].target");
  EXPECT_NE(covered.errors[0].message.find("inside obstacle 'T'"), std::string::npos) << covered.errors[0].message;
  EXPECT_FALSE(session.State().contains("obstacles")) << "a refused patch changes nothing";
  // A new target and a joining UAV are [lon, lat] too.
  EXPECT_EQ(Paths(session.Patch(Json::parse(R"({"targets": [{"id": "A", "target": [30, 40]}], "join": [{"id": "B", "target": [2.35, 50.0]}]})")).errors),
            (std::vector<std::string>{"join[0].target", "targets[0].target"}));
}

}  // namespace
}  // namespace ecaso
