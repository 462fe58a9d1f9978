// Validate's obstacle and waypoint checks: each error at its JSON path, and a UAV point inside an
// obstacle named with the UAV and the obstacle.
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace {

using ecaso::FieldError;
using ecaso::Obstacle;
using ecaso::ObstacleShape;
using ecaso::Scenario;
using ecaso::ValidationLimits;
using ecaso::ValidationScope;
using ecaso::Vec2;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Scenario Base() {
  Scenario s;
  ecaso::UavSpec u;
  u.id = "u0";
  u.start = Vec2(-10, 0);
  u.target = Vec2(80, 0);
  s.uavs.push_back(u);
  return s;
}

Obstacle Square(const std::string& name, double x0, double y0, double side) {
  Obstacle o;
  o.name = name;
  o.outer = {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
  return o;
}

Obstacle Circle(const std::string& name, Vec2 c, double r) {
  Obstacle o;
  o.name = name;
  o.shape = ObstacleShape::kCircle;
  o.center = c;
  o.radius = r;
  return o;
}

std::vector<std::string> Paths(const std::vector<FieldError>& errors) {
  std::vector<std::string> out;
  for (const FieldError& e : errors) out.push_back(e.path);
  return out;
}

// The one error the scenario has, at `path`; its message.
std::string OnlyError(const Scenario& s, const std::string& path, const ValidationLimits& limits = {},
                      ValidationScope scope = ValidationScope::kMission) {
  const std::vector<FieldError> errors = ecaso::Validate(s, limits, {}, scope);
  EXPECT_EQ(Paths(errors), std::vector<std::string>{path});
  return errors.empty() ? "" : errors.front().message;
}

TEST(ObstacleValidation, ValidObstaclesAndWaypointsPass) {
  Scenario s = Base();
  Obstacle holed = Square("B1", 20, -30, 20);
  holed.holes = {{{25, -25}, {25, -20}, {30, -20}}};  // either orientation
  holed.buffer = 2;
  holed.lower = 0;
  holed.upper = 120;
  s.obstacles = {holed, Circle("mast", Vec2(50, 20), 4)};
  s.obstacle_epsilon = 0.001;
  s.uavs[0].waypoints = {{Vec2(30, 20), 2.0}};
  EXPECT_TRUE(ecaso::Validate(s).empty());
}

TEST(ObstacleValidation, HoverMayTargetItsStartLeaveMayNot) {
  Scenario s = Base();
  s.uavs[0].target = s.uavs[0].start;
  EXPECT_EQ(Paths(ecaso::Validate(s)), std::vector<std::string>{"uavs[0].target"});
  s.uavs[0].on_arrival = ecaso::OnArrival::kHover;
  EXPECT_TRUE(ecaso::Validate(s).empty());
}

TEST(ObstacleValidation, NamesNonEmptyAndUnique) {
  Scenario s = Base();
  s.obstacles = {Square("", 0, 10, 5)};
  EXPECT_NE(OnlyError(s, "obstacles[0].name").find("non-empty"), std::string::npos);
  s.obstacles = {Square("B", 0, 10, 5), Circle("C", Vec2(0, 40), 1), Circle("B", Vec2(0, 50), 1)};
  EXPECT_NE(OnlyError(s, "obstacles[2].name").find("unique"), std::string::npos);
}

TEST(ObstacleValidation, RingVertexCountDistinctAndCap) {
  Scenario s = Base();
  Obstacle o = Square("B", 0, 10, 5);
  o.outer = {{0, 10}, {5, 10}, {0, 10}, {5, 10}};
  s.obstacles = {o};
  EXPECT_NE(OnlyError(s, "obstacles[0].polygon").find("3 distinct"), std::string::npos);
  o.outer.clear();
  for (int i = 0; i <= ecaso::kMaxRingVertices; ++i) {
    const double a = 2 * std::numbers::pi * i / (ecaso::kMaxRingVertices + 1);
    o.outer.emplace_back(10 * std::cos(a), 30 + 10 * std::sin(a));
  }
  s.obstacles = {o};
  EXPECT_NE(OnlyError(s, "obstacles[0].polygon").find("at most"), std::string::npos);
}

TEST(ObstacleValidation, CoordinatesFiniteAndBounded) {
  Scenario s = Base();
  Obstacle o = Square("B", 0, 10, 5);
  o.outer[1].x() = kNaN;
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].polygon[1][0]");
  o = Square("B", 0, 10, 5);
  o.holes = {{{1, 11}, {2, 11}, {2, 2e7}}};
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].holes[0][2][1]");
}

TEST(ObstacleValidation, SelfIntersectingRingNamesBoostsReason) {
  Scenario s = Base();
  Obstacle bowtie = Square("B", 0, 10, 5);
  bowtie.outer = {{0, 10}, {5, 15}, {5, 10}, {0, 15}};
  s.obstacles = {bowtie};
  const std::string message = OnlyError(s, "obstacles[0].polygon");
  EXPECT_NE(message.find("self-intersect"), std::string::npos) << message;
}

TEST(ObstacleValidation, CollinearRingHasNoArea) {
  Scenario s = Base();
  Obstacle flat = Square("B", 0, 10, 5);
  flat.outer = {{0, 10}, {5, 10}, {10, 10}};
  s.obstacles = {flat};
  EXPECT_NE(OnlyError(s, "obstacles[0].polygon").find("non-zero area"), std::string::npos);
}

TEST(ObstacleValidation, HolesInsideOuterAndNotCrossing) {
  Scenario s = Base();
  Obstacle o = Square("B", 0, 10, 10);
  o.holes = {{{2, 12}, {4, 12}, {4, 14}}, {{30, 30}, {31, 30}, {31, 31}}};  // the second outside
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].holes[1]");
  o.holes = {{{5, 12}, {15, 12}, {15, 14}}};  // crosses the outer ring
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].holes[0]");
  o.holes = {{{2, 12}, {6, 12}, {6, 16}, {2, 16}}, {{4, 14}, {8, 14}, {8, 18}, {4, 18}}};  // cross each other
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].holes");
}

TEST(ObstacleValidation, CircleRadiusAndCentre) {
  Scenario s = Base();
  for (double r : {0.0, -1.0, 2e6, kNaN}) {
    s.obstacles = {Circle("C", Vec2(0, 40), r)};
    OnlyError(s, "obstacles[0].circle.radius");
  }
  s.obstacles = {Circle("C", Vec2(kNaN, 40), 1)};
  OnlyError(s, "obstacles[0].circle.center[0]");
}

TEST(ObstacleValidation, BufferAndVerticalLimits) {
  Scenario s = Base();
  for (double b : {-1.0, 2e6, kNaN}) {
    Obstacle o = Square("B", 0, 10, 5);
    o.buffer = b;
    s.obstacles = {o};
    OnlyError(s, "obstacles[0].buffer");
  }
  Obstacle o = Square("B", 0, 10, 5);
  o.lower = kNaN;
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].lower");
  o.lower = 100;
  o.upper = 100;
  s.obstacles = {o};
  OnlyError(s, "obstacles[0].upper");
  o.upper = 120;
  s.obstacles = {o};
  EXPECT_TRUE(ecaso::Validate(s).empty());
}

TEST(ObstacleValidation, ObstacleEpsilonLikeEpsilon) {
  Scenario s = Base();
  for (double e : {0.0, 1.0, 1e-13, kNaN}) {
    s.obstacle_epsilon = e;
    OnlyError(s, "obstacle_epsilon");
  }
}

TEST(ObstacleValidation, CapsOnObstaclesAndVertices) {
  Scenario s = Base();
  Obstacle holed = Square("B", 0, 10, 10);
  holed.holes = {{{2, 12}, {4, 12}, {4, 14}, {2, 14}}};
  s.obstacles = {holed, Circle("C", Vec2(0, 40), 1)};
  ValidationLimits limits;
  limits.max_obstacles = 1;
  EXPECT_NE(OnlyError(s, "obstacles", limits).find("at most 1 obstacles"), std::string::npos);
  limits = {};
  limits.max_obstacle_vertices = 7;  // 4 + 4 over both rings
  EXPECT_NE(OnlyError(s, "obstacles", limits).find("(got 8)"), std::string::npos);
  limits.max_obstacle_vertices = 8;
  EXPECT_TRUE(ecaso::Validate(s, limits).empty());
}

TEST(ObstacleValidation, Waypoints) {
  Scenario s = Base();
  s.uavs[0].waypoints.assign(ecaso::kMaxWaypoints + 1, {Vec2(30, 20), 1.0});
  OnlyError(s, "uavs[0].waypoints");
  s.uavs[0].waypoints = {{Vec2(30, 20), 1.0}, {Vec2(kNaN, 20), 1.0}};
  OnlyError(s, "uavs[0].waypoints[1].position[0]");
  s.uavs[0].waypoints = {{Vec2(30, 2e7), 1.0}};
  OnlyError(s, "uavs[0].waypoints[0].position[1]");
  for (double t : {0.0, -1.0, 2e6, kNaN}) {
    s.uavs[0].waypoints = {{Vec2(30, 20), t}};
    OnlyError(s, "uavs[0].waypoints[0].tolerance");
  }
  s.area = ecaso::Area{Vec2(-100, -100), Vec2(100, 100)};
  s.uavs[0].waypoints = {{Vec2(30, 200), 1.0}};
  OnlyError(s, "uavs[0].waypoints[0].position");
}

TEST(ObstacleValidation, PointsInsideAnObstacleNameTheUavAndTheObstacle) {
  Scenario s = Base();
  Obstacle b7 = Square("B7", 70, -5, 10);  // the target (80, 0) on its edge
  b7.buffer = 2;
  s.obstacles = {Circle("mast", Vec2(0, 40), 1), b7};
  std::string message = OnlyError(s, "uavs[0].target");
  EXPECT_NE(message.find("'u0'"), std::string::npos) << message;
  EXPECT_NE(message.find("'B7'"), std::string::npos) << message;
  EXPECT_NE(message.find("2 m buffer"), std::string::npos) << message;
  EXPECT_NE(message.find("0.5 m radius"), std::string::npos) << message;

  // Outside the square by 2.4 m: inside buffer + radius (2.5 m); by 2.6 m clear.
  s.obstacles[1] = Square("B7", 82.4, -5, 10);
  s.obstacles[1].buffer = 2;
  OnlyError(s, "uavs[0].target");
  s.obstacles[1] = Square("B7", 82.6, -5, 10);
  s.obstacles[1].buffer = 2;
  EXPECT_TRUE(ecaso::Validate(s).empty());

  // A start inside a circle: a mission's error, not a session's (its starts are not true ones).
  s.obstacles = {Circle("mast", Vec2(-10, 0.5), 1)};
  message = OnlyError(s, "uavs[0].start");
  EXPECT_NE(message.find("'mast'"), std::string::npos) << message;
  EXPECT_TRUE(ecaso::Validate(s, {}, {}, ValidationScope::kSession).empty());

  // A waypoint inside; the same point in a hole of the obstacle is free.
  Obstacle holed = Square("H", 20, 10, 20);
  s.obstacles = {holed};
  s.uavs[0].waypoints = {{Vec2(30, 20), 1.0}};
  message = OnlyError(s, "uavs[0].waypoints[0].position", {}, ValidationScope::kSession);
  EXPECT_NE(message.find("'H'"), std::string::npos) << message;
  s.obstacles[0].holes = {{{25, 15}, {35, 15}, {35, 25}, {25, 25}}};
  // Not inside: the hole is free, though enclosed, so the only error is that it cannot be reached.
  message = OnlyError(s, "uavs[0].waypoints[0].position");
  EXPECT_EQ(message.find("inside"), std::string::npos) << message;
  EXPECT_NE(message.find("encloses"), std::string::npos) << message;
}

TEST(ObstacleValidation, AnInvalidObstacleIsNotUsedForTheInsideChecks) {
  Scenario s = Base();
  Obstacle bad = Square("B7", 70, -5, 20);
  bad.buffer = -1;
  s.obstacles = {bad};
  OnlyError(s, "obstacles[0].buffer");
}

}  // namespace
