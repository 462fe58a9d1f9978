#include "controller/route_rule.h"

#include <boost/geometry.hpp>
#include <boost/iterator/function_output_iterator.hpp>
#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

RouteRule::RouteRule(double obstacle_epsilon, bool opposed_flows)
    : quantile_(boost::math::quantile(boost::math::complement(boost::math::normal(), obstacle_epsilon / kRouteRows))),
      opposed_flows_(opposed_flows) {}

void RouteRule::SetObstacles(const std::vector<Obstacle>& obstacles) {
  obstacles_ = obstacles;
  map_ = ObstacleMap(obstacles_);
  route_maps_.clear();
  corner_passes_.clear();
  corner_near_.clear();
  legs_.clear();
  free_legs_.clear();
  leg_tree_.clear();
  for (SlotRoute& s : slots_) {
    s.corner_of.clear();
    s.heading.clear();
    s.leg_of.clear();
  }
  for (std::size_t slot = 0; slot < slots_.size(); ++slot) Invalidate(static_cast<int>(slot));
}

void RouteRule::Join() { slots_.emplace_back(); }

void RouteRule::Leave(int slot) {
  SlotRoute& s = slots_[static_cast<std::size_t>(slot)];
  Release(s, s.vertex);
  slots_.erase(slots_.begin() + slot);
}

void RouteRule::Invalidate(int slot) {
  SlotRoute& s = slots_[static_cast<std::size_t>(slot)];
  s.planned = false;
  s.unreachable = false;
}

void RouteRule::Release(SlotRoute& s, std::size_t from, std::size_t to) {
  for (std::size_t v = from; v < std::min(to, s.leg_of.size()); ++v) {
    const long id = s.leg_of[v];
    if (id < 0) continue;
    leg_tree_.remove(LegEntry{legs_[static_cast<std::size_t>(id)].box, id});
    free_legs_.push_back(id);
    s.leg_of[v] = -1;
  }
  const auto passes = corner_passes_.find(s.map_key);
  for (std::size_t v = from; v < std::min(to, s.corner_of.size()); ++v) {
    if (s.corner_of[v] < 0) continue;
    if (passes != corner_passes_.end()) {
      std::vector<Vec2>& headings = passes->second[static_cast<std::size_t>(s.corner_of[v])];
      const auto it = std::find(headings.begin(), headings.end(), s.heading[v]);
      if (it != headings.end()) headings.erase(it);
    }
    s.corner_of[v] = -1;
  }
}

// The keep-out margin of GPS uncertainty (the larger) at a corner of kRouteRows rows, and then
// some: one map serves every UAV of the same radius and sigma.
long long RouteRule::KeyFor(const UavSpec& spec) const {
  return std::llround((spec.radius + quantile_ * spec.sigma + kRouteMargin) * 1000.0);
}

const RouteMap& RouteRule::MapFor(long long key) {
  std::unique_ptr<RouteMap>& map = route_maps_[key];
  if (!map) {
    map = std::make_unique<RouteMap>(obstacles_, static_cast<double>(key) / 1000.0);
    corner_passes_[key].assign(static_cast<std::size_t>(map->corner_count()), {});
    std::vector<std::vector<int>>& near = corner_near_[key];
    const int n = map->corner_count();
    near.assign(static_cast<std::size_t>(n), {});
    std::vector<int> by_x(static_cast<std::size_t>(n));
    for (int c = 0; c < n; ++c) by_x[static_cast<std::size_t>(c)] = c;
    std::sort(by_x.begin(), by_x.end(), [&](int a, int b) { return map->corner(a).x() < map->corner(b).x(); });
    for (std::size_t i = 0; i < by_x.size(); ++i)
      for (std::size_t j = i; j < by_x.size() && map->corner(by_x[j]).x() - map->corner(by_x[i]).x() <= kCornerNeighbourhood; ++j)
        if ((map->corner(by_x[i]) - map->corner(by_x[j])).norm() <= kCornerNeighbourhood) {
          near[static_cast<std::size_t>(by_x[i])].push_back(by_x[j]);
          if (j != i) near[static_cast<std::size_t>(by_x[j])].push_back(by_x[i]);
        }
    for (std::vector<int>& list : near) std::sort(list.begin(), list.end());
  }
  return *map;
}

double RouteRule::LegCost(const Vec2& p, const Vec2& q, double t_p, double t_q) const {
  namespace bg = boost::geometry;
  namespace bgi = boost::geometry::index;
  const Vec2 d = q - p;
  const double length = d.norm();
  if (leg_tree_.empty() || length <= 0.0) return 0.0;
  const Box query(Point(std::min(p.x(), q.x()) - kOpposedLegWidth, std::min(p.y(), q.y()) - kOpposedLegWidth),
                  Point(std::max(p.x(), q.x()) + kOpposedLegWidth, std::max(p.y(), q.y()) + kOpposedLegWidth));
  const bg::model::segment<Point> mine(Point(p.x(), p.y()), Point(q.x(), q.y()));
  double sum = 0.0;
  leg_tree_.query(bgi::intersects(query), boost::make_function_output_iterator([&](const LegEntry& e) {
                    const Leg& leg = legs_[static_cast<std::size_t>(e.second)];
                    if (d.dot(leg.dir) >= -0.5 * length) return;
                    if (t_p > leg.t1 + kOpposedLegSlack || t_q < leg.t0 - kOpposedLegSlack) return;
                    const bg::model::segment<Point> theirs(Point(leg.a.x(), leg.a.y()), Point(leg.b.x(), leg.b.y()));
                    if (bg::distance(mine, theirs) <= kOpposedLegWidth) sum += kOpposedLegCost;
                  }));
  return sum;
}

// Each leg of the route loads the routes planned after it, with the time its UAV is due there.
void RouteRule::LoadLegs(SlotRoute& s, double v_max) {
  s.leg_of.assign(s.route.size(), -1);
  double due = clock_;
  for (std::size_t v = 1; v < s.route.size(); ++v) {
    const Vec2& a = s.route[v - 1];
    const Vec2& b = s.route[v];
    const double length = (b - a).norm();
    if (length <= 0.0) continue;
    long id;
    if (free_legs_.empty()) {
      id = static_cast<long>(legs_.size());
      legs_.emplace_back();
    } else {
      id = free_legs_.back();
      free_legs_.pop_back();
    }
    Leg& leg = legs_[static_cast<std::size_t>(id)];
    leg = Leg{a, b, (b - a) / length,
              Box(Point(std::min(a.x(), b.x()), std::min(a.y(), b.y())), Point(std::max(a.x(), b.x()), std::max(a.y(), b.y()))),
              due, due + length / v_max};
    due = leg.t1;
    leg_tree_.insert(LegEntry{leg.box, id});
    s.leg_of[v] = id;
  }
}

int RouteRule::Apply(StepProblem& problem, const std::vector<int>& slot_of, const std::vector<ControlledUav>& uavs,
                     double tau) {
  to_plan_.clear();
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
    const RouteMap& routes = MapFor(KeyFor(spec));
    ++s.steps_since_plan;
    const bool lost = s.planned && s.vertex < s.route.size() && s.steps_since_plan >= kReplanSteps &&
                      !routes.Clear(uav.position, s.route[s.vertex]);
    if (!s.planned || lost) {
      Release(s, s.vertex);
      to_plan_.push_back(i);
    }
  }
  if (map_.empty()) return 0;
  // The farthest plan first: the flights with the least time to spare take the unloaded corners.
  std::stable_sort(to_plan_.begin(), to_plan_.end(), [&](std::size_t a, std::size_t b) {
    return (problem.uavs[a].position - problem.uavs[a].target).squaredNorm() >
           (problem.uavs[b].position - problem.uavs[b].target).squaredNorm();
  });
  const int rounds = opposed_flows_ && to_plan_.size() > 1 ? kOpposedPlanRounds : 1;
  for (int round = 0; round < rounds; ++round)
  for (const std::size_t i : to_plan_) {
    SlotRoute& s = slots_[static_cast<std::size_t>(slot_of[i])];
    if (round > 0) Release(s, s.vertex);
    const long long key = KeyFor(uavs[static_cast<std::size_t>(slot_of[i])].spec);
    const RouteMap& routes = MapFor(key);
    const PlanningUav& uav = problem.uavs[i];
    std::vector<std::vector<Vec2>>& passes = corner_passes_[key];
    const std::vector<std::vector<int>>& near = corner_near_[key];
    // Each route planned before that passes a corner near `to` costs: more when it flew the
    // other way.
    const auto cost = [&](int from, int to) {
      const Vec2 d = routes.corner(to) - (from < 0 ? uav.position : routes.corner(from));
      double sum = 0.0;
      for (const int n : near[static_cast<std::size_t>(to)])
        for (const Vec2& heading : passes[static_cast<std::size_t>(n)])
          sum += d.dot(heading) < -0.5 * d.norm() ? kOpposedLoadCost : kCornerLoadCost;
      if (opposed_flows_) {
        const Vec2 p = from < 0 ? uav.position : routes.corner(from);
        const double t_p = clock_ + (p - uav.position).norm() / uav.v_max;
        sum += LegCost(p, routes.corner(to), t_p, t_p + (routes.corner(to) - p).norm() / uav.v_max);
      }
      return sum;
    };
    std::optional<std::vector<Vec2>> route = routes.Route(uav.position, s.goal, cost, &corners_);
    s.unreachable = !route.has_value();
    s.route = route ? std::move(*route) : std::vector<Vec2>{uav.position, s.goal};
    s.vertex = 1;
    s.planned = true;
    s.steps_since_plan = 0;
    s.map_key = key;
    // Each corner the route passes loads it, with the heading it arrives in, for the routes
    // planned after this one.
    s.corner_of.assign(s.route.size(), -1);
    s.heading.assign(s.route.size(), Vec2::Zero());
    std::size_t at = 1;
    for (const int c : corners_) {
      while (at < s.route.size() && !(s.route[at] == routes.corner(c))) ++at;
      if (at == s.route.size()) break;
      const Vec2 in = s.route[at] - s.route[at - 1];
      s.corner_of[at] = c;
      s.heading[at] = in.norm() > 0.0 ? Vec2(in / in.norm()) : Vec2::Zero();
      passes[static_cast<std::size_t>(c)].push_back(s.heading[at]);
    }
    if (opposed_flows_) LoadLegs(s, uav.v_max);
  }
  clock_ += tau;
  int steered = 0;
  for (std::size_t i = 0; i < problem.uavs.size(); ++i) {
    SlotRoute& s = slots_[static_cast<std::size_t>(slot_of[i])];
    const RouteMap& routes = MapFor(s.map_key);
    PlanningUav& uav = problem.uavs[i];
    // Past a vertex within a step's reach, or one from which the next is in sight.
    const double reach = uav.v_max * tau;
    while (s.vertex + 1 < s.route.size() &&
           ((uav.position - s.route[s.vertex]).norm() <= reach || routes.Clear(uav.position, s.route[s.vertex + 1]))) {
      Release(s, s.vertex, s.vertex + 1);
      ++s.vertex;
    }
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
