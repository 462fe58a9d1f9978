// Caption text. Units are SI; the Greek letters match the paper's symbols.
#include "ecaso/render/mission_caption.h"

#include "ecaso/paper_variants.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ecaso::render {
namespace {

std::string LambdaText(const Scenario& scenario, const MissionResult& result) {
  if (result.metrics.safety_distance) return "safety distance λ: " + FormatFixed(*result.metrics.safety_distance, 2) + " m";
  if (!result.diagnostics.empty()) {
    double low = result.diagnostics.front().lambda;
    double high = low;
    for (const PairDiagnostic& diagnostic : result.diagnostics) {
      low = std::min(low, diagnostic.lambda);
      high = std::max(high, diagnostic.lambda);
    }
    return "safety distance λ: " + FormatFixed(low, 2) + "–" + FormatFixed(high, 2) + " m (per pair)";
  }
  if (scenario.planner.method == PlannerMethod::kNone) return "safety distance λ: none (no avoidance)";
  return "safety distance λ: per pair";
}

std::string SigmaText(const Scenario& scenario) {
  const auto [low, high] = std::minmax_element(scenario.uavs.begin(), scenario.uavs.end(),
                                               [](const UavSpec& a, const UavSpec& b) { return a.sigma < b.sigma; });
  if (low->sigma == high->sigma) return "σ = " + FormatShort(low->sigma) + " m";
  return "σ = " + FormatShort(low->sigma) + "–" + FormatShort(high->sigma) + " m";
}

}  // namespace

std::string FormatFixed(double value, int decimals) {
  if (!std::isfinite(value)) return value > 0 ? "∞" : (value < 0 ? "−∞" : "n/a");
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string text = buffer;
  if (text.find_first_not_of("-0.") == std::string::npos && text.front() == '-') text.erase(0, 1);
  return text;
}

std::string FormatShort(double value, int significant) {
  if (!std::isfinite(value)) return FormatFixed(value, 0);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", significant, value);
  return buffer;
}

std::vector<CaptionItem> BuildCaption(const Scenario& scenario, const MissionResult& result) {
  std::vector<CaptionItem> items;
  items.push_back({"ε = " + FormatShort(scenario.epsilon)});
  if (!scenario.uavs.empty()) items.push_back({SigmaText(scenario)});

  const PlannerSettings& planner = scenario.planner;
  std::string method = std::string("method: ") + AsString(planner.method);
  const PaperVariants paper = PaperVariantsOf(planner);
  if (planner.method == PlannerMethod::kMiqp) {
    if (paper.l1_separation) {
      method += " (the paper's L1 separation)";
    } else {
      method += " (polygon, " + std::to_string(planner.faces) + " faces)";
    }
  } else if (planner.method == PlannerMethod::kFixedMargin) {
    method += " (margin " + FormatShort(planner.margin) + " m)";
  }
  items.push_back({method, paper.l1_separation});
  if (paper.q2_formula) {
    items.push_back({std::string("chance formula: ") + AsString(planner.chance_formula) +
                         " (the paper's Q2, under-estimates risk)",
                     true});
  }
  if (planner.uncertainty != UncertaintySource::kGps) {
    items.push_back({std::string("uncertainty: ") + AsString(planner.uncertainty)});
  }
  items.push_back({std::string("status: ") + AsString(result.status), result.status != MissionStatus::kCompleted});
  items.push_back({"mission time: " + FormatFixed(result.mission_time, 1) + " s"});
  items.push_back({"extra distance: " + FormatFixed(result.metrics.extra_distance, 1) + " m"});
  items.push_back({"collisions: " + std::to_string(result.metrics.collisions), result.metrics.collisions > 0});
  items.push_back({LambdaText(scenario, result)});
  return items;
}

}  // namespace ecaso::render
