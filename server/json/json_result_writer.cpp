// MissionResult -> the result document, keys in documented order.
#include "json_codec.h"

#include "ecaso/paper_variants.h"

#include <cmath>
#include <numbers>

namespace ecaso::json {
namespace {

Document Point(const Vec2& p) { return Document::array({Number(p.x()), Number(p.y())}); }

// A position in the scenario's own frame: [lon, lat] when it gave one, else metres.
Document Position(const Vec2& p, const GeoProjection* projection) { return PositionToJson(p, projection); }

Document Points(const std::vector<Vec2>& points, const GeoProjection* projection = nullptr) {
  Document out = Document::array();
  for (const Vec2& p : points) out.push_back(Position(p, projection));
  return out;
}

// A trajectory's positions; with altitudes (3D: as many as positions) each gets its third number.
Document Points3(const std::vector<Vec2>& points, const std::vector<double>& z, const GeoProjection* projection) {
  if (z.size() != points.size()) return Points(points, projection);
  Document out = Document::array();
  for (std::size_t i = 0; i < points.size(); ++i) out.push_back(PositionToJson(points[i], z[i], projection));
  return out;
}

Document Optional(const std::optional<double>& value) { return value ? Number(*value) : Document(nullptr); }

Document SolverJson(const SolverStats& s) {
  Document out;
  out["method"] = AsString(s.method);
  out["solves"] = s.solves;
  out["failures"] = s.failures;
  Document counts = Document::object();
  for (int status = 0; status < kSolveStatusCount; ++status)
    counts[AsString(static_cast<SolveStatus>(status))] = s.status_counts[static_cast<std::size_t>(status)];
  out["status_counts"] = counts;
  out["budget_hits"] = s.budget_hits;
  out["wall_clock_hits"] = s.wall_clock_hits;
  out["max_gap"] = Number(s.max_gap);
  out["nodes"] = s.nodes;
  out["iterations"] = s.iterations;
  out["total_ms"] = Number(s.total_ms);
  out["p50_ms"] = Number(s.p50_ms);
  out["max_ms"] = Number(s.max_ms);
  return out;
}

// The airspace's result fields are written only for a scenario that has some, so that the results
// of the others keep their bytes.
bool HasAirspace(const Scenario& s) {
  if (!s.obstacles.empty()) return true;
  for (const UavSpec& u : s.uavs)
    if (u.cooperative && !u.waypoints.empty()) return true;
  return false;
}

Document MetricsJson(const Metrics& m, bool airspace) {
  Document out;
  out["collisions"] = m.collisions;
  out["min_separation"] = Number(m.min_separation);
  out["min_clearance"] = Number(m.min_clearance);
  out["extra_distance"] = Number(m.extra_distance);
  out["straight_distance"] = Number(m.straight_distance);
  if (airspace) {
    out["incursions"] = m.incursions;
    out["min_obstacle_clearance"] = Optional(m.min_obstacle_clearance);
    out["route_distance"] = Optional(m.route_distance);
  }
  // Only with non-cooperative UAVs, so that the results of the others keep their bytes.
  if (m.intruder_collisions) {
    out["intruder_collisions"] = *m.intruder_collisions;
    out["min_intruder_separation"] = Optional(m.min_intruder_separation);
  }
  if (m.flagged_steps) out["flagged_steps"] = *m.flagged_steps;
  out["chance_violations"] = m.chance_violations;
  out["safety_distance"] = Optional(m.safety_distance);
  const RiskLedgerMetrics& r = m.risk;
  out["risk"] = {{"total", Number(r.total)},
                 {"pairs", Number(r.pairs)},
                 {"obstacles", Number(r.obstacles)},
                 {"intruders", Number(r.intruders)},
                 {"beyond_range", Number(r.beyond_range)},
                 {"worst_step", Number(r.worst_step)},
                 {"worst_step_t", Number(r.worst_step_t)},
                 {"over_epsilon", r.over_epsilon},
                 {"first_over_epsilon", Optional(r.first_over_epsilon)}};
  // Only with a mission budget, so that the results of the others keep their bytes.
  if (r.budget) {
    const RiskBudgetMetrics& b = *r.budget;
    Document steps = Document::array();
    for (const BudgetStepNotKept& step : b.steps_not_kept)
      steps.push_back({{"t", Number(step.t)}, {"reason", AsString(step.reason)}, {"spent", Number(step.spent)},
                       {"share", Number(step.share)}, {"limit", Number(step.limit)}});
    out["risk"]["budget"] = {{"mission", Number(b.mission)},
                             {"kept", b.kept},
                             {"remaining", Number(b.remaining)},
                             {"overrun", Number(b.overrun)},
                             {"least_step_epsilon", Optional(std::isfinite(b.least_step_epsilon) ? std::optional<double>(b.least_step_epsilon) : std::nullopt)},
                             {"greatest_step_epsilon", Number(b.greatest_step_epsilon)},
                             {"replans", b.replans},
                             {"borrowed", b.borrowed},
                             {"not_kept", b.not_kept},
                             {"steps_not_kept", std::move(steps)}};
  }
  if (m.l1_worst_shortfall) out["paper_l1_worst_shortfall"] = Number(*m.l1_worst_shortfall);
  out["solver"] = SolverJson(m.solver);
  out["estimation_rmse"] = {{"gps", Number(m.estimation_rmse.gps)}, {"filter", Number(m.estimation_rmse.filter)}};
  if (m.estimation_rmse_vertical)
    out["estimation_rmse_vertical"] = {{"gps", Number(m.estimation_rmse_vertical->gps)},
                                       {"filter", Number(m.estimation_rmse_vertical->filter)}};
  return out;
}

Document UavJson(const UavOutcome& u, bool airspace) {
  Document out;
  out["id"] = u.id;
  out["arrived"] = u.arrived;
  out["arrival_time"] = Optional(u.arrival_time);
  out["path_length"] = Number(u.path_length);
  out["straight_distance"] = Number(u.straight_distance);
  out["extra_distance"] = Number(u.extra_distance);
  out["final_error"] = Number(u.final_error);
  if (u.cooperative) out["risk"] = Number(u.risk);
  if (airspace) {
    out["route_distance"] = Optional(u.route_distance);
    out["waypoints_passed"] = u.waypoints_passed;
  }
  if (!u.cooperative) out["cooperative"] = false;
  // Only for a UAV the fix monitor flagged, so that the others keep their bytes.
  if (u.flagged_steps > 0) {
    out["flagged_steps"] = u.flagged_steps;
    out["first_flagged"] = Optional(u.first_flagged);
  }
  return out;
}

Document IncursionJson(const IncursionEvent& e, const GeoProjection* projection) {
  return {{"t", Number(e.t)}, {"uav", e.uav}, {"obstacle", e.obstacle}, {"position", Position(e.position, projection)},
          {"clearance", Number(e.clearance)}};
}

// A closed GeoJSON ring in [lon, lat], anticlockwise for an outer ring and clockwise for a hole
// (RFC 7946 3.1.6, the right-hand rule).
Document GeoRing(const Ring& ring, const GeoProjection& projection, bool outer) {
  double area = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[(i + 1) % ring.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  const bool reverse = (area > 0.0) != outer;
  Document out = Document::array();
  for (std::size_t i = 0; i < ring.size(); ++i) out.push_back(Position(ring[reverse ? ring.size() - 1 - i : i], &projection));
  if (!ring.empty()) out.push_back(out.front());
  return out;
}

// Each obstacle as a Polygon Feature; a circle as a 64-gon through points of the circle.
Document ObstacleFeature(const Obstacle& o, const GeoProjection& projection) {
  constexpr int kCircleSides = 64;
  Document rings = Document::array();
  if (o.shape == ObstacleShape::kCircle) {
    Ring ring;
    for (int k = 0; k < kCircleSides; ++k) {
      const double angle = 2.0 * std::numbers::pi * static_cast<double>(k) / kCircleSides;
      ring.push_back(o.center + o.radius * Vec2(std::cos(angle), std::sin(angle)));
    }
    rings.push_back(GeoRing(ring, projection, true));
  } else {
    rings.push_back(GeoRing(o.outer, projection, true));
    for (const Ring& hole : o.holes) rings.push_back(GeoRing(hole, projection, false));
  }
  Document properties;
  properties["kind"] = "obstacle";
  properties["name"] = o.name;
  properties["shape"] = AsString(o.shape);
  properties["buffer"] = Number(o.buffer);
  if (o.shape == ObstacleShape::kCircle) properties["radius"] = Number(o.radius);
  if (o.lower) properties["lower"] = Number(*o.lower);
  if (o.upper) properties["upper"] = Number(*o.upper);
  return {{"type", "Feature"},
          {"geometry", {{"type", "Polygon"}, {"coordinates", std::move(rings)}}},
          {"properties", std::move(properties)}};
}

Document TrajectoryJson(const Trajectory& t, const GeoProjection* projection) {
  Document out;
  out["id"] = t.id;
  Document times = Document::array();
  for (double time : t.t) times.push_back(Number(time));
  out["t"] = std::move(times);
  out["true"] = Points3(t.true_pos, t.true_z, projection);
  out["gps"] = Points3(t.gps, t.gps_z, projection);
  out["estimate"] = Points3(t.estimate, t.estimate_z, projection);
  out["velocity"] = Points3(t.velocity, t.velocity_z, nullptr);  // m/s east-north(-up) in either frame
  return out;
}

Document DiagnosticJson(const PairDiagnostic& d, bool with_source) {
  Document out;
  out["t"] = Number(d.t);
  out["a"] = d.a;
  out["b"] = d.b;
  out["lambda"] = Number(d.lambda);
  out["required"] = Number(d.required);
  out["sigma"] = Number(d.sigma);
  out["d_th"] = Number(d.d_th);
  out["planned_distance"] = Number(d.planned_distance);
  out["true_distance"] = Number(d.true_distance);
  out["planned_probability"] = Number(d.planned_probability);
  out["binding"] = d.binding;
  if (with_source) out["requirement"] = AsString(d.source);
  return out;
}

}  // namespace

Document Number(double value) { return std::isfinite(value) ? Document(value) : Document(nullptr); }

Document RulesFiredJson(const std::array<int, kControllerRuleCount>& fired) {
  Document out = Document::object();
  for (int rule = 0; rule < kControllerRuleCount; ++rule)
    if (fired[static_cast<std::size_t>(rule)] > 0)
      out[AsString(static_cast<ControllerRule>(rule))] = fired[static_cast<std::size_t>(rule)];
  return out;
}

Document PlannerToJson(const Scenario& s) {
  const PlannerSettings& p = s.planner;
  Document out = PlannerSettingsToJson(p, s.StepTimeLimit());
  // The paper's printed forms are kept for reproduction only; say so wherever they are used.
  Document variants = Document::array();
  const PaperVariants paper = PaperVariantsOf(p);
  if (paper.l1_separation)
    variants.push_back("paper-l1: the paper's L1 relaxation (19)-(29); does not guarantee the separation");
  if (paper.q2_formula)
    variants.push_back("paper-q2: the paper's printed second-order Marcum Q; under-estimates the risk");
  out["paper_variants"] = std::move(variants);
  return out;
}

Document ResultToJson(const MissionResult& r, const Scenario& s, const std::optional<GeoFrame>& frame) {
  std::optional<GeoProjection> plane;
  if (frame) plane.emplace(*frame);
  const GeoProjection* projection = plane ? &*plane : nullptr;
  Document out;
  out["name"] = r.name;
  out["status"] = AsString(r.status);
  out["steps"] = r.steps;
  out["mission_time"] = Number(r.mission_time);
  // With a budget, each step's epsilon is its own (metrics.risk.budget): none is the mission's.
  out["epsilon"] = s.risk.mission ? Document(nullptr) : Number(s.epsilon);
  out["tau"] = Number(s.tau);
  out["seed"] = s.seed;
  if (frame) out["frame"] = {{"origin", Point(Vec2(frame->lon, frame->lat))}};
  out["planner"] = PlannerToJson(s);
  const bool airspace = HasAirspace(s);
  out["metrics"] = MetricsJson(r.metrics, airspace);
  Document uavs = Document::array();
  for (const UavOutcome& u : r.uavs) uavs.push_back(UavJson(u, airspace));
  out["uavs"] = std::move(uavs);
  const bool three_d = s.dimensions == 3;
  Document collisions = Document::array();
  for (const CollisionEvent& c : r.collision_events)
    collisions.push_back({{"t", Number(c.t)},
                          {"a", c.a},
                          {"b", c.b},
                          {"position", three_d ? PositionToJson(c.position, c.z, projection) : Position(c.position, projection)},
                          {"distance", Number(c.distance)}});
  out["collisions"] = std::move(collisions);
  if (airspace) {
    Document incursions = Document::array();
    for (const IncursionEvent& e : r.incursion_events) incursions.push_back(IncursionJson(e, projection));
    out["incursion_events"] = std::move(incursions);
  }
  if (r.closest_approach) {
    const ClosestApproach& c = *r.closest_approach;
    out["closest_approach"] = {
        {"t", Number(c.t)},
        {"a", c.a},
        {"b", c.b},
        {"position_a", three_d ? PositionToJson(c.position_a, c.z_a, projection) : Position(c.position_a, projection)},
        {"position_b", three_d ? PositionToJson(c.position_b, c.z_b, projection) : Position(c.position_b, projection)},
        {"distance", Number(c.distance)}};
  } else {
    out["closest_approach"] = nullptr;
  }
  if (s.output.trajectories) {
    Document trajectories = Document::array();
    for (const Trajectory& t : r.trajectories) trajectories.push_back(TrajectoryJson(t, projection));
    out["trajectories"] = std::move(trajectories);
  }
  if (s.output.diagnostics) {
    Document diagnostics = Document::array();
    for (const PairDiagnostic& d : r.diagnostics) diagnostics.push_back(DiagnosticJson(d, s.output.rules));
    out["diagnostics"] = std::move(diagnostics);
  }
  if (s.output.rules) {
    Document steps = Document::array();
    for (const StepRules& step : r.step_rules)
      steps.push_back({{"t", Number(step.t)},
                       {"rules", RulesFiredJson(step.fired)},
                       {"stage", step.stage.empty() ? Document(nullptr) : Document(step.stage)}});
    out["step_rules"] = std::move(steps);
  }
  return out;
}

Document ResultToGeoJson(const MissionResult& r, const Scenario& s, const GeoFrame& frame) {
  const GeoProjection projection(frame);
  const bool airspace = HasAirspace(s);
  Document features = Document::array();
  // The obstacles first, so that a tool drawing in order puts the paths over them.
  for (const Obstacle& o : s.obstacles) features.push_back(ObstacleFeature(o, projection));
  for (std::size_t i = 0; i < r.trajectories.size(); ++i) {
    const Trajectory& t = r.trajectories[i];
    Document coordinates = Points3(t.true_pos, t.true_z, &projection);  // [lon, lat, alt] in 3D (RFC 7946 3.1.1)
    // A LineString needs two positions (RFC 7946 3.1.4).
    if (coordinates.size() == 1) coordinates.push_back(coordinates.front());
    Document properties = i < r.uavs.size() ? UavJson(r.uavs[i], airspace) : Document{{"id", t.id}};
    properties["kind"] = "trajectory";
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "LineString"}, {"coordinates", std::move(coordinates)}}},
                        {"properties", std::move(properties)}});
  }
  for (const CollisionEvent& c : r.collision_events)
    features.push_back({{"type", "Feature"},
                        {"geometry",
                         {{"type", "Point"},
                          {"coordinates", s.dimensions == 3 ? PositionToJson(c.position, c.z, &projection) : Position(c.position, &projection)}}},
                        {"properties",
                         {{"kind", "collision"}, {"t", Number(c.t)}, {"a", c.a}, {"b", c.b}, {"distance", Number(c.distance)}}}});
  for (const IncursionEvent& e : r.incursion_events)
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "Point"}, {"coordinates", Position(e.position, &projection)}}},
                        {"properties",
                         {{"kind", "incursion"}, {"uav", e.uav}, {"obstacle", e.obstacle}, {"t", Number(e.t)},
                          {"clearance", Number(e.clearance)}}}});
  Document out;
  out["type"] = "FeatureCollection";
  // Foreign members (RFC 7946 6.1): what the mission was and how it went, as in the JSON result.
  out["name"] = r.name;
  out["status"] = AsString(r.status);
  out["steps"] = r.steps;
  out["mission_time"] = Number(r.mission_time);
  out["epsilon"] = Number(s.epsilon);
  out["frame"] = {{"origin", Point(Vec2(frame.lon, frame.lat))}};
  out["metrics"] = MetricsJson(r.metrics, airspace);
  out["features"] = std::move(features);
  return out;
}

std::string Dump(const Document& document) { return document.dump(2) + "\n"; }

}  // namespace ecaso::json
