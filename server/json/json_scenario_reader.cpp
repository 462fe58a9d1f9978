// Scenario JSON -> Scenario, collecting every problem with its JSON path.
#include "json_codec.h"
#include "json_bounded.h"

#include "ecaso/enum_names.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <utility>

namespace ecaso::json {
namespace {

using nlohmann::json;

// The reader's bounds for int fields, inside int's range; Validate() then applies each field's own.
constexpr long long kIntFieldMin = -1000000000;
constexpr std::uint64_t kIntFieldMax = 1000000000;

std::string TypeName(const json& value) {
  if (value.is_number()) return "number";
  return value.type_name();
}

class Reader {
 public:
  explicit Reader(std::vector<FieldError>& errors) : errors_(errors) {}

  void Fail(const std::string& path, const std::string& what) {
    errors_.Add({path, path + " " + what});
    failed_paths_.insert(path);
  }
  /// Appends the counts of the errors beyond the cap; once, after the last Fail().
  void Close() { errors_.Close(); }
  // Whether `path` or a field holding it (a prefix ending before '.' or '[') has failed: one set
  // lookup per level, so a fleet with an error in every UAV stays O(K log K).
  bool HasFailed(const std::string& path) const {
    if (failed_paths_.empty()) return false;
    for (std::size_t end = 0; end <= path.size(); ++end)
      if ((end == path.size() || path[end] == '.' || path[end] == '[') && failed_paths_.count(path.substr(0, end)))
        return true;
    return false;
  }

  bool Object(const json& value, const std::string& path, std::initializer_list<const char*> allowed) {
    if (!value.is_object()) {
      Fail(path.empty() ? "(document)" : path, "must be a JSON object (got " + TypeName(value) + ")");
      return false;
    }
    for (const std::string& at : UnknownKeyPaths(value, path, allowed)) Fail(at, "is not a known key");
    return true;
  }

  static std::string Join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

  const json* Find(const json& object, const char* key) const {
    auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  void Number(const json& object, const char* key, const std::string& path, double& out) {
    const json* value = Find(object, key);
    if (!value) return;
    if (!value->is_number()) return Fail(Join(path, key), "must be a number (got " + TypeName(*value) + ")");
    out = value->get<double>();
  }

  void OptionalNumber(const json& object, const char* key, const std::string& path, std::optional<double>& out) {
    const json* value = Find(object, key);
    if (!value || value->is_null()) return;
    double number = 0.0;
    Number(object, key, path, number);
    if (!HasFailed(Join(path, key))) out = number;
  }

  // Integers are read exactly: a literal beyond the field's range (2^64 for seed) is a named
  // error, never a wrap. Integral floats such as 1e3 are accepted, as JSON does not tell them apart.
  template <typename Int>
  void Integer(const json& object, const char* key, const std::string& path, Int& out, long long low,
               std::uint64_t high) {
    const json* value = Find(object, key);
    if (!value) return;
    const std::string at = Join(path, key);
    if (!value->is_number()) return Fail(at, "must be an integer (got " + TypeName(*value) + ")");
    const auto out_of_range = [&] {
      Fail(at, "must be an integer between " + std::to_string(low) + " and " + std::to_string(high) + " (got " +
                   Excerpt(*value) + ")");
    };
    if (value->is_number_unsigned()) {
      const auto number = value->get<std::uint64_t>();
      if (number > high || (low > 0 && number < static_cast<std::uint64_t>(low))) return out_of_range();
      out = static_cast<Int>(number);
      return;
    }
    if (value->is_number_integer()) {
      const auto number = value->get<std::int64_t>();
      if (number < low || (number >= 0 && static_cast<std::uint64_t>(number) > high)) return out_of_range();
      out = static_cast<Int>(number);
      return;
    }
    const double number = value->get<double>();
    if (!std::isfinite(number) || std::floor(number) != number)
      return Fail(at, "must be an integer (got " + Excerpt(*value) + ")");
    // 2^64 itself rounds to the same double as 2^64 - 1, so compare against 2^64 strictly.
    constexpr double kTwoTo64 = 18446744073709551616.0;
    if (number < static_cast<double>(low) || number >= kTwoTo64 || number > static_cast<double>(high))
      return out_of_range();
    out = static_cast<Int>(number);
  }

  void Bool(const json& object, const char* key, const std::string& path, bool& out) {
    const json* value = Find(object, key);
    if (!value) return;
    if (!value->is_boolean()) return Fail(Join(path, key), "must be true or false (got " + TypeName(*value) + ")");
    out = value->get<bool>();
  }

  void String(const json& object, const char* key, const std::string& path, std::string& out) {
    const json* value = Find(object, key);
    if (!value) return;
    if (!value->is_string()) return Fail(Join(path, key), "must be a string (got " + TypeName(*value) + ")");
    out = value->get<std::string>();
  }

  void Point(const json& object, const char* key, const std::string& path, Vec2& out, bool required) {
    const json* value = Find(object, key);
    const std::string at = Join(path, key);
    // A point that failed is NaN, so no later check (overlapping starts) counts it.
    if (!value) {
      if (required) {
        out = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
        Fail(at, "is required");
      }
      return;
    }
    if (!value->is_array() || value->size() != 2 || !(*value)[0].is_number() || !(*value)[1].is_number()) {
      out = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
      return Fail(at, projection_ ? "must be an array of two numbers [lon, lat] in degrees"
                              : "must be an array of two numbers [x, y] in m");
    }
    if (!projection_) {
      out = Vec2((*value)[0].get<double>(), (*value)[1].get<double>());
      return;
    }
    const double lon = (*value)[0].get<double>(), lat = (*value)[1].get<double>();
    if (const std::string problem = LonLatProblem(lon, lat); !problem.empty()) {
      out = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
      return Fail(at, problem);
    }
    out = projection_->ToLocal(lon, lat);
    if (const double distance = out.norm(); !(distance <= kMaxFrameDistance)) {
      out = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
      return Fail(at, "lies " + std::to_string(std::llround(distance / 1000.0)) +
                          " km from frame.origin; at most " + std::to_string(std::llround(kMaxFrameDistance / 1000.0)) +
                          " km is allowed, as the local plane's error grows with distance");
    }
  }

  /// Positions read after this are [lon, lat] in degrees, converted to the frame's local metres.
  void UseProjection(const GeoProjection* projection) { projection_ = projection; }

  // The names come from the enum's one table (ecaso/enum_names.h).
  template <typename Enum>
  void Choice(const json& object, const char* key, const std::string& path, Enum& out) {
    const json* value = Find(object, key);
    if (!value) return;
    if (value->is_string()) {
      if (const std::optional<Enum> choice = FromString<Enum>(value->get<std::string>())) {
        out = *choice;
        return;
      }
    }
    std::string names;
    for (const std::string& name : NamesOf<Enum>()) names += std::string(names.empty() ? "" : ", ") + "\"" + name + "\"";
    Fail(Join(path, key), "must be one of " + names + " (got " + Excerpt(*value) + ")");
  }

 private:
  CappedErrors errors_;
  std::set<std::string> failed_paths_;
  const GeoProjection* projection_ = nullptr;
};

std::optional<GeoFrame> ReadFrame(Reader& r, const json& value) {
  if (!r.Object(value, "frame", {"origin"})) return std::nullopt;
  const auto origin = value.find("origin");
  if (origin == value.end()) {
    r.Fail("frame.origin", "is required");
    return std::nullopt;
  }
  if (!origin->is_array() || origin->size() != 2 || !(*origin)[0].is_number() || !(*origin)[1].is_number()) {
    r.Fail("frame.origin", "must be an array of two numbers [lon, lat] in degrees");
    return std::nullopt;
  }
  const GeoFrame frame{(*origin)[0].get<double>(), (*origin)[1].get<double>()};
  if (const std::string problem = LonLatProblem(frame.lon, frame.lat); !problem.empty()) {
    r.Fail("frame.origin", problem);
    return std::nullopt;
  }
  return frame;
}

void ReadPlanner(Reader& r, const json& value, PlannerSettings& p) {
  if (!r.Object(value, "planner",
                {"method", "separation", "miqp_solver", "faces", "uncertainty", "chance_formula", "margin", "step_time_limit",
                 "max_iterations", "node_limit", "tree_iteration_limit", "roundabout_deg", "direction_correction",
                 "look_ahead", "swap_plan", "rules"}))
    return;
  r.Choice(value, "method", "planner", p.method);
  r.Choice(value, "separation", "planner", p.separation);
  r.Choice(value, "miqp_solver", "planner", p.miqp_solver);
  r.Choice(value, "uncertainty", "planner", p.uncertainty);
  r.Choice(value, "chance_formula", "planner", p.chance_formula);
  r.Integer(value, "faces", "planner", p.faces, kIntFieldMin, kIntFieldMax);
  r.Number(value, "margin", "planner", p.margin);
  r.OptionalNumber(value, "step_time_limit", "planner", p.step_time_limit);
  r.Integer(value, "max_iterations", "planner", p.max_iterations, kIntFieldMin, kIntFieldMax);
  r.Integer(value, "node_limit", "planner", p.node_limit, kIntFieldMin, kIntFieldMax);
  r.Integer(value, "tree_iteration_limit", "planner", p.tree_iteration_limit, kIntFieldMin, kIntFieldMax);
  r.Number(value, "roundabout_deg", "planner", p.roundabout_deg);
  r.Number(value, "look_ahead", "planner", p.look_ahead);
  r.Bool(value, "swap_plan", "planner", p.swap_plan);
  if (const auto it = value.find("rules"); it != value.end()) {
    if (r.Object(*it, "planner.rules", {"single_fix", "young_filter", "critical_path", "swap_look_ahead", "stall_rule",
                                         "sides_unknown", "no_closing_rows"})) {
      RuleSwitches& s = p.rules;
      r.Bool(*it, "single_fix", "planner.rules", s.single_fix);
      r.Bool(*it, "young_filter", "planner.rules", s.young_filter);
      r.Bool(*it, "critical_path", "planner.rules", s.critical_path);
      r.Bool(*it, "swap_look_ahead", "planner.rules", s.swap_look_ahead);
      r.Bool(*it, "stall_rule", "planner.rules", s.stall_rule);
      r.Bool(*it, "sides_unknown", "planner.rules", s.sides_unknown);
      r.Bool(*it, "no_closing_rows", "planner.rules", s.no_closing_rows);
    }
  }
  r.Choice(value, "direction_correction", "planner", p.direction_correction);
}

void ReadUav(Reader& r, const json& value, const std::string& at, UavSpec& u, ValidationScope scope) {
  if (!r.Object(value, at, {"id", "start", "target", "radius", "sigma", "v_max"})) {
    u.start = u.target = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());  // as a failed point
    return;
  }
  if (!value.contains("id")) r.Fail(at + ".id", "is required");
  r.String(value, "id", at, u.id);
  r.Point(value, "start", at, u.start, scope == ValidationScope::kMission);
  r.Point(value, "target", at, u.target, true);
  r.Number(value, "radius", at, u.radius);
  r.Number(value, "sigma", at, u.sigma);
  r.Number(value, "v_max", at, u.v_max);
}

}  // namespace

ScenarioParse ParseScenario(const nlohmann::json& document, const ValidationLimits& limits, ValidationScope scope) {
  ScenarioParse out;
  Reader r(out.errors);
  Scenario s;
  // A session has no world: no seed, step limit, area or output of its own, and works in metres.
  const bool read = scope == ValidationScope::kMission
                        ? r.Object(document, "", {"name", "epsilon", "tau", "seed", "max_steps", "arrival_tolerance", "stall_steps",
                                                  "arrival_priority", "area", "planner", "filter", "output", "uavs", "frame"})
                        : r.Object(document, "", {"name", "epsilon", "tau", "arrival_tolerance", "stall_steps", "arrival_priority",
                                                  "planner", "filter", "uavs", "frame"});
  if (!read) return out;
  if (scope == ValidationScope::kSession && document.contains("frame")) {
    r.Fail("frame", "is not supported by live sessions: send fixes and targets in local metres");
    return out;
  }
  std::optional<GeoProjection> projection;
  if (const auto it = document.find("frame"); it != document.end() && !it->is_null()) {
    out.frame = ReadFrame(r, *it);
    if (out.frame) projection.emplace(*out.frame);
  }
  // Without a valid origin, [lon, lat] positions cannot be read as metres: they are not checked.
  const bool frame_failed = document.contains("frame") && !document.at("frame").is_null() && !out.frame;
  if (projection) r.UseProjection(&*projection);
  std::optional<Area> geo_area;  // the [lon, lat] box of a geodetic scenario's area
  r.String(document, "name", "", s.name);
  r.Number(document, "epsilon", "", s.epsilon);
  r.Number(document, "tau", "", s.tau);
  r.Integer(document, "seed", "", s.seed, 0, std::numeric_limits<std::uint64_t>::max());
  r.Integer(document, "max_steps", "", s.max_steps, kIntFieldMin, kIntFieldMax);
  r.Number(document, "arrival_tolerance", "", s.arrival_tolerance);
  r.Integer(document, "stall_steps", "", s.stall_steps, kIntFieldMin, kIntFieldMax);
  r.Bool(document, "arrival_priority", "", s.arrival_priority);
  if (const auto it = document.find("area"); it != document.end() && !it->is_null()) {
    if (r.Object(*it, "area", {"min", "max"})) {
      Area area;
      r.Point(*it, "min", "area", area.min, true);
      r.Point(*it, "max", "area", area.max, true);
      // A corner that failed (absent, malformed, out of range) is NaN: there is no box to read then.
      if (projection && area.min.allFinite() && area.max.allFinite()) {
        // The area is the [lon, lat] box; the engine gets an east-north rectangle around it.
        const Vec2 min((*it)["min"][0].get<double>(), (*it)["min"][1].get<double>());
        const Vec2 max((*it)["max"][0].get<double>(), (*it)["max"][1].get<double>());
        if (max.x() > min.x() && max.y() > min.y()) {
          geo_area = Area{min, max};
          area = projection->BoundsOf(min, max);
        } else {
          r.Fail("area.max", "must exceed area.min in lon and in lat");
        }
      }
      if (!r.HasFailed("area")) s.area = area;
    }
  }
  if (const auto it = document.find("planner"); it != document.end()) ReadPlanner(r, *it, s.planner);
  if (const auto it = document.find("filter"); it != document.end())
    if (r.Object(*it, "filter", {"process_noise"})) r.Number(*it, "process_noise", "filter", s.filter.process_noise);
  if (const auto it = document.find("output"); it != document.end()) {
    if (r.Object(*it, "output", {"trajectories", "diagnostics", "rules"})) {
      r.Bool(*it, "trajectories", "output", s.output.trajectories);
      r.Bool(*it, "diagnostics", "output", s.output.diagnostics);
      r.Bool(*it, "rules", "output", s.output.rules);
    }
  }
  const auto uavs = document.find("uavs");
  if (uavs == document.end()) {
    r.Fail("uavs", "is required");
  } else if (!uavs->is_array()) {
    r.Fail("uavs", "must be an array of UAV objects (got " + TypeName(*uavs) + ")");
  } else if (static_cast<long long>(uavs->size()) > limits.max_uavs) {
    r.Fail("uavs", "must list at most " + std::to_string(limits.max_uavs) + " UAVs (got " +
                       std::to_string(uavs->size()) + ")");
  } else {
    s.uavs.resize(uavs->size());
    for (std::size_t i = 0; i < uavs->size(); ++i)
      ReadUav(r, (*uavs)[i], "uavs[" + std::to_string(i) + "]", s.uavs[i], scope);
    if (geo_area) {
      // 1e-9 degrees (0.1 mm) covers the round trip's rounding, so a point on the box's edge is inside.
      const auto inside = [&](const Vec2& local) {
        const Vec2 p = projection->ToLonLat(local);
        return (p.array() >= geo_area->min.array() - 1e-9).all() && (p.array() <= geo_area->max.array() + 1e-9).all();
      };
      for (std::size_t i = 0; i < s.uavs.size(); ++i) {
        const std::string at = "uavs[" + std::to_string(i) + "]";
        if (s.uavs[i].start.allFinite() && !inside(s.uavs[i].start)) r.Fail(at + ".start", "must lie inside area");
        if (s.uavs[i].target.allFinite() && !inside(s.uavs[i].target)) r.Fail(at + ".target", "must lie inside area");
      }
    }
  }
  r.Close();
  // Semantic checks on what parsed; a field already reported for its type is not reported twice.
  // Positions are not metres without a valid origin, so they wait until it is fixed.
  if (!frame_failed) {
    for (FieldError& error : Validate(s, limits, [&r](const std::string& path) { return r.HasFailed(path); }, scope))
      out.errors.push_back(std::move(error));
  }
  if (out.errors.empty()) out.scenario = std::move(s);
  return out;
}

UavParse ParseSessionUav(const nlohmann::json& value, const std::string& path) {
  UavParse out;
  Reader r(out.errors);
  UavSpec u;
  ReadUav(r, value, path, u, ValidationScope::kSession);
  r.Close();
  for (FieldError& error : ValidateUav(u, path, [&r](const std::string& at) { return r.HasFailed(at); }))
    out.errors.push_back(std::move(error));
  if (out.errors.empty()) out.uav = std::move(u);
  return out;
}

namespace {

void LayOver(nlohmann::json& document, const nlohmann::json& overrides) {
  for (const auto& [key, value] : overrides.items()) {
    const auto it = document.find(key);
    if (!value.is_object() || it == document.end()) document[key] = value;
    else if (it->is_object()) LayOver(*it, value);
  }
}

}  // namespace

ScenarioParse ParseScenarioText(const std::string& text, const ValidationLimits& limits,
                                const nlohmann::json& overrides) {
  JsonParse parsed = ParseJsonBounded(text);
  if (!parsed.document) {
    ScenarioParse out;
    out.malformed_json = parsed.failure == JsonFailure::kMalformed;
    out.json_failure = parsed.failure;
    out.errors = std::move(parsed.errors);
    return out;
  }
  if (overrides.is_object() && parsed.document->is_object()) LayOver(*parsed.document, overrides);
  return ParseScenario(*parsed.document, limits);
}

}  // namespace ecaso::json
