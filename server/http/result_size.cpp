#include "result_size.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <string>

#include "ecaso/mission.h"
#include "ecaso/result.h"

namespace ecaso::json {
namespace {

using Bytes = std::uint64_t;

// Longest text nlohmann writes for one double: sign, 17 digits, point, "e-308".
constexpr Bytes kNumber = 24;
// json::Dump indents by 2: a trajectory's numbers sit at depth 4, its points' coordinates at 5.
constexpr Bytes kTrajectoryIndent = 8;
// Items of a top-level array ("diagnostics", "collisions") are objects at depth 2, fields at 3.
constexpr Bytes kItemIndent = 4;
// Everything whose size does not grow with UAVs or steps: the status, metrics, planner echo.
constexpr Bytes kFixedPart = 4096;

// "    <value>,\n"
constexpr Bytes Line(Bytes indent, Bytes value) { return indent + value + 2; }
// "    \"key\": <value>,\n"
constexpr Bytes Field(Bytes indent, Bytes key, Bytes value) { return indent + key + 2 + 2 + value + 2; }
// "[\n", two coordinates (three in 3D) one level deeper, "],\n".
constexpr Bytes Point(Bytes indent, Bytes coordinates = 2) {
  return indent + 2 + coordinates * Line(indent + 2, kNumber) + indent + 3;
}

Bytes QuotedLength(const std::string& text) {
  return nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).size();
}

Bytes Saturating(Bytes a, Bytes b) { return b != 0 && a > ~Bytes{0} / b ? ~Bytes{0} : a * b; }
Bytes SaturatingSum(Bytes a, Bytes b) { return a > ~Bytes{0} - b ? ~Bytes{0} : a + b; }

// What a result's size depends on. Each output option is a switch here, so that the refusal can
// try the changes that would make a scenario fit without copying it.
struct Drivers {
  Bytes uavs = 0;
  Bytes steps = 0;
  Bytes longest_id = 2;  // quoted
  Bytes name = 2;        // quoted
  bool trajectories = false;       // written to the JSON (output.trajectories)
  bool keep_trajectories = false;  // held in memory whatever the output says (a picture needs them)
  bool diagnostics = false;
  bool rules = false;  // output.rules: a record per step, and each diagnostic's requirement
  bool planned_pairs = false;  // pairs enter the step's problem (every method but none)
  Bytes image_pixels = 0;
  bool airspace = false;   // obstacles or waypoints: the route fields and the incursion events
  Bytes obstacles = 0;
  Bytes longest_obstacle = 2;  // quoted name
  Bytes coordinates = 2;       // per position: 3 in a 3D scenario
};

Drivers DriversOf(const Scenario& s, Bytes image_pixels, bool keep_trajectories) {
  Drivers d;
  d.uavs = s.uavs.size();
  d.steps = static_cast<Bytes>(std::max(0, s.max_steps));
  for (const UavSpec& u : s.uavs) d.longest_id = std::max(d.longest_id, QuotedLength(u.id));
  d.name = QuotedLength(s.name);
  d.trajectories = s.output.trajectories;
  d.keep_trajectories = keep_trajectories;
  d.diagnostics = s.output.diagnostics;
  d.rules = s.output.rules;
  d.planned_pairs = s.planner.method != PlannerMethod::kNone;
  d.image_pixels = image_pixels;
  d.obstacles = s.obstacles.size();
  d.airspace = !s.obstacles.empty();
  for (const UavSpec& u : s.uavs) d.airspace = d.airspace || !u.waypoints.empty();
  for (const Obstacle& o : s.obstacles) d.longest_obstacle = std::max(d.longest_obstacle, QuotedLength(o.name));
  if (s.dimensions == 3) d.coordinates = 3;
  return d;
}

ResultSizeEstimate Estimate(const Drivers& d) {
  const Bytes pairs = d.uavs < 2 ? 0 : d.uavs * (d.uavs - 1) / 2;
  // Diagnostics: every pair that is close enough to be in the step's problem; at worst all of them.
  const Bytes diagnostic_pair_steps = d.diagnostics && d.planned_pairs ? Saturating(pairs, d.steps) : 0;
  const Bytes collisions = std::min<Bytes>(Saturating(pairs, d.steps), kMaxCollisionEvents);
  const Bytes incursions = std::min<Bytes>(Saturating(Saturating(d.uavs, d.obstacles), d.steps), kMaxCollisionEvents);

  // Per UAV and step: one time and four points (true, gps, estimate, velocity); one more time and
  // true position at the start.
  const Bytes per_uav_step = Line(kTrajectoryIndent, kNumber) + 4 * Point(kTrajectoryIndent, d.coordinates);
  const Bytes per_trajectory = 256 + d.longest_id + Line(kTrajectoryIndent, kNumber) + Point(kTrajectoryIndent, d.coordinates) +
                               Saturating(d.steps, per_uav_step);
  // Per UAV outcome: seven fields at depth 3, two more with airspace.
  const Bytes per_outcome =
      2 * kItemIndent + 8 + (d.airspace ? 9 : 7) * Field(kItemIndent + 2, 20, std::max(kNumber, d.longest_id));
  const Bytes per_diagnostic = kItemIndent + 2 + 8 * Field(kItemIndent + 2, 21, kNumber) +
                               2 * Field(kItemIndent + 2, 3, d.longest_id) + Field(kItemIndent + 2, 9, 5) +
                               (d.rules ? Field(kItemIndent + 2, 13, 16) : 0) + kItemIndent + 3;
  // A step's rules: its time, every rule's count one level deeper, and the longest stage name.
  const Bytes per_step_rules = kItemIndent + 2 + Field(kItemIndent + 2, 3, kNumber) + Field(kItemIndent + 2, 7, 2) +
                               kControllerRuleCount * Field(kItemIndent + 4, 17, kNumber) + kItemIndent + 3 +
                               Field(kItemIndent + 2, 7, 27) + kItemIndent + 3;
  const Bytes per_collision = kItemIndent + 2 + 2 * Field(kItemIndent + 2, 10, kNumber) +
                              2 * Field(kItemIndent + 2, 3, d.longest_id) + 16 + Point(kItemIndent + 2, d.coordinates) +
                              kItemIndent + 3;
  const Bytes per_incursion = kItemIndent + 2 + 2 * Field(kItemIndent + 2, 10, kNumber) +
                              Field(kItemIndent + 2, 5, d.longest_id) + Field(kItemIndent + 2, 10, d.longest_obstacle) +
                              16 + Point(kItemIndent + 2) + kItemIndent + 3;

  ResultSizeEstimate out;
  Bytes json = kFixedPart + d.name + Saturating(d.uavs, per_outcome) + collisions * per_collision;
  if (d.airspace) json = SaturatingSum(json, incursions * per_incursion);
  if (d.trajectories) json = SaturatingSum(json, Saturating(d.uavs, per_trajectory));
  json = SaturatingSum(json, Saturating(diagnostic_pair_steps, per_diagnostic));
  if (d.rules) json = SaturatingSum(json, Saturating(d.steps, per_step_rules));
  if (d.image_pixels > 0) {
    // An RGBA PNG stored without compression, plus zlib's per-block overhead, in base64.
    const Bytes png = SaturatingSum(Saturating(4, d.image_pixels) + d.image_pixels / 16, 65536);
    json = SaturatingSum(json, 32 + Saturating((png + 2) / 3, 4));
  }
  out.json_bytes = json;

  // In memory: each UAV's outcome, one solve time per step, and what the output holds: a
  // trajectory is a time and four points per UAV-step (one time and point more at the start),
  // a diagnostic or collision event one struct and its two ids.
  const Bytes id_heap = d.longest_id;  // an id longer than the small-string buffer lives on the heap
  Bytes memory = Saturating(d.uavs, sizeof(UavOutcome) + id_heap) + Saturating(d.steps, sizeof(double)) + 4096;
  if (d.trajectories || d.keep_trajectories) {
    const Bytes per_path = sizeof(Trajectory) + id_heap + sizeof(double) + sizeof(Vec2) +
                           Saturating(d.steps, sizeof(double) + 4 * sizeof(Vec2) + (d.coordinates == 3 ? 4 * sizeof(double) : 0));
    memory = SaturatingSum(memory, Saturating(d.uavs, per_path));
  }
  memory = SaturatingSum(memory, Saturating(diagnostic_pair_steps, sizeof(PairDiagnostic) + 2 * id_heap));
  if (d.rules) memory = SaturatingSum(memory, Saturating(d.steps, sizeof(StepRules) + 32));
  memory = SaturatingSum(memory, collisions * (sizeof(CollisionEvent) + 2 * id_heap));
  if (d.obstacles > 0) memory = SaturatingSum(memory, incursions * (sizeof(IncursionEvent) + id_heap + d.longest_obstacle));
  // Vectors grow by doubling, so capacity may reach twice the size.
  out.memory_bytes = Saturating(memory, 2);
  return out;
}

bool Fits(const Drivers& d, Bytes cap) { return Estimate(d).Largest() <= cap; }

// The largest value in [low, high] of a field for which the result fits (the estimate grows with
// it), or low - 1 when even low does not.
Bytes LargestThatFits(Drivers d, Bytes Drivers::*field, Bytes low, Bytes high, Bytes cap) {
  d.*field = low;
  if (high < low || !Fits(d, cap)) return low - 1;
  while (low < high) {
    const Bytes middle = low + (high - low + 1) / 2;
    d.*field = middle;
    if (Fits(d, cap))
      low = middle;
    else
      high = middle - 1;
  }
  return low;
}

std::string Join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? separator : "") + parts[i];
  return out;
}

// The changes of one scenario that each make its result fit, smallest first: an output switch,
// the image, or max_steps down to no less than the fleet's time bound; failing those, the
// switches together, with max_steps if need be; failing that, fewer UAVs.
std::vector<std::string> ChangesThatFit(const Scenario& s, const Drivers& d, Bytes cap) {
  // Below its time bound a fleet cannot land, so lowering max_steps further is no remedy.
  const double bound = TimeBoundSteps(s.uavs, s.tau);
  const Bytes least_steps = bound >= 1.0 ? static_cast<Bytes>(std::min(bound, 1e18)) : 1;
  const auto max_steps_change = [&](const Drivers& from) -> std::string {
    if (from.steps <= least_steps) return "";
    const Bytes steps = LargestThatFits(from, &Drivers::steps, least_steps, from.steps - 1, cap);
    if (steps < least_steps) return "";
    return "set max_steps <= " + std::to_string(steps) + " (the fleet's time bound is " + std::to_string(least_steps) +
           " steps)";
  };

  std::vector<std::string> single;
  Drivers without_trajectories = d, without_diagnostics = d, without_rules = d, without_image = d;
  without_trajectories.trajectories = false;
  without_diagnostics.diagnostics = false;
  without_rules.rules = false;
  without_image.image_pixels = 0;
  if (d.trajectories && Fits(without_trajectories, cap)) single.push_back("turn off output.trajectories");
  if (d.diagnostics && Fits(without_diagnostics, cap)) single.push_back("turn off output.diagnostics");
  if (d.rules && Fits(without_rules, cap)) single.push_back("turn off output.rules");
  if (d.image_pixels > 0 && Fits(without_image, cap)) single.push_back("leave out the image");
  if (const std::string steps = max_steps_change(d); !steps.empty()) single.push_back(steps);
  if (!single.empty()) return single;

  Drivers lean = d;
  std::vector<std::string> switches;
  if (d.trajectories) switches.push_back("output.trajectories");
  if (d.diagnostics) switches.push_back("output.diagnostics");
  if (d.rules) switches.push_back("output.rules");
  lean.trajectories = lean.diagnostics = lean.rules = false;
  lean.image_pixels = 0;
  std::string off = switches.empty() ? "" : "turn off " + Join(switches, " and ");
  if (d.image_pixels > 0) off += (off.empty() ? "" : ", ") + std::string("leave out the image");
  if (!off.empty() && Fits(lean, cap)) return {off};
  if (const std::string steps = max_steps_change(lean); !steps.empty()) return {off.empty() ? steps : off + " and " + steps};

  const Bytes uavs = LargestThatFits(lean, &Drivers::uavs, 1, d.uavs, cap);
  if (uavs >= 1) return {(off.empty() ? "" : off + " and ") + "list at most " + std::to_string(uavs) + " entries in uavs"};
  return {};
}

}  // namespace

ResultSizeEstimate EstimateResultSize(const Scenario& s, std::uint64_t image_pixels, bool keep_trajectories) {
  return Estimate(DriversOf(s, image_pixels, keep_trajectories));
}

std::vector<FieldError> CheckResultSize(const Scenario& s, std::uint64_t cap_bytes, const char* cap_name,
                                        std::uint64_t image_pixels, bool keep_trajectories) {
  const Drivers drivers = DriversOf(s, image_pixels, keep_trajectories);
  const ResultSizeEstimate estimate = Estimate(drivers);
  if (estimate.Largest() <= cap_bytes) return {};
  const auto megabytes = [](Bytes bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
    return std::string(text);
  };
  std::string what = std::to_string(s.uavs.size()) + " UAVs x " + std::to_string(s.max_steps) + " max_steps";
  if (s.output.trajectories) what += ", output.trajectories on";
  if (!s.output.trajectories && keep_trajectories) what += ", trajectories kept for a picture";
  if (s.output.diagnostics) what += ", output.diagnostics on";
  if (s.output.rules) what += ", output.rules on";
  if (image_pixels > 0) what += ", an image";
  std::string sentence = "the result could take up to " + megabytes(estimate.Largest()) + " (" + what + "), above the " +
                         megabytes(cap_bytes) + " limit (" + cap_name + "); to fit, ";
  const std::vector<std::string> changes = ChangesThatFit(s, drivers, cap_bytes);
  if (!changes.empty()) sentence += Join(changes, ", or ") + ", or ";
  sentence += "raise " + std::string(cap_name) + " to " + std::to_string(estimate.Largest());
  std::vector<FieldError> errors = {{"max_steps", "max_steps: " + sentence}, {"uavs", "uavs: " + sentence}};
  if (s.output.trajectories) errors.push_back({"output.trajectories", "output.trajectories: " + sentence});
  if (s.output.diagnostics) errors.push_back({"output.diagnostics", "output.diagnostics: " + sentence});
  if (s.output.rules) errors.push_back({"output.rules", "output.rules: " + sentence});
  return errors;
}

}  // namespace ecaso::json
