// Scenario JSON -> Scenario, collecting every problem with its JSON path.
#include "json_codec.h"
#include "json_bounded.h"
#include "obstacle_paths.h"

#include "ecaso/enum_names.h"

#include <cctype>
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
    PointValue(*value, at, out);
  }

  /// One position at `at`. `with_altitude`: a GeoJSON position, whose optional third number
  /// (altitude, RFC 7946 3.1.1) is ignored.
  void PointValue(const json& value_ref, const std::string& at, Vec2& out, bool with_altitude = false) {
    const json* value = &value_ref;
    const bool sized = value->is_array() && (value->size() == 2 || (with_altitude && value->size() == 3));
    if (!sized || !(*value)[0].is_number() || !(*value)[1].is_number() ||
        (value->size() == 3 && !(*value)[2].is_number())) {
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

  /// A UAV's position (start, target, waypoint): [x, y] or [x, y, z] m ([lon, lat] or [lon, lat,
  /// altitude m] in a frame), the same count throughout a scenario. The first one read (or an
  /// explicit `dimensions`) sets the count; a position with the other count fails at its path.
  void UavPointValue(const json& value, const std::string& at, Vec2& out, double& z) {
    const bool three = value.is_array() && value.size() == 3;
    if ((value.is_array() && value.size() != 2 && !three) || (three && !value[2].is_number())) {
      out = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
      return Fail(at, projection_ ? "must be an array of numbers [lon, lat] or [lon, lat, altitude]"
                                  : "must be an array of numbers [x, y] or [x, y, z] in m");
    }
    if (three) {
      PointValue(json::array({value[0], value[1]}), at, out);
      z = value[2].get<double>();
    } else {
      PointValue(value, at, out);
    }
    if (HasFailed(at)) return;
    const int count = three ? 3 : 2;
    if (!dimensions_) {
      dimensions_ = count;
      dimensions_source_ = at + " has " + std::to_string(count);
    } else if (count != *dimensions_) {
      out = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
      Fail(at, "has " + std::to_string(count) + " coordinates; this scenario is " + std::to_string(*dimensions_) + "D (" +
                   dimensions_source_ + ")");
    }
  }
  void UavPoint(const json& object, const char* key, const std::string& path, Vec2& out, double& z, bool required) {
    const json* value = Find(object, key);
    if (!value) return Point(object, key, path, out, required);
    UavPointValue(*value, Join(path, key), out, z);
  }
  /// An explicit `dimensions`: the count every UAV position must have.
  void SetDimensions(int dimensions, std::string source = {}) {
    dimensions_ = dimensions;
    dimensions_source_ = source.empty() ? "dimensions is " + std::to_string(dimensions) : std::move(source);
  }
  int dimensions() const { return dimensions_.value_or(2); }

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
  std::optional<int> dimensions_;
  std::string dimensions_source_;  // what set dimensions_, for the mixing error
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
                                         "sides_unknown", "no_closing_rows", "intruder", "opposed_flows"})) {
      RuleSwitches& s = p.rules;
      r.Bool(*it, "single_fix", "planner.rules", s.single_fix);
      r.Bool(*it, "young_filter", "planner.rules", s.young_filter);
      r.Bool(*it, "critical_path", "planner.rules", s.critical_path);
      r.Bool(*it, "swap_look_ahead", "planner.rules", s.swap_look_ahead);
      r.Bool(*it, "stall_rule", "planner.rules", s.stall_rule);
      r.Bool(*it, "sides_unknown", "planner.rules", s.sides_unknown);
      r.Bool(*it, "no_closing_rows", "planner.rules", s.no_closing_rows);
      r.Bool(*it, "intruder", "planner.rules", s.intruder);
      r.Bool(*it, "opposed_flows", "planner.rules", s.opposed_flows);
    }
  }
  r.Choice(value, "direction_correction", "planner", p.direction_correction);
}

void ReadUav(Reader& r, const json& value, const std::string& at, UavSpec& u, ValidationScope scope) {
  if (!r.Object(value, at, {"id", "start", "target", "radius", "sigma", "v_max", "waypoints", "on_arrival", "cooperative", "wind",
                            "lost_link", "sigma_vertical", "v_max_vertical"})) {
    u.start = u.target = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());  // as a failed point
    return;
  }
  if (!value.contains("id")) r.Fail(at + ".id", "is required");
  r.String(value, "id", at, u.id);
  r.Bool(value, "cooperative", at, u.cooperative);
  r.UavPoint(value, "start", at, u.start, u.start_z, scope == ValidationScope::kMission);
  // A non-cooperative UAV takes no commands: it needs no target (validation says where it must).
  if (u.cooperative || value.contains("target")) r.UavPoint(value, "target", at, u.target, u.target_z, true);
  else u.has_target = false;
  r.OptionalNumber(value, "sigma_vertical", at, u.sigma_vertical);
  if (value.contains("v_max_vertical")) {
    r.Number(value, "v_max_vertical", at, u.v_max_vertical);
    if (r.dimensions() != 3) r.Fail(at + ".v_max_vertical", "is for 3D scenarios only (give starts and targets 3 coordinates)");
  }
  r.Number(value, "radius", at, u.radius);
  r.Number(value, "sigma", at, u.sigma);
  r.Number(value, "v_max", at, u.v_max);
  if (const auto it = value.find("waypoints"); it != value.end()) {
    const std::string list = at + ".waypoints";
    if (!it->is_array()) {
      r.Fail(list, "must be an array of waypoint objects (got " + TypeName(*it) + ")");
    } else {
      u.waypoints.resize(it->size());
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string w = list + "[" + std::to_string(i) + "]";
        Waypoint& waypoint = u.waypoints[i];
        if (!r.Object((*it)[i], w, {"position", "tolerance"})) {
          waypoint.position = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
          continue;
        }
        r.UavPoint((*it)[i], "position", w, waypoint.position, waypoint.z, true);
        r.Number((*it)[i], "tolerance", w, waypoint.tolerance);
      }
    }
  }
  r.Choice(value, "on_arrival", at, u.on_arrival);
  if (value.contains("wind")) {
    if (scope == ValidationScope::kSession) r.Fail(at + ".wind", "is for simulated missions only: a live UAV's wind is in its fixes");
    else if (const json& wind = value.at("wind"); r.dimensions() == 3 && wind.is_array() && wind.size() == 3 && wind[2].is_number()) {
      r.PointValue(json::array({wind[0], wind[1]}), at + ".wind", u.wind);
      u.wind_z = wind[2].get<double>();
    } else {
      r.Point(value, "wind", at, u.wind, false);
    }
  }
  if (value.contains("lost_link")) {
    if (scope == ValidationScope::kSession) r.Fail(at + ".lost_link", "is for simulated missions only: a live UAV's fixes show where it flies");
    else r.Bool(value, "lost_link", at, u.lost_link);
  }
}

const json* Member(const json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

// A ring of positions; a closing vertex equal to the first is dropped, so vertex i keeps its index.
void ReadRing(Reader& r, const json& value, const std::string& at, Ring& out, bool geojson) {
  if (!value.is_array()) {
    r.Fail(at, "must be an array of positions (got " + TypeName(value) + ")");
    return;
  }
  out.resize(value.size());
  for (std::size_t i = 0; i < value.size(); ++i)
    r.PointValue(value[i], at + "[" + std::to_string(i) + "]", out[i], geojson);
  if (out.size() >= 2 && out.front() == out.back()) out.pop_back();
}

void ReadRings(Reader& r, const json& value, const std::string& at, std::vector<Ring>& out, bool geojson) {
  if (!value.is_array()) {
    r.Fail(at, "must be an array of rings (got " + TypeName(value) + ")");
    return;
  }
  out.resize(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) ReadRing(r, value[i], at + "[" + std::to_string(i) + "]", out[i], geojson);
}

void ReadObstacle(Reader& r, const json& value, const std::string& at, Obstacle& o) {
  if (!r.Object(value, at, {"name", "polygon", "holes", "circle", "buffer", "lower", "upper"})) return;
  if (!value.contains("name")) r.Fail(at + ".name", "is required");
  r.String(value, "name", at, o.name);
  const bool polygon = value.contains("polygon"), circle = value.contains("circle");
  if (polygon == circle) {
    r.Fail(at, "must have exactly one of polygon, circle");
  } else if (polygon) {
    o.shape = ObstacleShape::kPolygon;
    ReadRing(r, value.at("polygon"), at + ".polygon", o.outer, false);
    if (const auto it = value.find("holes"); it != value.end()) ReadRings(r, *it, at + ".holes", o.holes, false);
  } else {
    o.shape = ObstacleShape::kCircle;
    if (value.contains("holes")) r.Fail(at + ".holes", "is allowed only with polygon");
    const json& c = value.at("circle");
    if (r.Object(c, at + ".circle", {"center", "radius"})) {
      r.Point(c, "center", at + ".circle", o.center, true);
      if (!c.contains("radius")) r.Fail(at + ".circle.radius", "is required");
      r.Number(c, "radius", at + ".circle", o.radius);
    }
  }
  r.Number(value, "buffer", at, o.buffer);
  r.OptionalNumber(value, "lower", at, o.lower);
  r.OptionalNumber(value, "upper", at, o.upper);
}

std::string ZoneName(Reader& r, const json* name, const std::string& at, std::size_t index) {
  if (name) {
    if (name->is_string()) return name->get<std::string>();
    r.Fail(at, "must be a string (got " + TypeName(*name) + ")");
  }
  return "zone-" + std::to_string(index);
}

// Pieces of one zone feature that share its name: "<name>#<k>" from k = 1 when there are several.
// `zone_names` gets the feature's own name for each piece.
void NamePieces(std::vector<Obstacle>& out, std::size_t first, const std::string& name, std::vector<std::string>& zone_names) {
  const std::size_t pieces = out.size() - first;
  for (std::size_t k = 0; k < pieces; ++k) out[first + k].name = pieces == 1 ? name : name + "#" + std::to_string(k + 1);
  zone_names.resize(out.size(), name);
}

// A GeoJSON polygon's rings: the first is the outer ring, the others its holes.
void PolygonZone(Reader& r, const json& rings, const std::string& at, const std::string& base, const std::string& suffix,
                 Obstacle& o, ObstacleSource& source) {
  o.shape = ObstacleShape::kPolygon;
  std::vector<Ring> all;
  ReadRings(r, rings, at, all, true);
  if (rings.is_array() && rings.empty()) r.Fail(at, "must hold at least the outer ring");
  if (!all.empty()) {
    o.outer = std::move(all.front());
    o.holes.assign(std::make_move_iterator(all.begin() + 1), std::make_move_iterator(all.end()));
  }
  source.base = base;
  source.suffixes.emplace_back(".polygon", suffix + "[0]");
  for (std::size_t h = 0; h < o.holes.size(); ++h)
    source.suffixes.emplace_back(".holes[" + std::to_string(h) + "]", suffix + "[" + std::to_string(h + 1) + "]");
  source.suffixes.emplace_back(".holes", suffix);
}

void ReadGeoJsonZones(Reader& r, const json& features, const std::string& path, std::vector<Obstacle>& out,
                      std::vector<ObstacleSource>& sources, std::vector<std::string>& zone_names) {
  for (std::size_t i = 0; i < features.size(); ++i) {
    const std::string at = path + ".features[" + std::to_string(i) + "]";
    const json& f = features[i];
    if (!f.is_object()) {
      r.Fail(at, "must be a GeoJSON Feature object (got " + TypeName(f) + ")");
      continue;
    }
    const json* type = Member(f, "type");
    if (!type || *type != "Feature") {
      r.Fail(at + ".type", type ? "must be \"Feature\" (got " + Excerpt(*type) + ")" : "is required (\"Feature\")");
      continue;
    }
    const json* properties = Member(f, "properties");
    if (properties && !properties->is_object()) {
      r.Fail(at + ".properties", "must be an object or null (got " + TypeName(*properties) + ")");
      properties = nullptr;
    }
    const json empty = json::object();
    const json& props = properties ? *properties : empty;
    const std::string name = ZoneName(r, Member(props, "name"), at + ".properties.name", i);
    double buffer = 0.0;
    r.Number(props, "buffer", at + ".properties", buffer);
    const json* geometry = Member(f, "geometry");
    if (!geometry || !geometry->is_object()) {
      r.Fail(at + ".geometry", "must be a Polygon, MultiPolygon or Point geometry (got " +
                                   (geometry ? TypeName(*geometry) : std::string("null")) + ")");
      continue;
    }
    const std::string g = at + ".geometry";
    const json* kind = Member(*geometry, "type");
    const json* coordinates = Member(*geometry, "coordinates");
    const bool known = kind && (*kind == "Polygon" || *kind == "MultiPolygon" || *kind == "Point");
    if (!known) {
      r.Fail(g + ".type", "must be one of \"Polygon\", \"MultiPolygon\", \"Point\" (got " +
                              (kind ? Excerpt(*kind) : std::string("nothing")) + ")");
      continue;
    }
    if (!coordinates) {
      r.Fail(g + ".coordinates", "is required");
      continue;
    }
    const std::size_t first = out.size();
    const auto add = [&] {
      out.emplace_back();
      out.back().buffer = buffer;
      sources.emplace_back();
      sources.back().base = at;
      sources.back().suffixes = {{".name", ".properties.name"}, {".buffer", ".properties.buffer"}};
      return std::size_t{out.size() - 1};
    };
    if (*kind == "Polygon") {
      const std::size_t k = add();
      PolygonZone(r, *coordinates, g + ".coordinates", at, ".geometry.coordinates", out[k], sources[k]);
    } else if (*kind == "MultiPolygon") {
      if (!coordinates->is_array()) {
        r.Fail(g + ".coordinates", "must be an array of polygons (got " + TypeName(*coordinates) + ")");
        continue;
      }
      if (coordinates->empty()) r.Fail(g + ".coordinates", "must hold at least one polygon");
      for (std::size_t p = 0; p < coordinates->size(); ++p) {
        const std::size_t k = add();
        const std::string suffix = ".geometry.coordinates[" + std::to_string(p) + "]";
        PolygonZone(r, (*coordinates)[p], at + suffix, at, suffix, out[k], sources[k]);
      }
    } else {
      const std::size_t k = add();
      Obstacle& o = out[k];
      o.shape = ObstacleShape::kCircle;
      r.PointValue(*coordinates, g + ".coordinates", o.center, true);
      if (!Member(props, "radius")) r.Fail(at + ".properties.radius", "is required for a Point zone (its radius, m)");
      else r.Number(props, "radius", at + ".properties", o.radius);
      sources[k].suffixes.emplace_back(".circle.center", ".geometry.coordinates");
      sources[k].suffixes.emplace_back(".circle.radius", ".properties.radius");
    }
    NamePieces(out, first, name, zone_names);
  }
}

// ED-269's lengths: metres or feet.
std::optional<double> UomScale(Reader& r, const json& geometry, const std::string& at) {
  const json* uom = Member(geometry, "uomDimensions");
  if (!uom) return 1.0;
  if (*uom == "M") return 1.0;
  if (*uom == "FT") return 0.3048;
  r.Fail(at + ".uomDimensions", "must be \"M\" or \"FT\" (got " + Excerpt(*uom) + ")");
  return std::nullopt;
}

void ReadEd269Zones(Reader& r, const json& features, const std::string& path, std::vector<Obstacle>& out,
                    std::vector<ObstacleSource>& sources, std::vector<std::string>& zone_names) {
  for (std::size_t i = 0; i < features.size(); ++i) {
    const std::string at = path + ".features[" + std::to_string(i) + "]";
    const json& f = features[i];
    if (!f.is_object()) {
      r.Fail(at, "must be an ED-269 zone object (got " + TypeName(f) + ")");
      continue;
    }
    const json* name_value = Member(f, "name");
    if (!name_value) name_value = Member(f, "identifier");
    const std::string name = ZoneName(r, name_value, at + (Member(f, "name") ? ".name" : ".identifier"), i);
    const json* geometry = Member(f, "geometry");
    if (!geometry || !geometry->is_array()) {
      r.Fail(at + ".geometry", geometry ? "must be an array of ED-269 geometry objects (got " + TypeName(*geometry) + ")"
                                        : "is required");
      continue;
    }
    if (geometry->empty()) r.Fail(at + ".geometry", "must hold at least one geometry");
    const std::size_t first = out.size();
    for (std::size_t j = 0; j < geometry->size(); ++j) {
      const std::string g = at + ".geometry[" + std::to_string(j) + "]";
      const json& item = (*geometry)[j];
      if (!item.is_object()) {
        r.Fail(g, "must be an ED-269 geometry object (got " + TypeName(item) + ")");
        continue;
      }
      const std::optional<double> scale = UomScale(r, item, g);
      const json* projection = Member(item, "horizontalProjection");
      if (!projection || !projection->is_object()) {
        r.Fail(g + ".horizontalProjection", projection ? "must be an object (got " + TypeName(*projection) + ")" : "is required");
        continue;
      }
      const std::string h = g + ".horizontalProjection";
      const json* kind = Member(*projection, "type");
      if (!kind || (*kind != "Polygon" && *kind != "Circle")) {
        r.Fail(h + ".type", "must be \"Polygon\" or \"Circle\" (got " + (kind ? Excerpt(*kind) : std::string("nothing")) + ")");
        continue;
      }
      out.emplace_back();
      sources.emplace_back();
      Obstacle& o = out.back();
      ObstacleSource& source = sources.back();
      source.base = at;
      source.fallback = g.substr(at.size());
      source.suffixes = {{".name", Member(f, "name") || !Member(f, "identifier") ? ".name" : ".identifier"}};
      for (const char* limit : {"lowerLimit", "upperLimit"}) {
        std::optional<double> metres;
        r.OptionalNumber(item, limit, g, metres);
        if (metres && scale) (limit[0] == 'l' ? o.lower : o.upper) = *metres * *scale;
      }
      if (*kind == "Polygon") {
        const json* coordinates = Member(*projection, "coordinates");
        if (!coordinates) {
          r.Fail(h + ".coordinates", "is required");
          continue;
        }
        PolygonZone(r, *coordinates, h + ".coordinates", at, h.substr(at.size()) + ".coordinates", o, source);
      } else {
        o.shape = ObstacleShape::kCircle;
        r.Point(*projection, "center", h, o.center, true);
        if (!Member(*projection, "radius")) r.Fail(h + ".radius", "is required");
        r.Number(*projection, "radius", h, o.radius);
        if (scale) o.radius *= *scale;
        source.suffixes.emplace_back(".circle.center", h.substr(at.size()) + ".center");
        source.suffixes.emplace_back(".circle.radius", h.substr(at.size()) + ".radius");
      }
    }
    NamePieces(out, first, name, zone_names);
  }
}

// Zones: an RFC 7946 FeatureCollection, or an ED-269 document (features with a geometry array).
void ReadZones(Reader& r, const json& zones, const std::string& path, std::vector<Obstacle>& out,
               std::vector<ObstacleSource>& sources, std::vector<std::string>& zone_names) {
  if (!zones.is_object()) {
    r.Fail(path, "must be a GeoJSON FeatureCollection or an ED-269 document (got " + TypeName(zones) + ")");
    return;
  }
  const json* type = Member(zones, "type");
  const json* features = Member(zones, "features");
  if (type && *type != "FeatureCollection") {
    r.Fail(path + ".type", "must be \"FeatureCollection\" (got " + Excerpt(*type) + ")");
    return;
  }
  if (!features || !features->is_array()) {
    r.Fail(path + ".features", features ? "must be an array (got " + TypeName(*features) + ")" : "is required");
    return;
  }
  if (type) ReadGeoJsonZones(r, *features, path, out, sources, zone_names);
  else ReadEd269Zones(r, *features, path, out, sources, zone_names);
}

}  // namespace

ScenarioParse ParseScenario(const nlohmann::json& document, const ValidationLimits& limits, ValidationScope scope) {
  ScenarioParse out;
  Reader r(out.errors);
  Scenario s;
  // A session has no world: no seed, step limit, area or output of its own, and works in metres.
  const bool read = scope == ValidationScope::kMission
                        ? r.Object(document, "", {"name", "epsilon", "tau", "seed", "max_steps", "arrival_tolerance", "stall_steps",
                                                  "arrival_priority", "area", "planner", "filter", "output", "uavs", "frame",
                                                  "obstacles", "obstacle_epsilon", "zones", "dimensions", "altitude", "separation", "risk"})
                        : r.Object(document, "", {"name", "epsilon", "tau", "arrival_tolerance", "stall_steps", "arrival_priority",
                                                  "planner", "filter", "uavs", "frame", "obstacles", "obstacle_epsilon", "zones",
                                                  "step_deadline", "dimensions", "altitude", "risk"});
  if (!read) return out;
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
  s.epsilon_set = document.contains("epsilon");
  if (const auto it = document.find("risk"); it != document.end() && !it->is_null())
    if (r.Object(*it, "risk", {"mission"})) r.OptionalNumber(*it, "mission", "risk", s.risk.mission);
  r.Number(document, "tau", "", s.tau);
  r.Integer(document, "seed", "", s.seed, 0, std::numeric_limits<std::uint64_t>::max());
  r.Integer(document, "max_steps", "", s.max_steps, kIntFieldMin, kIntFieldMax);
  r.Number(document, "arrival_tolerance", "", s.arrival_tolerance);
  r.Integer(document, "stall_steps", "", s.stall_steps, kIntFieldMin, kIntFieldMax);
  r.Bool(document, "arrival_priority", "", s.arrival_priority);
  if (scope == ValidationScope::kSession) r.OptionalNumber(document, "step_deadline", "", s.step_deadline);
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
    if (r.Object(*it, "filter", {"process_noise", "intruder_process_noise", "fix_monitor", "preflight_fixes"})) {
      r.Bool(*it, "fix_monitor", "filter", s.filter.fix_monitor);
      r.Integer(*it, "preflight_fixes", "filter", s.filter.preflight_fixes, kIntFieldMin, kIntFieldMax);
      r.Number(*it, "process_noise", "filter", s.filter.process_noise);
      r.Number(*it, "intruder_process_noise", "filter", s.filter.intruder_process_noise);
    }
  if (const auto it = document.find("output"); it != document.end()) {
    if (r.Object(*it, "output", {"trajectories", "diagnostics", "rules"})) {
      r.Bool(*it, "trajectories", "output", s.output.trajectories);
      r.Bool(*it, "diagnostics", "output", s.output.diagnostics);
      r.Bool(*it, "rules", "output", s.output.rules);
    }
  }
  if (document.contains("dimensions")) {
    int dimensions = 2;
    r.Integer(document, "dimensions", "", dimensions, kIntFieldMin, kIntFieldMax);
    if (!r.HasFailed("dimensions") && dimensions != 2 && dimensions != 3)
      r.Fail("dimensions", "must be 2 or 3 (got " + std::to_string(dimensions) + ")");
    else if (!r.HasFailed("dimensions")) r.SetDimensions(dimensions);
  }
  if (const auto it = document.find("altitude"); it != document.end() && !it->is_null()) {
    if (r.Object(*it, "altitude", {"min", "max"})) {
      AltitudeBand band;
      if (!it->contains("min")) r.Fail("altitude.min", "is required");
      if (!it->contains("max")) r.Fail("altitude.max", "is required");
      r.Number(*it, "min", "altitude", band.min);
      r.Number(*it, "max", "altitude", band.max);
      if (!r.HasFailed("altitude")) s.altitude = band;
    }
  }
  if (const auto it = document.find("separation"); it != document.end() && !it->is_null()) {
    if (r.Object(*it, "separation", {"horizontal", "vertical"})) {
      SeparationMinima minima;
      if (!it->contains("horizontal")) r.Fail("separation.horizontal", "is required");
      if (!it->contains("vertical")) r.Fail("separation.vertical", "is required");
      r.Number(*it, "horizontal", "separation", minima.horizontal);
      r.Number(*it, "vertical", "separation", minima.vertical);
      if (!r.HasFailed("separation")) s.separation = minima;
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
  r.OptionalNumber(document, "obstacle_epsilon", "", s.obstacle_epsilon);
  if (const auto it = document.find("obstacles"); it != document.end() && !it->is_null()) {
    if (!it->is_array()) {
      r.Fail("obstacles", "must be an array of obstacle objects (got " + TypeName(*it) + ")");
    } else {
      s.obstacles.resize(it->size());
      for (std::size_t i = 0; i < it->size(); ++i) ReadObstacle(r, (*it)[i], "obstacles[" + std::to_string(i) + "]", s.obstacles[i]);
    }
  }
  // Zones follow the scenario's own obstacles; `sources` names each in the input.
  const std::size_t own_obstacles = s.obstacles.size();
  std::vector<ObstacleSource> sources;
  if (const auto it = document.find("zones"); it != document.end() && !it->is_null()) {
    if (!document.contains("frame") || document.at("frame").is_null()) {
      r.Fail("zones", "needs frame.origin: zones are in [lon, lat] degrees");
    } else if (!frame_failed) {
      std::vector<Obstacle> zones;
      std::vector<std::string> zone_names;
      ReadZones(r, *it, "zones", zones, sources, zone_names);
      for (Obstacle& zone : zones) s.obstacles.push_back(std::move(zone));
      if (!zone_names.empty()) {
        out.obstacle_zones.assign(own_obstacles, std::string());
        out.obstacle_zones.insert(out.obstacle_zones.end(), zone_names.begin(), zone_names.end());
      }
    }
  }
  s.dimensions = r.dimensions();
  r.Close();
  // Semantic checks on what parsed; a field already reported for its type is not reported twice.
  // Positions are not metres without a valid origin, so they wait until it is fixed.
  if (!frame_failed) {
    const auto input_path = [&](const std::string& text) {
      return sources.empty() ? text : InputPaths(text, own_obstacles, sources);
    };
    for (FieldError& error :
         Validate(s, limits, [&](const std::string& path) { return r.HasFailed(input_path(path)); }, scope)) {
      error.path = input_path(error.path);
      error.message = input_path(error.message);
      out.errors.push_back(std::move(error));
    }
  }
  if (out.errors.empty()) out.scenario = std::move(s);
  else out.obstacle_zones.clear();
  return out;
}

UavParse ParseSessionUav(const nlohmann::json& value, const std::string& path, const Scenario& session,
                         const GeoProjection* projection) {
  UavParse out;
  Reader r(out.errors);
  r.UseProjection(projection);
  r.SetDimensions(session.dimensions, "the session's create document set it");
  UavSpec u;
  ReadUav(r, value, path, u, ValidationScope::kSession);
  r.Close();
  for (FieldError& error : ValidateSessionUav(u, path, session, [&r](const std::string& at) { return r.HasFailed(at); }))
    out.errors.push_back(std::move(error));
  if (out.errors.empty()) out.uav = std::move(u);
  return out;
}

ObstacleParse ParseObstacle(const nlohmann::json& value, const std::string& path, const GeoProjection* projection) {
  ObstacleParse out;
  Reader r(out.errors);
  r.UseProjection(projection);
  Obstacle o;
  ReadObstacle(r, value, path, o);
  r.Close();
  if (out.errors.empty()) out.obstacle = std::move(o);
  return out;
}

std::optional<Vec2> ParsePosition(const nlohmann::json& value, const std::string& path, const GeoProjection* projection,
                                  std::vector<FieldError>& errors) {
  std::vector<FieldError> found;
  Vec2 out;
  {
    Reader r(found);
    r.UseProjection(projection);
    r.PointValue(value, path, out);
    r.Close();
  }
  if (found.empty()) return out;
  for (FieldError& error : found) errors.push_back(std::move(error));
  return std::nullopt;
}

ZonesParse ParseZones(const nlohmann::json& zones, const std::string& path, const GeoProjection& projection) {
  ZonesParse out;
  {
    Reader r(out.errors);
    r.UseProjection(&projection);
    ReadZones(r, zones, path, out.obstacles, out.sources, out.zone_names);
    r.Close();
  }
  if (!out.errors.empty()) {
    out.obstacles.clear();
    out.zone_names.clear();
  }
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
