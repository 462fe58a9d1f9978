// Scenario -> the scenario document, keys in the README's order, every setting explicit.
#include "json_codec.h"

namespace ecaso::json {
namespace {

Document Point(const Vec2& p) { return Document::array({Number(p.x()), Number(p.y())}); }

Document RingJson(const Ring& ring, const GeoProjection* projection) {
  Document out = Document::array();
  for (const Vec2& p : ring) out.push_back(PositionToJson(p, projection));
  return out;
}

}  // namespace

Document PositionToJson(const Vec2& p, const GeoProjection* projection) {
  return Point(projection ? projection->ToLonLat(p) : p);
}

Document PositionToJson(const Vec2& p, double z, const GeoProjection* projection) {
  Document out = PositionToJson(p, projection);
  out.push_back(Number(z));
  return out;
}

Document ObstacleToJson(const Obstacle& o, const GeoProjection* projection) {
  Document out;
  out["name"] = o.name;
  if (o.shape == ObstacleShape::kCircle) {
    out["circle"] = {{"center", PositionToJson(o.center, projection)}, {"radius", Number(o.radius)}};
  } else {
    out["polygon"] = RingJson(o.outer, projection);
    if (!o.holes.empty()) {
      Document holes = Document::array();
      for (const Ring& hole : o.holes) holes.push_back(RingJson(hole, projection));
      out["holes"] = std::move(holes);
    }
  }
  out["buffer"] = Number(o.buffer);
  if (o.lower) out["lower"] = Number(*o.lower);
  if (o.upper) out["upper"] = Number(*o.upper);
  return out;
}

Document PlannerSettingsToJson(const PlannerSettings& p, std::optional<double> step_time_limit) {
  Document out;
  out["method"] = AsString(p.method);
  out["separation"] = AsString(p.separation);
  // Only miqp has a solver to choose; other methods' documents stay as they were.
  if (p.method == PlannerMethod::kMiqp) out["miqp_solver"] = AsString(p.miqp_solver);
  out["faces"] = p.faces;
  out["uncertainty"] = AsString(p.uncertainty);
  out["chance_formula"] = AsString(p.chance_formula);
  out["margin"] = Number(p.margin);
  // Writing a resolved default into a document would pin it if the user then changes tau.
  if (step_time_limit) out["step_time_limit"] = Number(*step_time_limit);
  out["max_iterations"] = p.max_iterations;
  out["node_limit"] = p.node_limit;
  out["tree_iteration_limit"] = p.tree_iteration_limit;
  out["roundabout_deg"] = Number(p.roundabout_deg);
  out["look_ahead"] = Number(p.look_ahead);
  if (p.method == PlannerMethod::kQp) out["swap_plan"] = p.swap_plan;
  // Written only when a rule is switched off, so that the documents of the defaults stay as they were.
  if (!(p.rules == RuleSwitches{})) {
    const RuleSwitches& r = p.rules;
    out["rules"] = {{"single_fix", r.single_fix},           {"young_filter", r.young_filter},
                    {"critical_path", r.critical_path},     {"swap_look_ahead", r.swap_look_ahead},
                    {"stall_rule", r.stall_rule},           {"sides_unknown", r.sides_unknown},
                    {"no_closing_rows", r.no_closing_rows}};
    if (!r.intruder) out["rules"]["intruder"] = false;
    if (r.opposed_flows) out["rules"]["opposed_flows"] = true;
  }
  out["direction_correction"] = AsString(p.direction_correction);
  return out;
}

Document ScenarioToJson(const Scenario& s) {
  Document out;
  out["name"] = s.name;
  // A budget sets each step's epsilon: the two are exclusive in a scenario.
  if (s.risk.mission) out["risk"] = {{"mission", Number(*s.risk.mission)}};
  else out["epsilon"] = Number(s.epsilon);
  out["tau"] = Number(s.tau);
  out["seed"] = s.seed;
  out["max_steps"] = s.max_steps;
  out["arrival_tolerance"] = Number(s.arrival_tolerance);
  out["stall_steps"] = s.stall_steps;
  out["arrival_priority"] = s.arrival_priority;
  if (s.area) out["area"] = {{"min", Point(s.area->min)}, {"max", Point(s.area->max)}};
  const bool three_d = s.dimensions == 3;
  if (three_d) {
    out["dimensions"] = 3;
    if (s.altitude) out["altitude"] = {{"min", Number(s.altitude->min)}, {"max", Number(s.altitude->max)}};
    if (s.separation)
      out["separation"] = {{"horizontal", Number(s.separation->horizontal)}, {"vertical", Number(s.separation->vertical)}};
  }
  // The airspace keys only when given, so that documents without them keep their bytes.
  if (s.obstacle_epsilon) out["obstacle_epsilon"] = Number(*s.obstacle_epsilon);
  if (!s.obstacles.empty()) {
    Document obstacles = Document::array();
    for (const Obstacle& o : s.obstacles) obstacles.push_back(ObstacleToJson(o));
    out["obstacles"] = std::move(obstacles);
  }
  out["planner"] = PlannerSettingsToJson(s.planner, s.planner.step_time_limit);
  out["filter"] = {{"process_noise", Number(s.filter.process_noise)}};
  if (s.filter.intruder_process_noise != FilterSettings{}.intruder_process_noise)
    out["filter"]["intruder_process_noise"] = Number(s.filter.intruder_process_noise);
  if (s.filter.fix_monitor) out["filter"]["fix_monitor"] = true;
  if (s.filter.preflight_fixes != 1) out["filter"]["preflight_fixes"] = s.filter.preflight_fixes;
  out["output"] = {{"trajectories", s.output.trajectories}, {"diagnostics", s.output.diagnostics}};
  if (s.output.rules) out["output"]["rules"] = true;
  Document uavs = Document::array();
  for (const UavSpec& u : s.uavs) {
    Document uav;
    uav["id"] = u.id;
    uav["start"] = three_d ? PositionToJson(u.start, u.start_z, nullptr) : Point(u.start);
    if (u.has_target) uav["target"] = three_d ? PositionToJson(u.target, u.target_z, nullptr) : Point(u.target);
    uav["radius"] = Number(u.radius);
    uav["sigma"] = Number(u.sigma);
    uav["v_max"] = Number(u.v_max);
    if (three_d) {
      if (u.sigma_vertical) uav["sigma_vertical"] = Number(*u.sigma_vertical);
      uav["v_max_vertical"] = Number(u.v_max_vertical);
    }
    if (!u.waypoints.empty()) {
      Document waypoints = Document::array();
      for (const Waypoint& w : u.waypoints)
        waypoints.push_back({{"position", three_d ? PositionToJson(w.position, w.z, nullptr) : Point(w.position)},
                             {"tolerance", Number(w.tolerance)}});
      uav["waypoints"] = std::move(waypoints);
    }
    if (u.on_arrival != OnArrival::kLeave) uav["on_arrival"] = AsString(u.on_arrival);
    if (!u.cooperative) uav["cooperative"] = false;
    if (three_d && u.wind_z != 0.0) uav["wind"] = PositionToJson(u.wind, u.wind_z, nullptr);
    else if (!u.wind.isZero()) uav["wind"] = Point(u.wind);
    if (u.lost_link) uav["lost_link"] = true;
    uavs.push_back(std::move(uav));
  }
  out["uavs"] = std::move(uavs);
  return out;
}

}  // namespace ecaso::json
