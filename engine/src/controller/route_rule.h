// The route rule (docs/method.md, "Routes"): each UAV passes its waypoints in order, and around
// the obstacles it flies a shortest route, grown by what its keep-out rows need, instead of the
// straight line a local planner would follow into a concave obstacle.
#pragma once

#include "airspace/obstacle_map.h"
#include "airspace/route_map.h"
#include "ecaso/controller.h"

#include <map>
#include <memory>
#include <vector>

namespace ecaso::internal {

/// A route keeps kRouteMargin beyond the keep-out margin of a corner shared by kRouteRows rows,
/// so that a UAV on its route is not pushed off it by its own rows.
inline constexpr double kRouteMargin = 0.25;
inline constexpr int kRouteRows = 4;
/// A UAV that no longer sees its next route vertex plans again from where it is, at most once
/// in this many steps.
inline constexpr int kReplanSteps = 10;

class RouteRule {
 public:
  explicit RouteRule(double obstacle_epsilon);

  /// Builds the obstacle map; every route is planned again.
  void SetObstacles(const std::vector<Obstacle>& obstacles);
  const ObstacleMap& map() const { return map_; }

  void Join();
  void Leave(int slot);
  /// A new target: the slot's route is planned again.
  void Invalidate(int slot);

  /// Per UAV of `problem`: passes the waypoints its estimate has reached, sets its goal (its next
  /// waypoint, else the target the problem holds), and points it at the next vertex of its route
  /// around the obstacles. Returns the UAVs pointed at a route vertex short of their goal.
  int Apply(StepProblem& problem, const std::vector<int>& slot_of, const std::vector<ControlledUav>& uavs,
            double tau);
  /// After the step's commands: a waypoint whose tolerance the planned end is within is passed.
  void PassAt(int slot, const UavSpec& spec, const Vec2& planned_end);

  int next_waypoint(int slot) const { return slots_[static_cast<std::size_t>(slot)].next_waypoint; }
  bool unreachable(int slot) const { return slots_[static_cast<std::size_t>(slot)].unreachable; }
  /// Whether every waypoint of the slot is passed.
  bool WaypointsDone(int slot, const UavSpec& spec) const {
    return next_waypoint(slot) >= static_cast<int>(spec.waypoints.size());
  }

 private:
  struct SlotRoute {
    int next_waypoint = 0;
    std::vector<Vec2> route;  // from where it was planned to the goal
    std::size_t vertex = 1;   // the route vertex flown to
    Vec2 goal = Vec2::Zero();
    bool planned = false;
    bool unreachable = false;
    int steps_since_plan = 0;
  };
  const RouteMap& MapFor(const UavSpec& spec);

  double quantile_;
  ObstacleMap map_;
  std::map<long long, std::unique_ptr<RouteMap>> route_maps_;  // by clearance, in mm
  std::vector<Obstacle> obstacles_;
  std::vector<SlotRoute> slots_;
};

}  // namespace ecaso::internal
