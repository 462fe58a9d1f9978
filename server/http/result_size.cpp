#include "result_size.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <string>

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
// "[\n", two coordinates one level deeper, "],\n".
constexpr Bytes Point(Bytes indent) { return indent + 2 + 2 * Line(indent + 2, kNumber) + indent + 3; }

Bytes QuotedLength(const std::string& text) {
  return nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).size();
}

Bytes Saturating(Bytes a, Bytes b) { return b != 0 && a > ~Bytes{0} / b ? ~Bytes{0} : a * b; }

}  // namespace

ResultSizeEstimate EstimateResultSize(const Scenario& s, std::uint64_t image_pixels) {
  const Bytes uavs = s.uavs.size();
  const Bytes steps = static_cast<Bytes>(std::max(0, s.max_steps));
  const Bytes pairs = uavs < 2 ? 0 : uavs * (uavs - 1) / 2;
  Bytes longest_id = 2;
  for (const UavSpec& u : s.uavs) longest_id = std::max(longest_id, QuotedLength(u.id));

  // Per UAV and step: one time and four points (true, gps, estimate, velocity); one more time and
  // true position at the start.
  const Bytes per_uav_step = Line(kTrajectoryIndent, kNumber) + 4 * Point(kTrajectoryIndent);
  const Bytes per_trajectory = 256 + longest_id + Line(kTrajectoryIndent, kNumber) + Point(kTrajectoryIndent) +
                               Saturating(steps, per_uav_step);
  // Per UAV outcome: seven fields at depth 3.
  const Bytes per_outcome = 2 * kItemIndent + 8 + 7 * Field(kItemIndent + 2, 20, std::max(kNumber, longest_id));
  // Diagnostics: every pair that is close enough to be in the step's problem; at worst all of them.
  const Bytes diagnostic_pairs = s.planner.method == PlannerMethod::kNone ? 0 : pairs;
  const Bytes per_diagnostic = kItemIndent + 2 + 8 * Field(kItemIndent + 2, 21, kNumber) +
                               2 * Field(kItemIndent + 2, 3, longest_id) + Field(kItemIndent + 2, 9, 5) +
                               kItemIndent + 3;
  const Bytes per_collision = kItemIndent + 2 + 2 * Field(kItemIndent + 2, 10, kNumber) +
                              2 * Field(kItemIndent + 2, 3, longest_id) + 16 + Point(kItemIndent + 2) +
                              kItemIndent + 3;
  const Bytes collisions = std::min<Bytes>(Saturating(pairs, steps), kMaxCollisionEvents);

  ResultSizeEstimate out;
  Bytes json = kFixedPart + QuotedLength(s.name) + Saturating(uavs, per_outcome) + collisions * per_collision;
  if (s.output.trajectories) json += Saturating(uavs, per_trajectory);
  if (s.output.diagnostics) json += Saturating(Saturating(diagnostic_pairs, steps), per_diagnostic);
  if (image_pixels > 0) {
    // An RGBA PNG stored without compression, plus zlib's per-block overhead, in base64.
    const Bytes png = 4 * image_pixels + image_pixels / 16 + 65536;
    json += 32 + (png + 2) / 3 * 4;
  }
  out.json_bytes = json;

  // In memory the engine keeps every trajectory whatever the output switches: a time, four
  // points and one solve time per UAV-step, plus what the diagnostics and events hold.
  const Bytes per_uav_step_memory = sizeof(double) + 4 * sizeof(Vec2) + sizeof(double);
  Bytes memory = Saturating(Saturating(uavs, steps), per_uav_step_memory) + Saturating(uavs, 512 + longest_id);
  if (s.output.diagnostics)
    memory += Saturating(Saturating(diagnostic_pairs, steps), sizeof(PairDiagnostic) + 2 * longest_id);
  memory += collisions * (sizeof(CollisionEvent) + 2 * longest_id);
  // Vectors grow by doubling, so capacity may reach twice the size.
  out.memory_bytes = Saturating(memory, 2);
  return out;
}

std::vector<FieldError> CheckResultSize(const Scenario& s, std::uint64_t cap_bytes, const char* cap_name,
                                        std::uint64_t image_pixels) {
  const ResultSizeEstimate estimate = EstimateResultSize(s, image_pixels);
  if (estimate.Largest() <= cap_bytes) return {};
  const auto megabytes = [](Bytes bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
    return std::string(text);
  };
  std::string drivers = std::to_string(s.uavs.size()) + " UAVs x " + std::to_string(s.max_steps) + " max_steps";
  if (s.output.trajectories) drivers += ", output.trajectories on";
  if (s.output.diagnostics) drivers += ", output.diagnostics on";
  if (image_pixels > 0) drivers += ", an image";
  const std::string sentence = "the result could take up to " + megabytes(estimate.Largest()) + " (" + drivers +
                               "), above the " + megabytes(cap_bytes) + " limit (" + cap_name +
                               "); lower max_steps, list fewer uavs or turn output options off";
  std::vector<FieldError> errors = {{"max_steps", "max_steps: " + sentence}, {"uavs", "uavs: " + sentence}};
  if (s.output.trajectories) errors.push_back({"output.trajectories", "output.trajectories: " + sentence});
  if (s.output.diagnostics) errors.push_back({"output.diagnostics", "output.diagnostics: " + sentence});
  return errors;
}

}  // namespace ecaso::json
