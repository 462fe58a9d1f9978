// The route rule (docs/method.md, "Routes"): each UAV passes its waypoints in order, and around
// the obstacles it flies a shortest route, grown by what its keep-out rows need, instead of the
// straight line a local planner would follow into a concave obstacle.
#pragma once

#include "airspace/obstacle_map.h"
#include "airspace/route_map.h"
#include "ecaso/controller.h"

#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/point.hpp>
#include <boost/geometry/index/rtree.hpp>

#include <map>
#include <memory>
#include <utility>
#include <vector>

namespace ecaso::internal {

/// A route keeps kRouteMargin beyond the keep-out margin of a corner shared by kRouteRows rows,
/// so that a UAV on its route is not pushed off it by its own rows.
inline constexpr double kRouteMargin = 0.25;
inline constexpr int kRouteRows = 4;
/// A UAV that no longer sees its next route vertex plans again from where it is, at most once
/// in this many steps.
inline constexpr int kReplanSteps = 10;
/// Each route still to pass a corner makes the corners within kCornerNeighbourhood of it cost
/// this many metres more to the routes planned after it, so that a fleet spreads over streets and
/// alternatives a few metres longer instead of crowding one corner; kOpposedLoadCost instead when
/// the later route would arrive against it (headings more than 120 degrees apart), so that
/// opposite flows take different streets rather than meet head-on in one.
inline constexpr double kCornerLoadCost = 1.0;
inline constexpr double kOpposedLoadCost = 5.0;
/// A crossing's corners share their load: a street crossing is up to 20 m wide.
inline constexpr double kCornerNeighbourhood = 12.0;
/// The opposed_flows rule (planner.rules.opposed_flows): each leg of a route planned before that
/// runs against a later route's leg (directions more than 120 degrees apart) within
/// kOpposedLegWidth of it, while both are due there (flying at v_max, kOpposedLegSlack apart at
/// most), costs the later route kOpposedLegCost; and the routes planned in one step are planned
/// once more, each against all the others, so that the first planned follow the flows the later
/// ones formed.
inline constexpr double kOpposedLegCost = 3.0;
inline constexpr double kOpposedLegWidth = 8.0;
inline constexpr double kOpposedLegSlack = 10.0;
inline constexpr int kOpposedPlanRounds = 2;

class RouteRule {
 public:
  explicit RouteRule(double obstacle_epsilon, bool opposed_flows = false);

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
    long long map_key = 0;
    std::vector<int> corner_of;  // per route vertex, its corner in the map, -1 for none
    std::vector<Vec2> heading;   // per route vertex, the unit direction the route arrives in
    std::vector<long> leg_of;    // per route vertex, the leg in legs_ that ends there, -1 for none
  };
  long long KeyFor(const UavSpec& spec) const;
  const RouteMap& MapFor(long long key);
  /// The corners of `s`'s route vertices [from, to) no longer load their map.
  void Release(SlotRoute& s, std::size_t from, std::size_t to = static_cast<std::size_t>(-1));
  /// The opposed legs' cost of flying from p (due at t_p) to q (due at t_q).
  double LegCost(const Vec2& p, const Vec2& q, double t_p, double t_q) const;
  void LoadLegs(SlotRoute& s, double v_max);

  using Point = boost::geometry::model::point<double, 2, boost::geometry::cs::cartesian>;
  using Box = boost::geometry::model::box<Point>;
  using LegEntry = std::pair<Box, long>;
  struct Leg {
    Vec2 a = Vec2::Zero();
    Vec2 b = Vec2::Zero();
    Vec2 dir = Vec2::Zero();
    Box box;
    double t0 = 0.0;  // when its UAV is due at a and at b, flying at v_max
    double t1 = 0.0;
  };
  double clock_ = 0.0;  // the time of the step being planned
  std::vector<Leg> legs_;  // the legs still to fly, by id (opposed_flows)
  std::vector<long> free_legs_;
  boost::geometry::index::rtree<LegEntry, boost::geometry::index::rstar<16>> leg_tree_;

  double quantile_;
  bool opposed_flows_;
  ObstacleMap map_;
  std::map<long long, std::unique_ptr<RouteMap>> route_maps_;  // by clearance, in mm
  std::map<long long, std::vector<std::vector<int>>> corner_near_;    // per map and corner: the corners within kCornerNeighbourhood
  std::map<long long, std::vector<std::vector<Vec2>>> corner_passes_;  // per map and corner: the headings of the routes due there
  std::vector<Obstacle> obstacles_;
  std::vector<SlotRoute> slots_;
  std::vector<int> corners_;         // scratch: a planned route's corners
  std::vector<std::size_t> to_plan_;  // scratch: the step's UAVs whose route is planned again
};

}  // namespace ecaso::internal
