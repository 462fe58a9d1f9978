#include "step_record.h"

#include "ecaso/enum_names.h"
#include "json_bounded.h"

#include <cmath>
#include <limits>

namespace ecaso::live {
namespace {

using Json = nlohmann::json;

Json Exact(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

std::optional<double> ReadExact(const Json& value) {
  if (value.is_number()) return value.get<double>();
  if (value == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (value == "inf") return std::numeric_limits<double>::infinity();
  if (value == "-inf") return -std::numeric_limits<double>::infinity();
  return std::nullopt;
}

}  // namespace

std::string EncodeStepRecord(const RecordedStep& record) {
  Json out;
  out["solve_ms"] = Exact(record.solve_ms);
  if (record.swap_plan_rungs >= 0) out["swap_plan_rungs"] = record.swap_plan_rungs;
  if (const std::optional<StepSolution>& s = record.solution) {
    Json velocities = Json::array();
    for (const Vec2& v : s->velocities) velocities.push_back({Exact(v.x()), Exact(v.y())});
    out["solution"] = {{"status", AsString(s->status)},
                       {"code", s->detail.code},
                       {"message", s->detail.message},
                       {"stage", s->detail.stage},
                       {"velocities", std::move(velocities)},
                       {"objective", Exact(s->objective)},
                       {"gap", Exact(s->gap)},
                       {"nodes", s->nodes},
                       {"iterations", s->iterations},
                       {"clusters", s->clusters},
                       {"largest_cluster", s->largest_cluster},
                       {"wall_clock_hit", s->wall_clock_hit},
                       {"budget_hit", s->budget_hit},
                       {"clock_previous", s->clock_previous},
                       {"clock_hovering", s->clock_hovering}};
    // 3D only: the climb rates, parallel to the velocities.
    if (!s->velocities_z.empty()) {
      Json climbs = Json::array();
      for (const double vz : s->velocities_z) climbs.push_back(Exact(vz));
      out["solution"]["velocities_z"] = std::move(climbs);
    }
    // Absent (a record without a budget's re-plan) is the first plan.
    if (record.solution_replan > 0) out["solution_replan"] = record.solution_replan;
  }
  return out.dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::optional<RecordedStep> DecodeStepRecord(const std::string& text) {
  const json::JsonParse parsed = json::ParseJsonBounded(text);
  if (!parsed.document || !parsed.document->is_object()) return std::nullopt;
  const Json& in = *parsed.document;
  RecordedStep record;
  try {
    const std::optional<double> solve_ms = ReadExact(in.at("solve_ms"));
    if (!solve_ms) return std::nullopt;
    record.solve_ms = *solve_ms;
    if (const auto it = in.find("swap_plan_rungs"); it != in.end()) record.swap_plan_rungs = it->get<int>();
    if (const auto it = in.find("solution"); it != in.end()) {
      const Json& s = *it;
      StepSolution solution;
      const std::optional<SolveStatus> status = FromString<SolveStatus>(s.at("status").get<std::string>());
      if (!status) return std::nullopt;
      solution.status = *status;
      solution.detail.code = s.at("code").get<int>();
      solution.detail.message = s.at("message").get<std::string>();
      solution.detail.stage = s.at("stage").get<std::string>();
      for (const Json& v : s.at("velocities")) {
        const std::optional<double> x = ReadExact(v.at(0)), y = ReadExact(v.at(1));
        if (!x || !y) return std::nullopt;
        solution.velocities.emplace_back(*x, *y);
      }
      if (const auto climbs = s.find("velocities_z"); climbs != s.end()) {
        for (const Json& vz : *climbs) {
          const std::optional<double> z = ReadExact(vz);
          if (!z) return std::nullopt;
          solution.velocities_z.push_back(*z);
        }
        if (solution.velocities_z.size() != solution.velocities.size()) return std::nullopt;
      }
      const std::optional<double> objective = ReadExact(s.at("objective")), gap = ReadExact(s.at("gap"));
      if (!objective || !gap) return std::nullopt;
      solution.objective = *objective;
      solution.gap = *gap;
      solution.nodes = s.at("nodes").get<int>();
      solution.iterations = s.at("iterations").get<int>();
      solution.clusters = s.at("clusters").get<int>();
      solution.largest_cluster = s.at("largest_cluster").get<int>();
      solution.wall_clock_hit = s.at("wall_clock_hit").get<bool>();
      solution.budget_hit = s.at("budget_hit").get<bool>();
      solution.clock_previous = s.at("clock_previous").get<int>();
      solution.clock_hovering = s.at("clock_hovering").get<int>();
      record.solution = std::move(solution);
      if (const auto replan = in.find("solution_replan"); replan != in.end()) {
        record.solution_replan = replan->get<int>();
        if (record.solution_replan < 0) return std::nullopt;
      }
    }
  } catch (const Json::exception&) {
    return std::nullopt;
  }
  return record;
}

}  // namespace ecaso::live
