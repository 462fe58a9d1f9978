// Missions over an airspace: obstacles flown around without incursion, waypoints passed in order,
// hovering UAVs avoided, and a UAV caught inside a zone leaving it. Expected values are closed
// forms (route lengths, the shortest way out) or the test's own geometry on the true paths.
#include "ecaso/controller.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecaso {
namespace {

Scenario Base(const std::string& name) {
  Scenario s;
  s.name = name;
  s.tau = 1.0;
  s.epsilon = 0.01;
  s.max_steps = 400;
  s.output.rules = true;
  return s;
}

UavSpec Uav(const std::string& id, Vec2 start, Vec2 target, double sigma = 0.3) {
  UavSpec u;
  u.id = id;
  u.start = start;
  u.target = target;
  u.radius = 0.5;
  u.sigma = sigma;
  u.v_max = 3.0;
  return u;
}

Obstacle Polygon(const std::string& name, Ring ring, double buffer = 0.0) {
  Obstacle o;
  o.name = name;
  o.outer = std::move(ring);
  o.buffer = buffer;
  return o;
}

double PathLength(const Trajectory& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.true_pos.size(); ++i) length += (path.true_pos[i] - path.true_pos[i - 1]).norm();
  return length;
}

int Fired(const MissionResult& result, ControllerRule rule) {
  int total = 0;
  for (const StepRules& step : result.step_rules) total += step.fired[static_cast<std::size_t>(rule)];
  return total;
}

TEST(AirspaceMission, ACupOpenTowardsTheStartIsFlownAroundNotIntoItsPocket) {
  // A U whose pocket faces the start: the straight line and every greedy step lead into it.
  Scenario s = Base("cup");
  s.obstacles.push_back(Polygon("cup", {{0, -20}, {6, -20}, {6, 20}, {0, 20}, {0, 16}, {4, 16}, {4, -16}, {0, -16}}, 1.0));
  s.uavs.push_back(Uav("u0", Vec2(-15, 0), Vec2(25, 0)));
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult result = RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted) << AsString(result.status) << " after " << result.steps;
  EXPECT_EQ(result.metrics.incursions, 0);
  ASSERT_TRUE(result.metrics.min_obstacle_clearance.has_value());
  EXPECT_GE(*result.metrics.min_obstacle_clearance, 0.0);
  EXPECT_GT(Fired(result, ControllerRule::kRoute), 0);
  EXPECT_GT(Fired(result, ControllerRule::kKeepOut), 0);
  // Round the cup's end at (6, +-21) grown by the body: at least the two straight legs to it.
  const double around = std::hypot(21.0, 21.5) + std::hypot(19.0, 21.5);
  ASSERT_TRUE(result.uavs[0].route_distance.has_value());
  EXPECT_GE(*result.uavs[0].route_distance, around - 1.0);
  // No flight that keeps out of the grown cup is shorter than the shortest route around it.
  EXPECT_GE(PathLength(result.trajectories[0]), *result.uavs[0].route_distance - result.uavs[0].final_error - 1e-6);
  EXPECT_LE(result.mission_time, 1.3 * *result.uavs[0].route_distance / 3.0 + 3.0);
}

TEST(AirspaceMission, ASecondUavTakesTheOtherSideOfABlockItsLeaderRoutesRound) {
  // Both UAVs' shortest routes pass over the square, the second's by well under a metre
  // (2 (hypot(20 - H, H + 0.2) - hypot(20 - H, H - 0.2)) with H about 6.6 m): the corners the
  // first (the farther flight, planned first) loads send the second under it, so the two do not
  // meet at one corner.
  Scenario s = Base("spread");
  s.obstacles.push_back(Polygon("sq", {{-5, -5}, {5, -5}, {5, 5}, {-5, 5}}));
  s.uavs.push_back(Uav("a", Vec2(-24, 2), Vec2(24, 2)));
  s.uavs.push_back(Uav("b", Vec2(-20, 0.2), Vec2(20, 0.2)));
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult result = RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted) << AsString(result.status);
  EXPECT_EQ(result.metrics.incursions, 0);
  EXPECT_EQ(result.metrics.collisions, 0);
  const auto lowest = [](const Trajectory& path) {
    double y = std::numeric_limits<double>::infinity();
    for (const Vec2& p : path.true_pos) y = std::min(y, p.y());
    return y;
  };
  const auto highest = [](const Trajectory& path) {
    double y = -std::numeric_limits<double>::infinity();
    for (const Vec2& p : path.true_pos) y = std::max(y, p.y());
    return y;
  };
  EXPECT_GT(highest(result.trajectories[0]), 5.5);
  EXPECT_GT(lowest(result.trajectories[0]), -1.0);
  EXPECT_LT(lowest(result.trajectories[1]), -5.5);
  EXPECT_LT(highest(result.trajectories[1]), 1.5);
}

TEST(AirspaceMission, AUavFlyingAgainstAnotherRoutesRoundTheOtherSide) {
  // b's route over the square is 2 (hypot(20 - H, H + 2.3) - hypot(20 - H, H - 2.3)) = 4.0 m
  // shorter than under it (H = 5 + 0.5 + Phi^-1(1 - 0.01/4) 0.3 + 0.25): more than the 2 m the
  // two top corners cost it when a (planned first) passes them the same way, less than the 10 m
  // they cost it when a passes them the other way.
  const double h = 5.0 + 0.5 + 2.807 * 0.3 + 0.25;
  const double gap = 2.0 * (std::hypot(20.0 - h, h + 2.3) - std::hypot(20.0 - h, h - 2.3));
  ASSERT_GT(gap, 2.0 * 1.0 + 0.5);
  ASSERT_LT(gap, 2.0 * 5.0 - 0.5);
  for (const bool against : {false, true}) {
    Scenario s = Base(against ? "against" : "along");
    s.obstacles.push_back(Polygon("sq", {{-5, -5}, {5, -5}, {5, 5}, {-5, 5}}));
    s.uavs.push_back(Uav("a", Vec2(-24, 2.3), Vec2(24, 2.3)));
    s.uavs.push_back(against ? Uav("b", Vec2(20, 2.3), Vec2(-20, 2.3)) : Uav("b", Vec2(-20, 2.3), Vec2(20, 2.3)));
    ASSERT_TRUE(Validate(s).empty());
    const MissionResult result = RunMission(s);
    EXPECT_EQ(result.status, MissionStatus::kCompleted) << AsString(result.status);
    EXPECT_EQ(result.metrics.incursions, 0);
    EXPECT_EQ(result.metrics.collisions, 0);
    double lowest_a = 0.0, lowest_b = 0.0;
    for (const Vec2& p : result.trajectories[0].true_pos) lowest_a = std::min(lowest_a, p.y());
    for (const Vec2& p : result.trajectories[1].true_pos) lowest_b = std::min(lowest_b, p.y());
    EXPECT_GT(lowest_a, -1.0) << against;
    if (against) EXPECT_LT(lowest_b, -5.5);
    else EXPECT_GT(lowest_b, -1.0);
  }
}

TEST(AirspaceMission, WaypointsArePassedInOrderAndMakeTheBaseline) {
  Scenario s = Base("waypoints");
  UavSpec u = Uav("u0", Vec2(0, 0), Vec2(40, 0), 0.05);
  u.waypoints = {{Vec2(10, 15), 1.0}, {Vec2(30, -15), 1.0}};
  s.uavs.push_back(u);
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult result = RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.uavs[0].waypoints_passed, 2);
  const double baseline = std::hypot(10.0, 15.0) + std::hypot(20.0, 30.0) + std::hypot(10.0, 15.0);
  ASSERT_TRUE(result.uavs[0].route_distance.has_value());
  EXPECT_NEAR(*result.uavs[0].route_distance, baseline, 1e-9);
  EXPECT_NEAR(result.uavs[0].extra_distance, PathLength(result.trajectories[0]) - baseline, 1e-9);
  // The true path comes within the tolerance (and the estimate's error) of each, in order.
  std::size_t passed_first = 0, passed_second = 0;
  const std::vector<Vec2>& truth = result.trajectories[0].true_pos;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!passed_first && (truth[i] - u.waypoints[0].position).norm() <= 1.3) passed_first = i;
    if (!passed_second && (truth[i] - u.waypoints[1].position).norm() <= 1.3) passed_second = i;
  }
  EXPECT_GT(passed_first, 0u);
  EXPECT_GT(passed_second, passed_first);
}

TEST(AirspaceMission, AHoveringUavStaysAtItsTargetAndIsAvoided) {
  Scenario s = Base("hover");
  UavSpec a = Uav("holder", Vec2(20, -10), Vec2(20, 0));
  a.on_arrival = OnArrival::kHover;
  s.uavs.push_back(a);
  // Crosses a's pad well after a has settled on it.
  s.uavs.push_back(Uav("crosser", Vec2(-40, 0), Vec2(60, 0)));
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult result = RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_TRUE(result.uavs[0].arrived);
  // The holder is still in the air at the end, near its pad, while the crosser went round it.
  const Trajectory& holder = result.trajectories[0];
  EXPECT_EQ(holder.t.back(), result.trajectories[1].t.back());
  EXPECT_LE((holder.true_pos.back() - a.target).norm(), 3.0);
  EXPECT_GT(result.metrics.min_separation, 1.0);
}

TEST(AirspaceMission, AFormationChangeMayKeepAUavOnItsOwnStart) {
  Scenario s = Base("formation");
  UavSpec still = Uav("still", Vec2(0, 0), Vec2(0, 0));
  still.on_arrival = OnArrival::kHover;
  s.uavs.push_back(still);
  s.uavs.push_back(Uav("mover", Vec2(10, 0), Vec2(10, 20)));
  EXPECT_TRUE(Validate(s).empty());
  const MissionResult result = RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_TRUE(result.uavs[0].arrived);
}

TEST(AirspaceMission, AUavCaughtInsideANewZoneLeavesItByTheShortestWay) {
  ControllerSettings settings;
  settings.tau = 1.0;
  UavSpec u = Uav("u0", Vec2(2, 5), Vec2(50, 5));
  Controller controller(settings, {u});
  controller.Step({Vec2(2, 5)});
  // A 10 m square appears around it: its nearest way out is west, across the edge x = 0.
  controller.SetObstacles({Polygon("tfr", {{0, 0}, {10, 0}, {10, 10}, {0, 10}})});
  const StepReport& report = controller.Step({Vec2(2, 5)});
  ASSERT_EQ(report.commands.size(), 1u);
  EXPECT_TRUE(report.commands[0].escaping);
  const Vec2 v = report.commands[0].velocity;
  ASSERT_GT(v.norm(), 0.0);
  EXPECT_GT(-v.x() / v.norm(), 0.99);
  EXPECT_EQ(report.rules_fired[static_cast<std::size_t>(ControllerRule::kEscape)], 1);
}

TEST(AirspaceMission, AFleetAmongManyBlocksNeitherCollidesNorEntersOne) {
  Scenario s = Base("blocks");
  s.max_steps = 600;
  // A 5 x 5 grid of 16 m blocks with 24 m streets.
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const double x = -100.0 + 40.0 * i + 12.0, y = -100.0 + 40.0 * j + 12.0;
      s.obstacles.push_back(Polygon("b" + std::to_string(5 * i + j), {{x, y}, {x + 16, y}, {x + 16, y + 16}, {x, y + 16}}, 1.0));
    }
  // Twelve UAVs along the streets' crossings, each to the opposite side.
  for (int k = 0; k < 12; ++k) {
    const double street = -100.0 + 40.0 * (k % 6) + 6.0;
    if (k < 6) s.uavs.push_back(Uav("v" + std::to_string(k), Vec2(street, -110), Vec2(street + 40.0 * ((k % 3) - 1), 110)));
    else s.uavs.push_back(Uav("h" + std::to_string(k), Vec2(-110, street), Vec2(110, street + 40.0 * ((k % 3) - 1))));
  }
  ASSERT_TRUE(Validate(s).empty());
  const MissionResult result = RunMission(s);
  EXPECT_EQ(result.status, MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_EQ(result.metrics.incursions, 0);
  for (std::size_t k = 0; k < s.uavs.size(); ++k)
    EXPECT_GE(PathLength(result.trajectories[k]), *result.uavs[k].route_distance - result.uavs[k].final_error - 1e-6)
        << s.uavs[k].id;
}

// RVO2's Blocks layout: four 30 m blocks (1 m buffer) around a 20 m crossing, a 5x5 group of
// UAVs 10 m apart at each corner, each bound for its mirror point, so that two pairs of
// opposite flows meet in the crossing.
Scenario BlocksCrossing(bool opposed_flows) {
  Scenario s = Base("blocks");
  s.tau = 0.25;
  s.max_steps = 4000;
  s.output.rules = false;
  s.planner.rules.opposed_flows = opposed_flows;
  for (const Vec2& c : {Vec2(25, 25), Vec2(-25, 25), Vec2(-25, -25), Vec2(25, -25)})
    s.obstacles.push_back(Polygon("B" + std::to_string(s.obstacles.size()), {c + Vec2(-15, -15), c + Vec2(15, -15), c + Vec2(15, 15), c + Vec2(-15, 15)}, 1.0));
  for (const Vec2& side : {Vec2(1, 1), Vec2(-1, 1), Vec2(-1, -1), Vec2(1, -1)})
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) {
        const Vec2 start(side.x() * (55 + 10 * i), side.y() * (55 + 10 * j));
        UavSpec u = Uav("U" + std::to_string(s.uavs.size()), start, -start, 1.0);
        u.v_max = 2.0;
        s.uavs.push_back(u);
      }
  return s;
}

TEST(AirspaceMission, TheOpposedFlowsRuleLandsOppositeFlowsThroughOneCrossingOnTime) {
  // The longest route, from a far corner (95, 95) to (-95, -95), around blocks grown by the body
  // and buffer (1.5 m): down the east street's mouth (41.5, 8.5), past the south-east block's
  // inner corner (8.5, -8.5) and out by the south street's (-8.5, -41.5).
  const double longest = 2.0 * (Vec2(95, 95) - Vec2(41.5, 8.5)).norm() + 2.0 * (Vec2(41.5, 8.5) - Vec2(8.5, -8.5)).norm();
  const double bound = std::ceil(longest / (2.0 * 0.25)) * 0.25;
  double ratio[2] = {0.0, 0.0};
  for (const bool on : {false, true}) {
    const Scenario s = BlocksCrossing(on);
    ASSERT_TRUE(Validate(s).empty());
    const MissionResult result = RunMission(s);
    ASSERT_EQ(result.status, MissionStatus::kCompleted) << "opposed_flows " << on;
    EXPECT_EQ(result.metrics.collisions, 0) << "opposed_flows " << on;
    EXPECT_EQ(result.metrics.incursions, 0) << "opposed_flows " << on;
    ratio[on] = result.mission_time / bound;
  }
  // Without it, opposite flows meet head-on at the crossing's and the blocks' outer corners.
  EXPECT_GT(ratio[0], 1.15);
  EXPECT_LE(ratio[1], 1.15);
}

}  // namespace
}  // namespace ecaso
