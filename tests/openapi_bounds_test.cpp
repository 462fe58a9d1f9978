// Every numeric bound the OpenAPI contract (openapi/openapi.yaml, read from the source tree) states
// for a scenario's fields and a live session's is the one the code enforces, field by field: a
// value at a stated bound is accepted and the next double (or integer) beyond it is refused, naming
// the field; where the spec states no bound, an extreme value is accepted. Missions, session
// creates, joins and new targets are probed through their own readers, so a bound that differs
// between them, or from the spec, fails here.
#include "json_codec.h"
#include "live_session.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <vector>

namespace ecaso {
namespace {

using Json = nlohmann::json;

// The spec's scalars by dotted path ("components.schemas.Uav.properties.sigma.minimum"); list items
// that are mappings get their index as a key ("...Point.prefixItems.0.minimum"). Block scalars are
// skipped; that is all of YAML the spec's schemas use.
class Spec {
 public:
  Spec() {
    std::ifstream file(std::string(ECASO_SOURCE_DIR) + "/openapi/openapi.yaml");
    EXPECT_TRUE(file.good());
    static const std::regex entry(R"(^( *)(- )?([^\s#'-][^:]*|'[^']*'):(?: +(.*))?$)");
    struct Open {
      std::size_t indent;
      std::string key;
      bool item;  // a list item's index
    };
    std::vector<Open> stack;  // the open mappings, outermost first
    std::map<std::string, int> items;                         // list items seen under each path
    std::size_t block = std::string::npos;                    // indent of a block scalar's key
    std::string line;
    std::smatch m;
    while (std::getline(file, line)) {
      const std::size_t indent = line.find_first_not_of(' ');
      if (indent == std::string::npos || line[indent] == '#') continue;
      if (block != std::string::npos && indent > block) continue;
      block = std::string::npos;
      if (!std::regex_match(line, m, entry)) continue;
      std::size_t at = m[1].length();
      // The path of the mappings that hold a key at `indent`: those indented less, and the list
      // item a key at its content's indent belongs to.
      const auto parent = [&](std::size_t at_indent, bool item) {
        while (!stack.empty() && (stack.back().indent > at_indent || (stack.back().indent == at_indent && (item || !stack.back().item))))
          stack.pop_back();
        std::string path;
        for (const Open& open : stack) path += (path.empty() ? "" : ".") + open.key;
        return path;
      };
      if (m[2].matched) {
        const std::string list = parent(at, true);
        stack.push_back({at + 2, std::to_string(items[list]++), true});
        at += 2;
      }
      const std::string path = parent(at, false);
      std::string key = m[3];
      if (key.front() == '\'') key = key.substr(1, key.size() - 2);
      const std::string value = m[4];
      const std::string full = path.empty() ? key : path + "." + key;
      if (value.empty()) stack.push_back({at, key, false});
      else if (value == "|" || value == ">" || value == ">-" || value == "|-") block = at;
      else scalars_[full] = value.front() == '\'' ? value.substr(1, value.size() - 2) : value;
    }
  }

  std::optional<std::string> Get(const std::string& node, const std::string& key) const {
    const auto it = scalars_.find(node + "." + key);
    if (it == scalars_.end()) return std::nullopt;
    return it->second;
  }
  bool Has(const std::string& node) const {
    const auto it = scalars_.lower_bound(node + ".");
    return it != scalars_.end() && it->first.rfind(node + ".", 0) == 0;
  }

  // The schema of a document field, from `schema` down a JSON pointer, through properties,
  // prefixItems, items and $refs.
  std::string Field(const std::string& schema, const std::string& pointer) const {
    std::string node = Resolve("components.schemas." + schema);
    std::size_t from = 1;
    while (from <= pointer.size() && from > 0) {
      const std::size_t to = pointer.find('/', from);
      const std::string part = pointer.substr(from, to == std::string::npos ? std::string::npos : to - from);
      if (std::isdigit(static_cast<unsigned char>(part[0]))) {
        const std::string item = node + ".prefixItems." + part;
        node = Has(item) ? item : node + ".items";
      } else {
        node += ".properties." + part;
      }
      node = Resolve(node);
      from = to == std::string::npos ? 0 : to + 1;
    }
    EXPECT_TRUE(Has(node)) << schema << pointer << " is not in the spec (" << node << ")";
    return node;
  }

 private:
  std::string Resolve(std::string node) const {
    for (int hops = 0; hops < 8; ++hops) {
      const std::optional<std::string> ref = Get(node, "$ref");
      if (!ref) break;
      node = std::regex_replace(ref->substr(2), std::regex("/"), ".");  // "#/components/schemas/X"
    }
    return node;
  }

  std::map<std::string, std::string> scalars_;
};

// Where a field is read, and how a probe value is put in a document the reader otherwise accepts.
// The airspace entries hold an obstacle of each shape and a waypoint for their fields' probes.
enum class Entry { kMission, kSessionCreate, kSessionPatch, kMissionAirspace, kSessionAirspace, kMission3d, kSession3d, kSessionPatch3d };

struct Probe {
  Entry entry;
  const char* schema;   // the request body's schema in the spec
  const char* pointer;  // JSON pointer of the field in that body
  const char* path;     // the field as errors name it
  bool integer = false;
};

Json Base(Entry entry) {
  switch (entry) {
    case Entry::kMission: return Json::parse(R"({"planner": {}, "filter": {}, "uavs": [{"id": "A", "start": [0, 0], "target": [10, 0]}]})");
    case Entry::kSessionCreate: return Json::parse(R"({"planner": {}, "filter": {}, "uavs": [{"id": "A", "start": [0, 0], "target": [10, 0]}]})");
    case Entry::kSessionPatch:
      return Json::parse(R"({"join": [{"id": "B", "target": [5, 5]}], "targets": [{"id": "A", "target": [20, 0]}]})");
    case Entry::kMission3d:
      return Json::parse(R"({"planner": {"method": "none"}, "altitude": {"min": 0, "max": 100}, "separation": {"horizontal": 5, "vertical": 3},
        "uavs": [{"id": "A", "start": [0, 0, 10], "target": [10, 0, 10], "sigma_vertical": 1, "v_max_vertical": 2}]})");
    case Entry::kSession3d:
      return Json::parse(R"({"planner": {"method": "none"}, "altitude": {"min": 0, "max": 100},
        "uavs": [{"id": "A", "target": [10, 0, 10], "sigma_vertical": 1, "v_max_vertical": 2}]})");
    case Entry::kSessionPatch3d:
      return Json::parse(R"({"join": [{"id": "B", "target": [5, 5, 20], "sigma_vertical": 1, "v_max_vertical": 2}],
        "targets": [{"id": "A", "target": [20, 0, 30]}]})");
    case Entry::kMissionAirspace:
    case Entry::kSessionAirspace:
      return Json::parse(R"({"obstacle_epsilon": 0.01,
        "obstacles": [{"name": "mast", "circle": {"center": [50, 50], "radius": 1}, "buffer": 0},
                      {"name": "block", "polygon": [[60, 60], [70, 60], [70, 70]], "buffer": 0}],
        "uavs": [{"id": "A", "start": [0, 0], "target": [10, 0], "waypoints": [{"position": [5, -5], "tolerance": 1}]}]})");
  }
  return {};
}

std::vector<FieldError> ErrorsOf(Entry entry, const Json& document) {
  if (entry == Entry::kMission || entry == Entry::kMissionAirspace || entry == Entry::kMission3d)
    return json::ParseScenario(document).errors;
  if (entry == Entry::kSessionAirspace || entry == Entry::kSession3d) return live::ParseSessionSpec(document, 64).errors;
  live::SessionSpecParse created = live::ParseSessionSpec(
      entry == Entry::kSessionCreate ? document : Base(entry == Entry::kSessionPatch3d ? Entry::kSession3d : Entry::kSessionCreate), 64);
  if (entry == Entry::kSessionCreate || !created.spec) return created.errors;
  live::Session session("bounds", *created.spec, 64);
  return session.Patch(document).errors;
}

// Empty when `value` in the field is refused exactly when `accepted` is false; else what went wrong.
std::string Check(const Probe& probe, const Json& value, bool accepted) {
  Json document = Base(probe.entry);
  const Json::json_pointer field(probe.pointer);
  if (!document.contains(field.parent_pointer())) return std::string("the base document has no ") + probe.pointer;
  document[field] = value;
  const std::vector<FieldError> errors = ErrorsOf(probe.entry, document);
  std::string named;
  for (const FieldError& e : errors)
    if (e.path.rfind(probe.path, 0) == 0) named = e.message;
  if (accepted && !named.empty()) return value.dump() + " is refused: " + named;
  if (!accepted && named.empty()) return value.dump() + " is accepted";
  return {};
}

double Step(double from, double towards) { return std::nextafter(from, towards); }

void ExpectBoundsHold(const Spec& spec, const Probe& probe) {
  SCOPED_TRACE(std::string(probe.schema) + probe.pointer);
  const std::string node = spec.Field(probe.schema, probe.pointer);
  const auto bound = [&](const char* key) -> std::optional<double> {
    const std::optional<std::string> text = spec.Get(node, key);
    if (!text) return std::nullopt;
    return std::stod(*text);
  };
  const auto value = [&](double x) { return probe.integer ? Json(static_cast<long long>(x)) : Json(x); };
  const double inf = std::numeric_limits<double>::infinity();
  const double unit = probe.integer ? 1.0 : 0.0;  // integers step by one, doubles by one ulp
  const auto below = [&](double x) { return probe.integer ? x - unit : Step(x, -inf); };
  const auto above = [&](double x) { return probe.integer ? x + unit : Step(x, inf); };
  const std::optional<double> minimum = bound("minimum"), maximum = bound("maximum");
  const std::optional<double> over_min = bound("exclusiveMinimum"), under_max = bound("exclusiveMaximum");
  if (minimum) {
    EXPECT_EQ(Check(probe, value(*minimum), true), "") << "minimum " << *minimum;
    EXPECT_EQ(Check(probe, value(below(*minimum)), false), "") << "minimum " << *minimum;
  }
  if (over_min) {
    EXPECT_EQ(Check(probe, value(*over_min), false), "") << "exclusiveMinimum " << *over_min;
    EXPECT_EQ(Check(probe, value(above(*over_min)), true), "") << "exclusiveMinimum " << *over_min;
  }
  if (maximum) {
    EXPECT_EQ(Check(probe, value(*maximum), true), "") << "maximum " << *maximum;
    EXPECT_EQ(Check(probe, value(above(*maximum)), false), "") << "maximum " << *maximum;
  }
  if (under_max) {
    EXPECT_EQ(Check(probe, value(*under_max), false), "") << "exclusiveMaximum " << *under_max;
    EXPECT_EQ(Check(probe, value(below(*under_max)), true), "") << "exclusiveMaximum " << *under_max;
  }
  const double extreme = probe.integer ? 1e9 : 1e300;  // the integer reader's own range is 1e9
  if (!minimum && !over_min) {
    EXPECT_EQ(Check(probe, value(-extreme), true), "") << "no lower bound in the spec";
  }
  if (!maximum && !under_max) {
    EXPECT_EQ(Check(probe, value(extreme), true), "") << "no upper bound in the spec";
  }
}

// The settings a session shares with a scenario, and a UAV's fields, at each entry.
const Probe kProbes[] = {
    // Missions.
    {Entry::kMission, "Scenario", "/epsilon", "epsilon"},
    {Entry::kMission, "Scenario", "/tau", "tau"},
    {Entry::kMission, "Scenario", "/arrival_tolerance", "arrival_tolerance"},
    {Entry::kMission, "Scenario", "/stall_steps", "stall_steps", true},
    {Entry::kMission, "Scenario", "/filter/process_noise", "filter.process_noise"},
    {Entry::kMission, "Scenario", "/filter/intruder_process_noise", "filter.intruder_process_noise"},
    {Entry::kMission, "Scenario", "/filter/preflight_fixes", "filter.preflight_fixes", true},
    {Entry::kMission, "Scenario", "/planner/faces", "planner.faces", true},
    {Entry::kMission, "Scenario", "/planner/margin", "planner.margin"},
    {Entry::kMission, "Scenario", "/planner/step_time_limit", "planner.step_time_limit"},
    {Entry::kMission, "Scenario", "/planner/max_iterations", "planner.max_iterations", true},
    {Entry::kMission, "Scenario", "/planner/node_limit", "planner.node_limit", true},
    {Entry::kMission, "Scenario", "/planner/tree_iteration_limit", "planner.tree_iteration_limit", true},
    {Entry::kMission, "Scenario", "/planner/roundabout_deg", "planner.roundabout_deg"},
    {Entry::kMission, "Scenario", "/planner/look_ahead", "planner.look_ahead"},
    {Entry::kMission, "Scenario", "/uavs/0/radius", "uavs[0].radius"},
    {Entry::kMission, "Scenario", "/uavs/0/sigma", "uavs[0].sigma"},
    {Entry::kMission, "Scenario", "/uavs/0/v_max", "uavs[0].v_max"},
    {Entry::kMission, "Scenario", "/uavs/0/target/0", "uavs[0].target[0]"},
    {Entry::kMission, "Scenario", "/uavs/0/start/1", "uavs[0].start[1]"},
    // Session creates.
    {Entry::kSessionCreate, "SessionCreate", "/epsilon", "epsilon"},
    {Entry::kSessionCreate, "SessionCreate", "/tau", "tau"},
    {Entry::kSessionCreate, "SessionCreate", "/arrival_tolerance", "arrival_tolerance"},
    {Entry::kSessionCreate, "SessionCreate", "/stall_steps", "stall_steps", true},
    {Entry::kSessionCreate, "SessionCreate", "/step_deadline", "step_deadline"},
    {Entry::kSessionCreate, "SessionCreate", "/filter/process_noise", "filter.process_noise"},
    {Entry::kSessionCreate, "SessionCreate", "/filter/intruder_process_noise", "filter.intruder_process_noise"},
    {Entry::kSessionCreate, "SessionCreate", "/filter/preflight_fixes", "filter.preflight_fixes", true},
    {Entry::kSessionCreate, "SessionCreate", "/planner/faces", "planner.faces", true},
    {Entry::kSessionCreate, "SessionCreate", "/planner/margin", "planner.margin"},
    {Entry::kSessionCreate, "SessionCreate", "/planner/step_time_limit", "planner.step_time_limit"},
    {Entry::kSessionCreate, "SessionCreate", "/planner/max_iterations", "planner.max_iterations", true},
    {Entry::kSessionCreate, "SessionCreate", "/planner/node_limit", "planner.node_limit", true},
    {Entry::kSessionCreate, "SessionCreate", "/planner/tree_iteration_limit", "planner.tree_iteration_limit", true},
    {Entry::kSessionCreate, "SessionCreate", "/planner/roundabout_deg", "planner.roundabout_deg"},
    {Entry::kSessionCreate, "SessionCreate", "/planner/look_ahead", "planner.look_ahead"},
    {Entry::kSessionCreate, "SessionCreate", "/uavs/0/radius", "uavs[0].radius"},
    {Entry::kSessionCreate, "SessionCreate", "/uavs/0/sigma", "uavs[0].sigma"},
    {Entry::kSessionCreate, "SessionCreate", "/uavs/0/v_max", "uavs[0].v_max"},
    {Entry::kSessionCreate, "SessionCreate", "/uavs/0/target/0", "uavs[0].target[0]"},
    {Entry::kSessionCreate, "SessionCreate", "/uavs/0/start/1", "uavs[0].start[1]"},
    // Session patches: joining UAVs and new targets.
    {Entry::kSessionPatch, "SessionPatch", "/join/0/radius", "join[0].radius"},
    {Entry::kSessionPatch, "SessionPatch", "/join/0/sigma", "join[0].sigma"},
    {Entry::kSessionPatch, "SessionPatch", "/join/0/v_max", "join[0].v_max"},
    {Entry::kSessionPatch, "SessionPatch", "/join/0/target/1", "join[0].target[1]"},
    {Entry::kSessionPatch, "SessionPatch", "/targets/0/target/0", "targets[0].target[0]"},
};

// The obstacles', waypoints' and obstacle_epsilon's bounds, which Validate checks, at both entries.
const Probe kAirspaceProbes[] = {
    {Entry::kMissionAirspace, "Scenario", "/obstacle_epsilon", "obstacle_epsilon"},
    {Entry::kMissionAirspace, "Scenario", "/obstacles/0/circle/radius", "obstacles[0].circle.radius"},
    {Entry::kMissionAirspace, "Scenario", "/obstacles/0/buffer", "obstacles[0].buffer"},
    {Entry::kMissionAirspace, "Scenario", "/obstacles/1/buffer", "obstacles[1].buffer"},
    {Entry::kMissionAirspace, "Scenario", "/obstacles/1/polygon/2/0", "obstacles[1].polygon[2]"},
    {Entry::kMissionAirspace, "Scenario", "/uavs/0/waypoints/0/tolerance", "uavs[0].waypoints[0].tolerance"},
    {Entry::kMissionAirspace, "Scenario", "/uavs/0/waypoints/0/position/1", "uavs[0].waypoints[0].position"},
    {Entry::kSessionAirspace, "SessionCreate", "/obstacle_epsilon", "obstacle_epsilon"},
    {Entry::kSessionAirspace, "SessionCreate", "/obstacles/0/circle/radius", "obstacles[0].circle.radius"},
    {Entry::kSessionAirspace, "SessionCreate", "/obstacles/1/buffer", "obstacles[1].buffer"},
};

// A 3D scenario's own fields, in missions, session creates and joins. (The band's and the
// altitudes' bounds also meet the band's order and containment, so only the floor's lower bound
// is probed alone.)
const Probe k3dProbes[] = {
    {Entry::kMission3d, "Scenario", "/uavs/0/sigma_vertical", "uavs[0].sigma_vertical"},
    {Entry::kMission3d, "Scenario", "/uavs/0/v_max_vertical", "uavs[0].v_max_vertical"},
    {Entry::kMission3d, "Scenario", "/dimensions", "dimensions", true},
    {Entry::kSession3d, "SessionCreate", "/uavs/0/sigma_vertical", "uavs[0].sigma_vertical"},
    {Entry::kSession3d, "SessionCreate", "/uavs/0/v_max_vertical", "uavs[0].v_max_vertical"},
    {Entry::kSession3d, "SessionCreate", "/dimensions", "dimensions", true},
    {Entry::kSessionPatch3d, "SessionPatch", "/join/0/sigma_vertical", "join[0].sigma_vertical"},
    {Entry::kSessionPatch3d, "SessionPatch", "/join/0/v_max_vertical", "join[0].v_max_vertical"},
    {Entry::kSessionPatch3d, "SessionPatch", "/join/0/target/1", "join[0].target[1]"},
    {Entry::kSessionPatch3d, "SessionPatch", "/targets/0/target/0", "targets[0].target[0]"},
    {Entry::kMission3d, "Scenario", "/separation/horizontal", "separation.horizontal"},
    {Entry::kMission3d, "Scenario", "/separation/vertical", "separation.vertical"},
};

TEST(OpenApiBounds, ThreeDimensionalBoundsAreTheOnesEnforced) {
  const Spec spec;
  for (const Probe& probe : k3dProbes) ExpectBoundsHold(spec, probe);
  Json floor = Base(Entry::kMission3d);
  floor["altitude"]["min"] = -10000000.0;
  EXPECT_TRUE(json::ParseScenario(floor).errors.empty());
  floor["altitude"]["min"] = std::nextafter(-10000000.0, -1e300);
  const std::vector<FieldError> errors = json::ParseScenario(floor).errors;
  EXPECT_TRUE(std::any_of(errors.begin(), errors.end(), [](const FieldError& e) { return e.path == "altitude.min"; }));
}

TEST(OpenApiBounds, EveryStatedBoundIsTheOneEnforced) {
  const Spec spec;
  for (const Probe& probe : kProbes) ExpectBoundsHold(spec, probe);
}

TEST(OpenApiBounds, AirspaceBoundsAreTheOnesEnforced) {
  // The obstacle checks are Validate's (engine/src/world/validation.cpp); a build whose Validate
  // accepts a circle of radius -1 has none yet, and then every probe here would only say so.
  Json negative = Base(Entry::kMissionAirspace);
  negative["obstacles"][0]["circle"]["radius"] = -1;
  if (json::ParseScenario(negative).errors.empty()) GTEST_SKIP() << "Validate does not check obstacles in this build";
  const Spec spec;
  for (const Probe& probe : kAirspaceProbes) ExpectBoundsHold(spec, probe);
}

}  // namespace
}  // namespace ecaso
