#include "live_session.h"

#include "json_bounded.h"

#include <algorithm>
#include <cmath>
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
  explicit Fields(std::vector<FieldError>& errors) : errors_(errors) {}

  void Fail(const std::string& path, const std::string& what) { errors_.push_back({path, path + " " + what}); }

  bool Object(const Json& value, const std::string& path, std::initializer_list<const char*> allowed) {
    if (!value.is_object()) {
      Fail(path.empty() ? "(document)" : path, "must be a JSON object (got " + TypeName(value) + ")");
      return false;
    }
    for (const std::string& at : json::UnknownKeyPaths(value, path, allowed)) Fail(at, "is not a known key");
    return true;
  }

  // A finite [x, y] within kMaxCoordinateMetres.
  std::optional<Vec2> Point(const Json& value, const std::string& path) {
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
      Fail(path, "must be an array of two numbers [x, y] in m");
      return std::nullopt;
    }
    const Vec2 p(value[0].get<double>(), value[1].get<double>());
    if (!p.allFinite() || std::abs(p.x()) > kMaxCoordinateMetres || std::abs(p.y()) > kMaxCoordinateMetres) {
      Fail(path, "must have finite coordinates of at most " + Format(kMaxCoordinateMetres) + " m in magnitude");
      return std::nullopt;
    }
    return p;
  }

  void Quantity(const Json& object, const char* key, const std::string& path, double& out) {
    const auto it = object.find(key);
    if (it == object.end()) return;
    const std::string at = path + "." + key;
    if (!it->is_number()) return Fail(at, "must be a number (got " + TypeName(*it) + ")");
    const double value = it->get<double>();
    if (!(value > 0.0) || !(value <= kMaxUavQuantity))
      return Fail(at, "must be > 0 and at most " + Format(kMaxUavQuantity) + " (got " + it->dump() + ")");
    out = value;
  }

  // A UAV of a create or join document; ids must be non-empty and not in `taken`.
  std::optional<UavSpec> Uav(const Json& value, const std::string& at, std::set<std::string>& taken) {
    const std::size_t before = errors_.size();
    if (!Object(value, at, {"id", "start", "target", "radius", "sigma", "v_max"})) return std::nullopt;
    UavSpec u;
    const auto id = value.find("id");
    if (id == value.end()) Fail(at + ".id", "is required");
    else if (!id->is_string() || id->get<std::string>().empty()) Fail(at + ".id", "must be a non-empty string");
    else if (!taken.insert(id->get<std::string>()).second)
      Fail(at + ".id", "must be unique (" + Quoted(id->get<std::string>()) + " is already used)");
    else u.id = id->get<std::string>();
    // Optional: the first fix initialises the filter. A declared start lets a symmetric swap
    // fly a swap plan from it (docs/method.md, "Swap plan"), and a scenario's UAV list can be
    // sent as it is.
    if (const auto start = value.find("start"); start != value.end())
      if (const std::optional<Vec2> p = Point(*start, at + ".start")) u.start = *p;
    if (const auto target = value.find("target"); target == value.end()) Fail(at + ".target", "is required");
    else if (const std::optional<Vec2> p = Point(*target, at + ".target")) u.target = *p;
    Quantity(value, "radius", at, u.radius);
    Quantity(value, "sigma", at, u.sigma);
    Quantity(value, "v_max", at, u.v_max);
    if (errors_.size() != before) return std::nullopt;
    return u;
  }

 private:
  std::vector<FieldError>& errors_;
};

json::Document Point(const Vec2& p) { return json::Document::array({json::Number(p.x()), json::Number(p.y())}); }

json::Document Covariance(const Eigen::Matrix2d& c) {
  return json::Document::array({json::Document::array({json::Number(c(0, 0)), json::Number(c(0, 1))}),
                                json::Document::array({json::Number(c(1, 0)), json::Number(c(1, 1))})});
}

json::Document UavToJson(const UavSpec& u) {
  json::Document out;
  out["id"] = u.id;
  out["target"] = Point(u.target);
  out["radius"] = u.radius;
  out["sigma"] = u.sigma;
  out["v_max"] = u.v_max;
  return out;
}

}  // namespace

const char* AsString(StepOutcome outcome) {
  switch (outcome) {
    case StepOutcome::kAnswered: return "answered";
    case StepOutcome::kReplayed: return "replayed";
    case StepOutcome::kOutOfOrder: return "out_of_order";
    case StepOutcome::kInvalid: return "invalid";
  }
  return "unknown";
}

SessionSpecParse ParseSessionSpec(const nlohmann::json& document, int max_uavs) {
  SessionSpecParse out;
  Fields fields(out.errors);
  if (!fields.Object(document, "", {"name", "epsilon", "tau", "arrival_tolerance", "planner", "filter", "uavs", "frame"}))
    return out;
  if (document.contains("frame"))
    fields.Fail("frame", "is not supported by live sessions: send fixes and targets in local metres");
  // The shared settings pass the scenario reader, with one placeholder UAV whose errors are
  // not the client's; the session's own UAVs are read below.
  Json settings = Json::object();
  for (const char* key : {"name", "epsilon", "tau", "arrival_tolerance", "planner", "filter"})
    if (const auto it = document.find(key); it != document.end()) settings[key] = *it;
  // Its target lies just beyond arrival_tolerance, and it may fly fast and long, so that no rule on
  // the distance to cover (more than the tolerance, reachable within max_steps) can fail for it.
  double tolerance = 0.1;
  if (const auto it = document.find("arrival_tolerance");
      it != document.end() && it->is_number() && std::isfinite(it->get<double>()) && it->get<double>() >= 0.0)
    tolerance = std::min(it->get<double>(), 1e6);
  settings["max_steps"] = 100000;
  settings["uavs"] = Json::array({{{"id", "placeholder"},
                                   {"start", {0.0, 0.0}},
                                   {"target", {tolerance * (1.0 + 1e-9) + 1e-6, 0.0}},
                                   {"v_max", 1000.0}}});
  json::ScenarioParse scenario = json::ParseScenario(settings);
  for (FieldError& error : scenario.errors)
    if (error.path.rfind("uavs", 0) != 0) out.errors.push_back(std::move(error));

  std::vector<UavSpec> uavs;
  const auto list = document.find("uavs");
  if (list == document.end()) {
    fields.Fail("uavs", "is required");
  } else if (!list->is_array() || list->empty()) {
    fields.Fail("uavs", "must be a non-empty array of UAV objects");
  } else if (static_cast<long long>(list->size()) > max_uavs) {
    fields.Fail("uavs", "must list at most " + std::to_string(max_uavs) + " UAVs (got " + std::to_string(list->size()) + ")");
  } else {
    std::set<std::string> ids;
    for (std::size_t i = 0; i < list->size(); ++i)
      if (auto u = fields.Uav((*list)[i], "uavs[" + std::to_string(i) + "]", ids)) uavs.push_back(std::move(*u));
  }
  if (!out.errors.empty() || !scenario.scenario) return out;
  SessionSpec spec;
  spec.name = scenario.scenario->name;
  spec.settings = ControllerSettingsOf(*scenario.scenario);
  spec.uavs = std::move(uavs);
  out.spec = std::move(spec);
  return out;
}

json::Document SessionSpecToJson(const SessionSpec& spec) {
  json::Document out;
  out["name"] = spec.name;
  out["epsilon"] = spec.settings.epsilon;
  out["tau"] = spec.settings.tau;
  out["arrival_tolerance"] = spec.settings.arrival_tolerance;
  out["planner"] = json::PlannerSettingsToJson(spec.settings.planner, spec.settings.planner.step_time_limit);
  out["filter"] = {{"process_noise", spec.settings.filter.process_noise}};
  json::Document uavs = json::Document::array();
  for (const UavSpec& u : spec.uavs) uavs.push_back(UavToJson(u));
  out["uavs"] = std::move(uavs);
  return out;
}

SessionSpec SessionSpecOf(const Scenario& scenario) {
  SessionSpec spec;
  spec.name = scenario.name;
  spec.settings = ControllerSettingsOf(scenario);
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

json::Document FixLogStep(int step, const std::vector<UavSpec>& uavs, const std::vector<std::optional<Vec2>>& fixes) {
  json::Document out;
  out["step"] = step;
  json::Document list = json::Document::array();
  for (std::size_t k = 0; k < uavs.size() && k < fixes.size(); ++k)
    if (fixes[k]) list.push_back({{"id", uavs[k].id}, {"position", Point(*fixes[k])}});
  out["fixes"] = std::move(list);
  return out;
}

Session::Session(std::string id, const SessionSpec& spec, int max_uavs)
    : id_(std::move(id)), name_(spec.name), max_uavs_(max_uavs), controller_(spec.settings, spec.uavs) {}

StepAnswer Session::Step(const nlohmann::json& body) {
  StepAnswer answer;
  answer.next_step = next_step();
  Fields fields(answer.errors);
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
    answer.outcome = StepOutcome::kOutOfOrder;
    answer.errors.clear();
    const std::string expected = std::to_string(next_step());
    if (*step == next_step() - 1)
      fields.Fail("step", "was already answered for a different body; only an identical resend is answered again, and the next step is " + expected);
    else
      fields.Fail("step", "must be the next step, " + expected + " (got " + std::to_string(*step) + ")");
    return answer;
  }

  const std::vector<ControlledUav>& uavs = controller_.uavs();
  fixes_.assign(uavs.size(), std::nullopt);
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
        if (!fields.Object(fix, at, {"id", "position"})) continue;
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
        if (position == fix.end()) fields.Fail(at + ".position", "is required");
        else p = fields.Point(*position, at + ".position");
        if (slot >= 0 && p) fixes_[slot] = *p;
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
  const StepReport& report = controller_.Step(fixes_);
  last_body_ = body;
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
  json::Document commands = json::Document::array();
  for (const UavCommand& c : report.commands) {
    json::Document entry;
    entry["id"] = uavs[c.slot].spec.id;
    entry["velocity"] = Point(c.velocity);
    entry["estimate"] = Point(c.estimate);
    entry["covariance"] = Covariance(c.covariance);
    entry["fix"] = c.had_fix;
    entry["arrived"] = c.arrived;
    commands.push_back(std::move(entry));
  }
  out["uavs"] = std::move(commands);
  json::Document pairs = json::Document::array();
  for (const ConflictPair& p : report.pairs) {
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
  out["solver"] = std::move(solver);
  out["rules"] = json::RulesFiredJson(report.rules_fired);
  out["all_arrived"] = controller_.AllArrived();
  return out;
}

PatchAnswer Session::Patch(const nlohmann::json& body) {
  PatchAnswer answer;
  Fields fields(answer.errors);
  if (!fields.Object(body, "", {"join", "leave", "targets"})) return answer;
  if (!body.contains("join") && !body.contains("leave") && !body.contains("targets")) {
    fields.Fail("(document)", "must contain at least one of join, leave, targets");
    return answer;
  }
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
      for (std::size_t i = 0; i < it->size(); ++i)
        if (auto u = fields.Uav((*it)[i], "join[" + std::to_string(i) + "]", taken)) joining.push_back(std::move(*u));
    const long long after = static_cast<long long>(uavs.size() - leaving.size()) + (it->is_array() ? it->size() : 0);
    if (after > max_uavs_)
      fields.Fail("join", "would give the session " + std::to_string(after) + " UAVs; the limit is " + std::to_string(max_uavs_));
  }
  std::vector<std::pair<std::string, Vec2>> targets;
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
        if (target == entry.end()) fields.Fail(at + ".target", "is required");
        else p = fields.Point(*target, at + ".target");
        if (p && !name.empty()) targets.emplace_back(name, *p);
      }
    }
  }
  if (!answer.errors.empty()) return answer;
  for (const std::string& id : leaving) controller_.Leave(controller_.FindSlot(id));
  for (const UavSpec& u : joining) controller_.Join(u);
  for (const auto& [id, target] : targets) controller_.Retarget(controller_.FindSlot(id), target);
  return answer;
}

json::Document Session::State() const {
  const ControllerSettings& settings = controller_.settings();
  json::Document out;
  out["id"] = id_;
  out["name"] = name_;
  out["next_step"] = next_step();
  out["epsilon"] = settings.epsilon;
  out["tau"] = settings.tau;
  out["arrival_tolerance"] = settings.arrival_tolerance;
  out["planner"] = json::PlannerSettingsToJson(settings.planner, settings.planner.step_time_limit);
  out["filter"] = {{"process_noise", settings.filter.process_noise}};
  json::Document list = json::Document::array();
  for (const ControlledUav& u : controller_.uavs()) {
    json::Document entry = UavToJson(u.spec);
    entry["state"] = !u.active ? "arrived" : u.initialized ? "flying" : "awaiting_first_fix";
    if (u.initialized) {
      entry["estimate"] = Point(u.filter.Position());
      entry["covariance"] = Covariance(u.filter.covariance().topLeftCorner<2, 2>());
    } else {
      entry["estimate"] = nullptr;
      entry["covariance"] = nullptr;
    }
    entry["last_velocity"] = Point(u.last_velocity);
    list.push_back(std::move(entry));
  }
  out["uavs"] = std::move(list);
  out["all_arrived"] = controller_.AllArrived();
  return out;
}

}  // namespace ecaso::live
