#include "live_session.h"

#include "json_bounded.h"
#include "obstacle_paths.h"

#include "ecaso/result.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

namespace ecaso::live {
namespace {

using Json = nlohmann::json;

std::string TypeName(const Json& value) { return value.is_number() ? "number" : value.type_name(); }

// Client text is quoted through Excerpt, as the scenario reader does, so that an error about a
// megabyte id or key answers in a line rather than echoing the megabyte back.
std::string Quoted(const std::string& text) { return json::Excerpt(Json(text)); }

std::string Format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// Field checks for the session documents; each failure names its path.
class Fields {
 public:
  // With `projection` (a geodetic session) positions are [lon, lat], read by the scenario's reader.
  explicit Fields(std::vector<FieldError>& errors, const json::GeoProjection* projection = nullptr)
      : errors_(errors), projection_(projection) {}

  void Fail(const std::string& path, const std::string& what) { errors_.push_back({path, path + " " + what}); }

  bool Object(const Json& value, const std::string& path, std::initializer_list<const char*> allowed) {
    if (!value.is_object()) {
      Fail(path.empty() ? "(document)" : path, "must be a JSON object (got " + TypeName(value) + ")");
      return false;
    }
    for (const std::string& at : json::UnknownKeyPaths(value, path, allowed)) Fail(at, "is not a known key");
    return true;
  }

  // An [x, y] of two numbers, m; or a [lon, lat] within the frame's range, as local metres.
  std::optional<Vec2> Pair(const Json& value, const std::string& path) {
    if (projection_) return json::ParsePosition(value, path, projection_, errors_);
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
      Fail(path, "must be an array of two numbers [x, y] in m");
      return std::nullopt;
    }
    return Vec2(value[0].get<double>(), value[1].get<double>());
  }

  // A fix: a finite [x, y] within the coordinate bound of a scenario's positions.
  std::optional<Vec2> Point(const Json& value, const std::string& path) {
    const std::optional<Vec2> p = Pair(value, path);
    if (projection_) return p;  // within kMaxFrameDistance of the origin
    if (p && (!p->allFinite() || std::abs(p->x()) > kMaxCoordinate || std::abs(p->y()) > kMaxCoordinate)) {
      Fail(path, "must have finite coordinates of at most " + Format(kMaxCoordinate) + " m in magnitude");
      return std::nullopt;
    }
    return p;
  }

  // A 3D session's position: [x, y, z] m, or [lon, lat, altitude] with a frame; the altitude (m)
  // passes through as given. `bounded`: each coordinate within a fix's bound (a target's are Validate's).
  std::optional<std::pair<Vec2, double>> Triple(const Json& value, const std::string& path, bool bounded = true) {
    if (!value.is_array() || value.size() != 3 || !value[0].is_number() || !value[1].is_number() || !value[2].is_number()) {
      Fail(path, std::string("must be an array of three numbers ") + (projection_ ? "[lon, lat, altitude]" : "[x, y, z] in m") +
                     ": this session is 3D (got " + json::Excerpt(value) + ")");
      return std::nullopt;
    }
    const Json plane = Json::array({value[0], value[1]});
    const std::optional<Vec2> p = bounded ? Point(plane, path) : Pair(plane, path);
    const double z = value[2].get<double>();
    if (p && bounded && std::abs(z) > kMaxCoordinate) {
      Fail(path, "must have an altitude of at most " + Format(kMaxCoordinate) + " m in magnitude");
      return std::nullopt;
    }
    if (!p) return std::nullopt;
    return std::pair<Vec2, double>(*p, z);
  }

  void Add(std::vector<FieldError> errors) {
    for (FieldError& error : errors) errors_.push_back(std::move(error));
  }

 private:
  std::vector<FieldError>& errors_;
  const json::GeoProjection* projection_;
};

json::Document Point(const Vec2& p) { return json::Document::array({json::Number(p.x()), json::Number(p.y())}); }
json::Document Point(const Vec2& p, double z) {
  return json::Document::array({json::Number(p.x()), json::Number(p.y()), json::Number(z)});
}

json::Document Covariance(const Eigen::Matrix2d& c) {
  return json::Document::array({json::Document::array({json::Number(c(0, 0)), json::Number(c(0, 1))}),
                                json::Document::array({json::Number(c(1, 0)), json::Number(c(1, 1))})});
}

// `three_d`: positions carry their altitude, and the UAV its vertical sigma and climb limit.
json::Document UavToJson(const UavSpec& u, const json::GeoProjection* projection = nullptr, bool three_d = false) {
  const auto position = [&](const Vec2& p, double z) {
    return three_d ? json::PositionToJson(p, z, projection) : json::PositionToJson(p, projection);
  };
  json::Document out;
  out["id"] = u.id;
  if (u.has_target) out["target"] = position(u.target, u.target_z);
  out["radius"] = u.radius;
  out["sigma"] = u.sigma;
  out["v_max"] = u.v_max;
  if (three_d) {
    out["sigma_vertical"] = u.SigmaVertical();
    out["v_max_vertical"] = u.v_max_vertical;
  }
  // The route keys only when given, so that the documents of sessions without them keep their bytes.
  if (!u.waypoints.empty()) {
    json::Document waypoints = json::Document::array();
    for (const Waypoint& w : u.waypoints)
      waypoints.push_back({{"position", position(w.position, w.z)}, {"tolerance", w.tolerance}});
    out["waypoints"] = std::move(waypoints);
  }
  if (u.on_arrival != OnArrival::kLeave) out["on_arrival"] = AsString(u.on_arrival);
  if (!u.cooperative) out["cooperative"] = false;
  return out;
}

json::Document ObstaclesToJson(const std::vector<Obstacle>& obstacles, const json::GeoProjection* projection = nullptr) {
  json::Document out = json::Document::array();
  for (const Obstacle& o : obstacles) out.push_back(json::ObstacleToJson(o, projection));
  return out;
}

}  // namespace

const char* AsString(StepOutcome outcome) {
  switch (outcome) {
    case StepOutcome::kAnswered: return "answered";
    case StepOutcome::kReplayed: return "replayed";
    case StepOutcome::kOutOfOrder: return "out_of_order";
    case StepOutcome::kInvalid: return "invalid";
    case StepOutcome::kAlreadyAnswered: return "already_answered";
  }
  return "unknown";
}

SessionSpecParse ParseSessionSpec(const nlohmann::json& document, int max_uavs) {
  ValidationLimits limits;
  limits.max_uavs = max_uavs;
  return ParseSessionSpec(document, limits);
}

SessionSpecParse ParseSessionSpec(const nlohmann::json& document, const ValidationLimits& limits) {
  SessionSpecParse out;
  // `pairs` is the answers' own, not a scenario's: read here, the rest by the scenario reader.
  std::optional<bool> all_pairs;
  std::vector<FieldError> pair_errors;
  const auto pairs = document.is_object() ? document.find("pairs") : document.end();
  if (document.is_object() && pairs != document.end()) {
    if (pairs->is_string() && (*pairs == "binding" || *pairs == "all")) all_pairs = *pairs == "all";
    else pair_errors.push_back({"pairs", "pairs must be \"binding\" or \"all\" (got " + json::Excerpt(*pairs) + ")"});
  }
  json::ScenarioParse scenario = pairs == document.end()
                                     ? json::ParseScenario(document, limits, ValidationScope::kSession)
                                     : json::ParseScenario([&] {
                                         Json rest = document;
                                         rest.erase("pairs");
                                         return rest;
                                       }(),
                                                           limits, ValidationScope::kSession);
  out.errors = std::move(scenario.errors);
  for (FieldError& error : pair_errors) out.errors.push_back(std::move(error));
  if (!out.errors.empty()) return out;
  if (scenario.scenario) {
    out.spec = SessionSpecOf(*scenario.scenario);
    out.spec->frame = scenario.frame;
    out.spec->obstacle_zones = std::move(scenario.obstacle_zones);
    out.spec->all_pairs = all_pairs.value_or(false);
  }
  return out;
}

json::Document SessionSpecToJson(const SessionSpec& spec) {
  json::Document out;
  out["name"] = spec.name;
  // A budget sets each step's epsilon: the two are exclusive at create.
  if (spec.settings.mission_risk) out["risk"] = {{"mission", *spec.settings.mission_risk}};
  else out["epsilon"] = spec.settings.epsilon;
  out["tau"] = spec.settings.tau;
  out["arrival_tolerance"] = spec.settings.arrival_tolerance;
  out["stall_steps"] = spec.stall_steps;
  out["arrival_priority"] = spec.settings.arrival_priority;
  if (spec.settings.step_deadline) out["step_deadline"] = *spec.settings.step_deadline;
  out["planner"] = json::PlannerSettingsToJson(spec.settings.planner, spec.settings.planner.step_time_limit);
  out["filter"] = {{"process_noise", spec.settings.filter.process_noise}};
  if (spec.settings.filter.intruder_process_noise != FilterSettings{}.intruder_process_noise)
    out["filter"]["intruder_process_noise"] = spec.settings.filter.intruder_process_noise;
  if (spec.settings.filter.fix_monitor) out["filter"]["fix_monitor"] = true;
  if (spec.settings.filter.preflight_fixes != 1) out["filter"]["preflight_fixes"] = spec.settings.filter.preflight_fixes;
  if (spec.settings.obstacle_epsilon != spec.settings.epsilon) out["obstacle_epsilon"] = spec.settings.obstacle_epsilon;
  if (!spec.settings.obstacles.empty()) out["obstacles"] = ObstaclesToJson(spec.settings.obstacles);
  if (spec.all_pairs) out["pairs"] = "all";
  const bool three_d = spec.settings.dimensions == 3;
  if (three_d) {
    out["dimensions"] = 3;
    out["altitude"] = {{"min", spec.settings.altitude.min}, {"max", spec.settings.altitude.max}};
  }
  json::Document uavs = json::Document::array();
  for (const UavSpec& u : spec.uavs) uavs.push_back(UavToJson(u, nullptr, three_d));
  out["uavs"] = std::move(uavs);
  return out;
}

SessionSpec SessionSpecOf(const Scenario& scenario) {
  SessionSpec spec;
  spec.name = scenario.name;
  spec.settings = ControllerSettingsOf(scenario);
  spec.settings.step_deadline = scenario.StepDeadline();
  spec.stall_steps = scenario.stall_steps;
  spec.uavs = scenario.uavs;
  return spec;
}

std::string JsonLine(const json::Document& document) {
  return document.dump(-1, ' ', false, json::Document::error_handler_t::replace) + "\n";
}

json::Document FixLogHeader(const SessionSpec& spec) {
  json::Document out;
  out["ecaso_fix_log"] = kFixLogVersion;
  out["session"] = SessionSpecToJson(spec);
  return out;
}

json::Document FixLogStep(int step, const std::vector<UavSpec>& uavs, const std::vector<std::optional<Vec2>>& fixes,
                          const std::vector<std::optional<double>>* fixes_z) {
  json::Document out;
  out["step"] = step;
  json::Document list = json::Document::array();
  for (std::size_t k = 0; k < uavs.size() && k < fixes.size(); ++k) {
    if (!fixes[k]) continue;
    const bool z = fixes_z && k < fixes_z->size() && (*fixes_z)[k];
    list.push_back({{"id", uavs[k].id}, {"position", z ? Point(*fixes[k], *(*fixes_z)[k]) : Point(*fixes[k])}});
  }
  out["fixes"] = std::move(list);
  return out;
}

Session::Session(std::string id, const SessionSpec& spec, int max_uavs)
    : id_(std::move(id)),
      name_(spec.name),
      max_uavs_(max_uavs),
      controller_(spec.settings, spec.uavs),
      stall_steps_(spec.stall_steps),
      stall_detector_(spec.uavs.size(), spec.settings.dimensions == 3),
      three_d_(spec.settings.dimensions == 3),
      frame_(spec.frame),
      projection_(spec.frame ? std::make_unique<json::GeoProjection>(*spec.frame) : nullptr),
      obstacle_zones_(spec.obstacle_zones),
      all_pairs_(spec.all_pairs) {
  obstacle_zones_.resize(spec.settings.obstacles.size());
}

json::Document Session::Position(const Vec2& p) const { return json::PositionToJson(p, projection_.get()); }
json::Document Session::Position(const Vec2& p, double z) const { return json::PositionToJson(p, z, projection_.get()); }

StepAnswer Session::Step(const nlohmann::json& body, const RecordedStep* recorded) {
  StepAnswer answer;
  answer.next_step = next_step();
  Fields fields(answer.errors, projection_.get());
  std::optional<long long> step;
  if (fields.Object(body, "", {"step", "fixes"})) {
    const auto it = body.find("step");
    if (it == body.end()) fields.Fail("step", "is required");
    else if (!it->is_number_integer() || it->get<long long>() < 0)
      fields.Fail("step", "must be an integer >= 0 (got " + it->dump() + ")");
    else step = it->get<long long>();
  }
  if (step && *step == next_step() - 1 && last_body_ && *last_body_ == body) {
    answer.outcome = StepOutcome::kReplayed;
    answer.document = last_answer_;
    return answer;
  }
  if (step && *step != next_step()) {
    answer.errors.clear();
    const std::string expected = std::to_string(next_step());
    if (*step == next_step() - 1) {
      answer.outcome = StepOutcome::kAlreadyAnswered;
      fields.Fail("step", "was already answered for a different body; only an identical resend is answered again, and the next step is " + expected);
    } else {
      answer.outcome = StepOutcome::kOutOfOrder;
      fields.Fail("step", "must be the next step, " + expected + " (got " + std::to_string(*step) + ")");
    }
    return answer;
  }

  const std::vector<ControlledUav>& uavs = controller_.uavs();
  fixes_.assign(uavs.size(), std::nullopt);
  if (three_d_) fixes_z_.assign(uavs.size(), std::nullopt);
  velocities_.assign(uavs.size(), std::nullopt);
  bool any_velocity = false;
  std::vector<int> fixed_at(uavs.size(), -1);  // slot -> index in fixes
  if (body.is_object()) {
    const auto list = body.find("fixes");
    if (list == body.end()) {
      fields.Fail("fixes", "is required (an empty array when no UAV has a fix)");
    } else if (!list->is_array()) {
      fields.Fail("fixes", "must be an array of {\"id\", \"position\"} objects (got " + TypeName(*list) + ")");
    } else {
      for (std::size_t i = 0; i < list->size(); ++i) {
        const Json& fix = (*list)[i];
        const std::string at = "fixes[" + std::to_string(i) + "]";
        if (!fields.Object(fix, at, {"id", "position", "velocity"})) continue;
        int slot = -1;
        const auto id = fix.find("id");
        if (id == fix.end()) {
          fields.Fail(at + ".id", "is required");
        } else if (!id->is_string()) {
          fields.Fail(at + ".id", "must be a string (got " + TypeName(*id) + ")");
        } else if ((slot = controller_.FindSlot(id->get<std::string>())) < 0) {
          fields.Fail(at + ".id", "names no UAV of this session (got " + Quoted(id->get<std::string>()) + ")");
        } else if (fixed_at[slot] >= 0) {
          fields.Fail(at + ".id", "repeats fixes[" + std::to_string(fixed_at[slot]) + "] (" +
                                      Quoted(id->get<std::string>()) + "): one fix per UAV and step");
          slot = -1;
        } else {
          fixed_at[slot] = static_cast<int>(i);
        }
        const auto position = fix.find("position");
        std::optional<Vec2> p;
        if (position == fix.end()) {
          fields.Fail(at + ".position", "is required");
        } else if (three_d_) {
          if (const auto fix3 = fields.Triple(*position, at + ".position"); fix3 && slot >= 0) {
            p = fix3->first;
            fixes_z_[slot] = fix3->second;
          }
        } else {
          p = fields.Point(*position, at + ".position");
        }
        if (slot >= 0 && p) fixes_[slot] = *p;
        if (const auto velocity = fix.find("velocity"); velocity != fix.end()) {
          const std::optional<Vec2> v = fields.Point(*velocity, at + ".velocity");
          if (slot >= 0 && uavs[static_cast<std::size_t>(slot)].spec.cooperative) {
            fields.Fail(at + ".velocity", "is only for a non-cooperative UAV: a cooperative UAV flies its command");
          } else if (slot >= 0 && v) {
            if (v->norm() > kMaxSpeed) fields.Fail(at + ".velocity", "must have a speed of at most " + Format(kMaxSpeed) + " m/s");
            else {
              velocities_[slot] = *v;
              any_velocity = true;
            }
          }
        }
      }
      for (std::size_t k = 0; k < uavs.size(); ++k)
        if (controller_.NeedsFix(static_cast<int>(k)) && fixed_at[k] < 0)
          fields.Fail("fixes", "must include " + Quoted(uavs[k].spec.id) +
                                   ": it has no estimate yet, and its first fix initialises its filter");
    }
  }
  if (!answer.errors.empty()) {
    answer.outcome = StepOutcome::kInvalid;
    return answer;
  }
  // 3D has no non-cooperative UAVs, so no velocity reports.
  const StepReport& report = three_d_       ? controller_.Step(StepInput{fixes_, fixes_z_, nullptr, recorded})
                             : recorded     ? controller_.Replay(fixes_, velocities_, *recorded)
                             : any_velocity ? controller_.Step(fixes_, velocities_)
                                            : controller_.Step(fixes_);
  last_record_ = RecordOf(report);
  last_body_ = body;
  CountStall(report);
  risk_total_ += report.risk.Total();
  for (const UavCommand& c : report.commands) uav_risk_[uavs[c.slot].spec.id] += c.risk;
  if (report.risk.over_epsilon > 0 && risk_over_epsilon_ == 0) first_over_epsilon_ = report.step * controller_.settings().tau;
  risk_over_epsilon_ += report.risk.over_epsilon;
  if (report.budget.active) {
    if (report.budget.shortfall != BudgetShortfall::kNone) ++budget_not_kept_;
    budget_overrun_ += report.risk.Total() - report.budget.charged;
    budget_remaining_ = report.budget.remaining - report.budget.charged;
  }
  last_answer_ = Answer(report);
  answer.outcome = StepOutcome::kAnswered;
  answer.document = last_answer_;
  answer.next_step = next_step();
  return answer;
}

json::Document Session::Answer(const StepReport& report) const {
  const std::vector<ControlledUav>& uavs = controller_.uavs();
  json::Document out;
  out["step"] = report.step;
  out["t"] = report.step * controller_.settings().tau;
  const bool airspace = HasAirspace();
  // The plan holds for one step: a UAV that gets no newer command hovers after this long.
  out["command_valid_for"] = controller_.settings().tau;
  json::Document commands = json::Document::array();
  for (const UavCommand& c : report.commands) {
    json::Document entry;
    entry["id"] = uavs[c.slot].spec.id;
    entry["velocity"] = three_d_ ? Point(c.velocity, c.velocity_z) : Point(c.velocity);
    entry["estimate"] = three_d_ ? Position(c.estimate, c.estimate_z) : Position(c.estimate);
    entry["covariance"] = Covariance(c.covariance);
    if (three_d_) entry["altitude_variance"] = json::Number(c.variance_z);
    entry["fix"] = c.had_fix;
    entry["arrived"] = c.arrived;
    if (controller_.settings().filter.fix_monitor) entry["flagged"] = c.flagged;
    entry["risk"] = json::Number(uav_risk_.at(uavs[c.slot].spec.id));
    if (airspace) {
      entry["next_waypoint"] = c.next_waypoint;
      entry["escaping"] = c.escaping;
      entry["unreachable"] = c.unreachable;
    }
    commands.push_back(std::move(entry));
  }
  out["uavs"] = std::move(commands);
  // Only in a session with non-cooperative UAVs, so that the others' answers keep their bytes:
  // their tracks, with no command.
  if (HasIntruders()) {
    json::Document intruders = json::Document::array();
    for (const IntruderTrack& track : report.intruders) {
      json::Document entry;
      entry["id"] = uavs[static_cast<std::size_t>(track.slot)].spec.id;
      entry["estimate"] = Point(track.estimate);
      entry["velocity_estimate"] = Point(track.velocity);
      entry["covariance"] = Covariance(track.covariance);
      entry["fix"] = track.had_fix;
      entry["avoided_by"] = track.rows;
      if (track.lost) entry["lost"] = true;
      intruders.push_back(std::move(entry));
    }
    out["intruders"] = std::move(intruders);
  }
  json::Document pairs = json::Document::array();
  for (const ConflictPair& p : report.pairs) {
    if (!all_pairs_ && !(p.planned_distance <= kListedPairFactor * p.required)) continue;
    json::Document entry;
    entry["a"] = uavs[report.commands[p.a].slot].spec.id;
    entry["b"] = uavs[report.commands[p.b].slot].spec.id;
    entry["lambda"] = json::Number(p.lambda);
    entry["required"] = json::Number(p.required);
    entry["sigma"] = json::Number(p.sigma);
    entry["planned_distance"] = json::Number(p.planned_distance);
    entry["requirement"] = AsString(p.source);
    pairs.push_back(std::move(entry));
  }
  out["pairs"] = std::move(pairs);
  out["pairs_total"] = report.pairs.size();
  const StepSolution& s = report.solution;
  json::Document solver;
  solver["method"] = AsString(controller_.settings().planner.method);
  solver["status"] = report.commands.empty() ? "idle" : AsString(s.status);
  solver["objective"] = json::Number(s.objective);
  solver["gap"] = json::Number(s.gap);
  solver["nodes"] = s.nodes;
  solver["iterations"] = s.iterations;
  solver["budget_hit"] = s.budget_hit;
  solver["wall_clock_hit"] = s.wall_clock_hit;
  solver["solve_ms"] = json::Number(report.solve_ms);
  solver["stage"] = s.detail.stage.empty() ? json::Document(nullptr) : json::Document(s.detail.stage);
  // The step's wall clock ran out (step_deadline, or step_time_limit): what it answered with instead.
  const bool cut = report.deadline_fallback != DeadlineFallback::kNone;
  solver["deadline_hit"] = cut;
  solver["deadline_fallback"] = cut ? json::Document(AsString(report.deadline_fallback)) : json::Document(nullptr);
  solver["deadline_hovering"] = report.deadline_hovering;
  out["solver"] = std::move(solver);
  out["rules"] = json::RulesFiredJson(report.rules_fired);
  out["risk"] = {{"step", json::Number(report.risk.Total())}, {"total", json::Number(risk_total_)},
                 {"over_epsilon", risk_over_epsilon_},
                 {"first_over_epsilon", first_over_epsilon_ ? json::Document(json::Number(*first_over_epsilon_)) : json::Document(nullptr)}};
  // With a mission budget (docs/method.md, "Mission budget"): the step's epsilon, share and limit,
  // and what is left after it.
  if (const StepBudget& b = report.budget; b.active)
    out["risk"]["budget"] = {{"mission", json::Number(*controller_.settings().mission_risk)},
                             {"step_epsilon", json::Number(b.epsilon)},
                             {"share", json::Number(b.share)},
                             {"limit", json::Number(b.limit)},
                             {"borrowed", b.shortfall == BudgetShortfall::kNone && report.risk.Total() > b.share},
                             {"remaining", json::Number(*budget_remaining_)},
                             {"overrun", json::Number(budget_overrun_)},
                             {"step_kept", b.shortfall == BudgetShortfall::kNone},
                             {"reason", b.shortfall == BudgetShortfall::kNone ? json::Document(nullptr) : json::Document(AsString(b.shortfall))},
                             {"kept", risk_total_ <= *controller_.settings().mission_risk},
                             {"not_kept", budget_not_kept_}};
  out["all_arrived"] = controller_.AllArrived();
  out["status"] = Status();
  out["stalled_steps"] = stalled_steps_;
  return out;
}

void Session::CountStall(const StepReport& report) {
  // No UAV flying: nothing is stuck.
  const bool progressed = report.commands.empty() || stall_detector_.Progressed(report, controller_.uavs());
  stalled_steps_ = progressed ? 0 : stalled_steps_ + 1;
}

const char* Session::Status() const {
  if (controller_.AllArrived()) return AsString(MissionStatus::kCompleted);
  return stalled_steps_ >= stall_steps_ ? AsString(MissionStatus::kDeadlock) : "flying";
}

bool Session::HasAirspace() const {
  if (!controller_.settings().obstacles.empty()) return true;
  for (const ControlledUav& u : controller_.uavs())
    if (u.spec.cooperative && !u.spec.waypoints.empty()) return true;
  return false;
}

bool Session::HasIntruders() const {
  const std::vector<ControlledUav>& uavs = controller_.uavs();
  return std::any_of(uavs.begin(), uavs.end(), [](const ControlledUav& u) { return !u.spec.cooperative; });
}

std::optional<Session::Airspace> Session::PatchedAirspace(const nlohmann::json& body, std::vector<FieldError>& errors) const {
  Fields fields(errors);
  const std::size_t before = errors.size();
  const auto member = [](const Json* object, const char* key) -> const Json* {
    if (!object || !object->is_object()) return nullptr;
    const auto it = object->find(key);
    return it == object->end() ? nullptr : &*it;
  };
  const Json* obstacles_change = member(&body, "obstacles");
  const Json* zones_change = member(&body, "zones");
  if (obstacles_change) fields.Object(*obstacles_change, "obstacles", {"add", "remove"});
  if (zones_change && !projection_) {
    fields.Fail("zones", "needs frame.origin: zones are in [lon, lat] degrees, and this session was created without frame");
    zones_change = nullptr;
  }
  if (zones_change) fields.Object(*zones_change, "zones", {"add", "remove"});
  const std::vector<Obstacle>& current = controller_.settings().obstacles;
  const auto zone_of = [&](const std::string& name) -> const std::string* {
    for (std::size_t k = 0; k < current.size(); ++k)
      if (current[k].name == name) return &obstacle_zones_[k];
    return nullptr;
  };
  std::set<std::string> removed;  // obstacle names
  if (const Json* it = member(obstacles_change, "remove")) {
    if (!it->is_array()) fields.Fail("obstacles.remove", "must be an array of obstacle names (got " + TypeName(*it) + ")");
    else
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string at = "obstacles.remove[" + std::to_string(i) + "]";
        const Json& name = (*it)[i];
        const std::string* zone = name.is_string() ? zone_of(name.get<std::string>()) : nullptr;
        if (!name.is_string()) fields.Fail(at, "must be an obstacle name string (got " + TypeName(name) + ")");
        else if (!zone) fields.Fail(at, "names no obstacle of this session (got " + Quoted(name.get<std::string>()) + ")");
        else if (!zone->empty())
          fields.Fail(at, "names a piece of zone " + Quoted(*zone) + " (got " + Quoted(name.get<std::string>()) +
                              "): remove the zone with zones.remove");
        else if (!removed.insert(name.get<std::string>()).second) fields.Fail(at, "repeats " + Quoted(name.get<std::string>()));
      }
  }
  if (const Json* it = member(zones_change, "remove")) {
    std::set<std::string> zones_removed;
    if (!it->is_array()) fields.Fail("zones.remove", "must be an array of zone names (got " + TypeName(*it) + ")");
    else
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string at = "zones.remove[" + std::to_string(i) + "]";
        const Json& name = (*it)[i];
        const bool known = name.is_string() && !name.get<std::string>().empty() &&
                           std::find(obstacle_zones_.begin(), obstacle_zones_.end(), name.get<std::string>()) != obstacle_zones_.end();
        if (!name.is_string()) fields.Fail(at, "must be a zone name string (got " + TypeName(name) + ")");
        else if (!known) fields.Fail(at, "names no zone of this session (got " + Quoted(name.get<std::string>()) + ")");
        else if (!zones_removed.insert(name.get<std::string>()).second) fields.Fail(at, "repeats " + Quoted(name.get<std::string>()));
        else
          for (std::size_t k = 0; k < current.size(); ++k)
            if (obstacle_zones_[k] == name.get<std::string>()) removed.insert(current[k].name);
      }
  }
  Airspace next;
  for (std::size_t k = 0; k < current.size(); ++k)
    if (!removed.count(current[k].name)) {
      next.obstacles.push_back(current[k]);
      next.zones.push_back(obstacle_zones_[k]);
    }
  // Validate names the new list's obstacles by index: the kept ones keep theirs, the added ones
  // are named by their place in `obstacles.add`, and a zone's by its own path in `zones.add`.
  const std::size_t kept = next.obstacles.size();
  std::vector<json::ObstacleSource> sources;
  if (const Json* it = member(obstacles_change, "add")) {
    if (!it->is_array()) {
      fields.Fail("obstacles.add", "must be an array of obstacle objects (got " + TypeName(*it) + ")");
    } else {
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string at = "obstacles.add[" + std::to_string(i) + "]";
        json::ObstacleParse parsed = json::ParseObstacle((*it)[i], at, projection_.get());
        fields.Add(std::move(parsed.errors));
        next.obstacles.push_back(parsed.obstacle ? std::move(*parsed.obstacle) : Obstacle{});
        next.zones.emplace_back();
        sources.push_back({at, "", {}});
      }
    }
  }
  if (const Json* it = member(zones_change, "add")) {
    json::ZonesParse parsed = json::ParseZones(*it, "zones.add", *projection_);
    fields.Add(std::move(parsed.errors));
    for (std::size_t k = 0; k < parsed.obstacles.size(); ++k) {
      next.obstacles.push_back(std::move(parsed.obstacles[k]));
      next.zones.push_back(std::move(parsed.zone_names[k]));
      sources.push_back(std::move(parsed.sources[k]));
    }
  }
  if (errors.size() > before) return std::nullopt;
  // The same checks as a create's: the session's settings, UAVs and the new obstacles together.
  Scenario scenario = ScenarioOf(controller_.settings());
  scenario.stall_steps = stall_steps_;
  for (const ControlledUav& u : controller_.uavs()) scenario.uavs.push_back(u.spec);
  scenario.obstacles = next.obstacles;
  ValidationLimits limits;
  limits.max_uavs = std::max(max_uavs_, static_cast<int>(scenario.uavs.size()));
  for (FieldError& error : Validate(scenario, limits, {}, ValidationScope::kSession)) {
    error.path = json::InputPaths(error.path, kept, sources);
    error.message = json::InputPaths(error.message, kept, sources);
    errors.push_back(std::move(error));
  }
  if (errors.size() > before) return std::nullopt;
  return next;
}

PatchAnswer Session::Patch(const nlohmann::json& body) {
  PatchAnswer answer;
  Fields fields(answer.errors, projection_.get());
  if (!fields.Object(body, "", {"join", "leave", "targets", "obstacles", "zones"})) return answer;
  if (!body.contains("join") && !body.contains("leave") && !body.contains("targets") && !body.contains("obstacles") &&
      !body.contains("zones")) {
    fields.Fail("(document)", "must contain at least one of join, leave, targets, obstacles, zones");
    return answer;
  }
  std::optional<Airspace> airspace;
  if (body.contains("obstacles") || body.contains("zones")) airspace = PatchedAirspace(body, answer.errors);
  // The session's settings, which a joining UAV and a new target are checked against.
  const Scenario settings_scenario = ScenarioOf(controller_.settings());
  const std::vector<ControlledUav>& uavs = controller_.uavs();
  std::set<std::string> leaving;
  if (const auto it = body.find("leave"); it != body.end()) {
    if (!it->is_array()) fields.Fail("leave", "must be an array of UAV ids (got " + TypeName(*it) + ")");
    else
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string at = "leave[" + std::to_string(i) + "]";
        const Json& id = (*it)[i];
        if (!id.is_string()) fields.Fail(at, "must be a UAV id string (got " + TypeName(id) + ")");
        else if (controller_.FindSlot(id.get<std::string>()) < 0)
          fields.Fail(at, "names no UAV of this session (got " + Quoted(id.get<std::string>()) + ")");
        else if (!leaving.insert(id.get<std::string>()).second) fields.Fail(at, "repeats " + Quoted(id.get<std::string>()));
      }
  }
  // A joining UAV may take the id of one leaving in the same patch.
  std::set<std::string> taken;
  for (const ControlledUav& u : uavs)
    if (!leaving.count(u.spec.id)) taken.insert(u.spec.id);
  std::vector<UavSpec> joining;
  if (const auto it = body.find("join"); it != body.end()) {
    if (!it->is_array()) fields.Fail("join", "must be an array of UAV objects (got " + TypeName(*it) + ")");
    else
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string at = "join[" + std::to_string(i) + "]";
        const Json& uav = (*it)[i];
        json::UavParse parsed = json::ParseSessionUav(uav, at, settings_scenario, projection_.get());
        fields.Add(std::move(parsed.errors));
        const auto id = uav.is_object() ? uav.find("id") : uav.end();
        if (id != uav.end() && id->is_string() && !id->get<std::string>().empty() &&
            !taken.insert(id->get<std::string>()).second) {
          fields.Fail(at + ".id", "must be unique (" + Quoted(id->get<std::string>()) + " is already used)");
          continue;
        }
        if (parsed.uav) joining.push_back(std::move(*parsed.uav));
      }
    const long long after = static_cast<long long>(uavs.size() - leaving.size()) + (it->is_array() ? it->size() : 0);
    if (after > max_uavs_)
      fields.Fail("join", "would give the session " + std::to_string(after) + " UAVs; the limit is " + std::to_string(max_uavs_));
  }
  struct NewTarget {
    std::string id;
    Vec2 target;
    double z = 0.0;  // 3D only
  };
  std::vector<NewTarget> targets;
  if (const auto it = body.find("targets"); it != body.end()) {
    if (!it->is_array()) {
      fields.Fail("targets", "must be an array of {\"id\", \"target\"} objects (got " + TypeName(*it) + ")");
    } else {
      std::set<std::string> seen;
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string at = "targets[" + std::to_string(i) + "]";
        const Json& entry = (*it)[i];
        if (!fields.Object(entry, at, {"id", "target"})) continue;
        const auto id = entry.find("id");
        std::string name;
        if (id == entry.end()) fields.Fail(at + ".id", "is required");
        else if (!id->is_string()) fields.Fail(at + ".id", "must be a string (got " + TypeName(*id) + ")");
        else if (controller_.FindSlot(name = id->get<std::string>()) < 0 || leaving.count(name))
          fields.Fail(at + ".id", "names no UAV that stays in this session (got " + Quoted(name) + ")");
        else if (!seen.insert(name).second) fields.Fail(at + ".id", "repeats " + Quoted(name));
        const auto target = entry.find("target");
        std::optional<Vec2> p;
        double z = 0.0;
        if (target == entry.end()) {
          fields.Fail(at + ".target", "is required");
        } else if (three_d_) {
          if (const auto target3 = fields.Triple(*target, at + ".target", false)) {
            p = target3->first;
            z = target3->second;
          }
        } else {
          p = fields.Pair(*target, at + ".target");
        }
        const int slot = name.empty() ? -1 : controller_.FindSlot(name);
        if (!p || slot < 0 || leaving.count(name)) continue;
        if (!uavs[static_cast<std::size_t>(slot)].spec.cooperative) {
          fields.Fail(at + ".id", "names a non-cooperative UAV (" + Quoted(name) + "): it takes no target");
          continue;
        }
        // The UAV with its new target passes the one check of a UAV spec.
        UavSpec moved = uavs[static_cast<std::size_t>(slot)].spec;
        moved.target = *p;
        moved.target_z = z;
        std::vector<FieldError> errors = ValidateSessionUav(moved, at, settings_scenario);
        if (errors.empty()) targets.push_back({name, *p, z});
        fields.Add(std::move(errors));
      }
    }
  }
  if (!answer.errors.empty()) return answer;
  if (airspace) {
    controller_.SetObstacles(airspace->obstacles);
    obstacle_zones_ = std::move(airspace->zones);
  }
  // A joining UAV, or one with a new target, has no mark yet: its next command is progress.
  for (const std::string& id : leaving) {
    const int slot = controller_.FindSlot(id);
    controller_.Leave(slot);
    stall_detector_.Leave(slot);
    uav_risk_.erase(id);
  }
  for (const UavSpec& u : joining) {
    controller_.Join(u);
    stall_detector_.Join();
  }
  for (const NewTarget& t : targets) {
    const int slot = controller_.FindSlot(t.id);
    if (three_d_) controller_.Retarget(slot, t.target, t.z);
    else controller_.Retarget(slot, t.target);
    stall_detector_.Unmark(slot);
  }
  return answer;
}

json::Document Session::State() const {
  const ControllerSettings& settings = controller_.settings();
  json::Document out;
  out["id"] = id_;
  out["name"] = name_;
  if (frame_) out["frame"] = {{"origin", Point(Vec2(frame_->lon, frame_->lat))}};
  out["next_step"] = next_step();
  if (!settings.mission_risk) out["epsilon"] = settings.epsilon;
  out["tau"] = settings.tau;
  out["arrival_tolerance"] = settings.arrival_tolerance;
  out["stall_steps"] = stall_steps_;
  out["arrival_priority"] = settings.arrival_priority;
  if (settings.step_deadline) out["step_deadline"] = *settings.step_deadline;
  out["planner"] = json::PlannerSettingsToJson(settings.planner, settings.planner.step_time_limit);
  out["filter"] = {{"process_noise", settings.filter.process_noise}};
  if (settings.filter.intruder_process_noise != FilterSettings{}.intruder_process_noise)
    out["filter"]["intruder_process_noise"] = settings.filter.intruder_process_noise;
  if (settings.filter.fix_monitor) out["filter"]["fix_monitor"] = true;
  if (settings.filter.preflight_fixes != 1) out["filter"]["preflight_fixes"] = settings.filter.preflight_fixes;
  if (all_pairs_) out["pairs"] = "all";
  if (three_d_) {
    out["dimensions"] = 3;
    out["altitude"] = {{"min", settings.altitude.min}, {"max", settings.altitude.max}};
  }
  if (HasAirspace()) {
    out["obstacle_epsilon"] = settings.obstacle_epsilon;
    out["obstacles"] = ObstaclesToJson(settings.obstacles, projection_.get());
  }
  if (frame_) {
    // The active zones by name, each once, in the order of their first obstacle.
    json::Document zones = json::Document::array();
    std::set<std::string> listed;
    for (const std::string& zone : obstacle_zones_)
      if (!zone.empty() && listed.insert(zone).second) zones.push_back(zone);
    out["zones"] = std::move(zones);
  }
  json::Document list = json::Document::array();
  for (const ControlledUav& u : controller_.uavs()) {
    json::Document entry = UavToJson(u.spec, projection_.get(), three_d_);
    entry["state"] = !u.active ? "arrived" : u.initialized ? "flying" : "awaiting_first_fix";
    if (!u.spec.cooperative && u.initialized) entry["velocity_estimate"] = Point(u.filter.Velocity());
    if (u.initialized) {
      entry["estimate"] = three_d_ ? Position(u.filter.Position(), u.vertical.Position()) : Position(u.filter.Position());
      entry["covariance"] = Covariance(u.filter.covariance().topLeftCorner<2, 2>());
      if (three_d_) entry["altitude_variance"] = json::Number(u.vertical.PositionVariance());
    } else {
      entry["estimate"] = nullptr;
      entry["covariance"] = nullptr;
      if (three_d_) entry["altitude_variance"] = nullptr;
    }
    entry["last_velocity"] = three_d_ ? Point(u.last_velocity, u.last_velocity_z) : Point(u.last_velocity);
    if (u.spec.cooperative) {
      const auto risk = uav_risk_.find(u.spec.id);
      entry["risk"] = json::Number(risk == uav_risk_.end() ? 0.0 : risk->second);
    }
    list.push_back(std::move(entry));
  }
  out["uavs"] = std::move(list);
  out["risk"] = {{"total", json::Number(risk_total_)}, {"over_epsilon", risk_over_epsilon_},
                 {"first_over_epsilon", first_over_epsilon_ ? json::Document(json::Number(*first_over_epsilon_)) : json::Document(nullptr)}};
  if (settings.mission_risk)
    out["risk"]["budget"] = {{"mission", json::Number(*settings.mission_risk)},
                             {"remaining", json::Number(budget_remaining_.value_or(*settings.mission_risk))},
                             {"overrun", json::Number(budget_overrun_)},
                             {"kept", risk_total_ <= *settings.mission_risk},
                             {"not_kept", budget_not_kept_}};
  out["all_arrived"] = controller_.AllArrived();
  out["status"] = Status();
  out["stalled_steps"] = stalled_steps_;
  return out;
}

}  // namespace ecaso::live
