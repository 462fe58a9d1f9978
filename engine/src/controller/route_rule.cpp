#include "controller/route_rule.h"

#include <boost/math/distributions/normal.hpp>

#include <cmath>

namespace ecaso::internal {

RouteRule::RouteRule(double obstacle_epsilon)
    : quantile_(boost::math::quantile(boost::math::complement(boost::math::normal(), obstacle_epsilon / kRouteRows))) {}

void RouteRule::SetObstacles(const std::vector<Obstacle>& obstacles) {
  obstacles_ = obstacles;
  map_ = ObstacleMap(obstacles_);
  route_maps_.clear();
  for (std::size_t slot = 0; slot < slots_.size(); ++slot) Invalidate(static_cast<int>(slot));
}

void RouteRule::Join() { slots_.emplace_back(); }

void RouteRule::Leave(int slot) { slots_.erase(slots_.begin() + slot); }

void RouteRule::Invalidate(int slot) {
  SlotRoute& s = slots_[static_cast<std::size_t>(slot)];
  s.planned = false;
  s.unreachable = false;
}

// The keep-out margin of GPS uncertainty (the larger) at a corner of kRouteRows rows, and then
// some: one map serves every UAV of the same radius and sigma.
const RouteMap& RouteRule::MapFor(const UavSpec& spec) {
  const double clearance = spec.radius + quantile_ * spec.sigma + kRouteMargin;
  const long long key = std::llround(clearance * 1000.0);
  std::unique_ptr<RouteMap>& map = route_maps_[key];
  if (!map) map = std::make_unique<RouteMap>(obstacles_, static_cast<double>(key) / 1000.0);
  return *map;
}

int RouteRule::Apply(StepProblem& problem, const std::vector<int>& slot_of, const std::vector<ControlledUav>& uavs,
                     double tau) {
  int steered = 0;
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) {
    const int slot = slot_of[i];
    SlotRoute& s = slots_[static_cast<std::size_t>(slot)];
    const UavSpec& spec = uavs[static_cast<std::size_t>(slot)].spec;
    PlanningUav& uav = problem.uavs[i];
    const std::size_t waypoints = spec.waypoints.size();
    while (static_cast<std::size_t>(s.next_waypoint) < waypoints &&
           (uav.position - spec.waypoints[static_cast<std::size_t>(s.next_waypoint)].position).norm() <=
               spec.waypoints[static_cast<std::size_t>(s.next_waypoint)].tolerance) {
      ++s.next_waypoint;
      s.planned = false;
    }
    const Vec2 goal = static_cast<std::size_t>(s.next_waypoint) < waypoints
                          ? spec.waypoints[static_cast<std::size_t>(s.next_waypoint)].position
                          : uav.target;
    if (s.planned && s.goal != goal) s.planned = false;
    s.goal = goal;
    uav.target = goal;
    if (map_.empty()) continue;
    const RouteMap& routes = MapFor(spec);
    ++s.steps_since_plan;
    const bool lost = s.planned && s.vertex < s.route.size() && s.steps_since_plan >= kReplanSteps &&
                      !routes.Clear(uav.position, s.route[s.vertex]);
    if (!s.planned || lost) {
      std::optional<std::vector<Vec2>> route = routes.Route(uav.position, goal);
      s.unreachable = !route.has_value();
      s.route = route ? std::move(*route) : std::vector<Vec2>{uav.position, goal};
      s.vertex = 1;
      s.planned = true;
      s.steps_since_plan = 0;
    }
    // Past a vertex within a step's reach, or one from which the next is in sight.
    const double reach = uav.v_max * tau;
    while (s.vertex + 1 < s.route.size() &&
           ((uav.position - s.route[s.vertex]).norm() <= reach || routes.Clear(uav.position, s.route[s.vertex + 1])))
      ++s.vertex;
    if (s.vertex < s.route.size()) uav.target = s.route[s.vertex];
    if (s.vertex + 1 < s.route.size()) ++steered;
  }
  return steered;
}

void RouteRule::PassAt(int slot, const UavSpec& spec, const Vec2& planned_end) {
  SlotRoute& s = slots_[static_cast<std::size_t>(slot)];
  const std::size_t next = static_cast<std::size_t>(s.next_waypoint);
  if (next < spec.waypoints.size() && (planned_end - spec.waypoints[next].position).norm() <= spec.waypoints[next].tolerance) {
    ++s.next_waypoint;
    s.planned = false;
  }
}

}  // namespace ecaso::internal
