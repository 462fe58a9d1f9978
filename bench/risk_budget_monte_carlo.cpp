// The mission budget over noise seeds (docs/performance.md, "Mission budget"): for one scenario
// and delta, the fraction of missions with any contact (collision or incursion) and its Wilson
// 95 % upper bound, beside the same fleet under a uniform split with the same guarantee
// (epsilon = delta / (pairs x forecast steps), the forecast the budget's first step makes).
// Too slow for CI; the tests fly a small crossing.
// Usage: ecaso_risk_budget_monte_carlo <scenario.json | random:K:layout[:sigma] | circle:K[:sigma]> <delta> <seeds>
//        [budget|uniform]
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "json_codec.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace {

double WilsonHigh(int k, int n) {
  const double z = 1.96, p = static_cast<double>(k) / n;
  const double centre = p + z * z / (2.0 * n);
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n));
  return (centre + half) / (1.0 + z * z / n);
}

std::optional<ecaso::Scenario> Load(const std::string& source) {
  // random:K:layout[:sigma] or circle:K[:sigma]: the generator's fleets.
  ecaso::GeneratorSettings settings;
  unsigned long long layout = 1;
  if (source.rfind("random:", 0) == 0) {
    std::sscanf(source.c_str(), "random:%d:%llu:%lf", &settings.uavs, &layout, &settings.sigma);
    settings.seed = layout;
    return GenerateScenario(settings).scenario;
  }
  if (source.rfind("circle:", 0) == 0) {
    settings.layout = ecaso::GeneratedLayout::kCircle;
    std::sscanf(source.c_str(), "circle:%d:%lf", &settings.uavs, &settings.sigma);
    return GenerateScenario(settings).scenario;
  }
  std::ifstream in(source);
  std::stringstream text;
  text << in.rdbuf();
  ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(text.str());
  for (const auto& e : parse.errors) std::fprintf(stderr, "%s: %s\n", e.path.c_str(), e.message.c_str());
  return parse.scenario;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s <scenario.json | random:K:layout> <delta> <seeds> [budget|uniform]\n", argv[0]);
    return 2;
  }
  std::optional<ecaso::Scenario> base = Load(argv[1]);
  if (!base) return 1;
  const double delta = std::atof(argv[2]);
  const int seeds = std::atoi(argv[3]);
  const bool uniform = argc > 4 && std::string(argv[4]) == "uniform";
  double steps = 0.0;  // the uniform split's N_0
  ecaso::Scenario scenario = *base;
  scenario.output = {};
  scenario.output.trajectories = false;
  scenario.obstacle_epsilon.reset();
  scenario.epsilon_set = false;
  if (uniform) {
    double longest = 0.0;
    for (const ecaso::UavSpec& u : scenario.uavs) longest = std::max(longest, (u.target - u.start).norm() / u.v_max);
    const double k = static_cast<double>(scenario.uavs.size());
    steps = std::ceil(1.5 * longest / scenario.tau);
    scenario.epsilon = delta / (k * (k - 1.0) / 2.0 * steps);
  } else {
    scenario.risk.mission = delta;
  }
  int contact = 0, kept = 0, over_steps = 0;
  double extra = 0.0, time = 0.0, ledger = 0.0, least = 1.0, max_ledger = 0.0;
  const auto began = std::chrono::steady_clock::now();
  for (int s = 0; s < seeds; ++s) {
    scenario.seed = 1 + static_cast<std::uint64_t>(s);
    const ecaso::MissionResult r = RunMission(scenario);
    if (r.metrics.collisions > 0 || r.metrics.incursions > 0 || r.metrics.intruder_collisions.value_or(0) > 0) ++contact;
    if (!uniform && r.metrics.risk.budget->kept) ++kept;
    if (!uniform) least = std::min(least, r.metrics.risk.budget->least_step_epsilon);
    if (uniform && r.steps > steps) ++over_steps;
    extra += r.metrics.extra_distance;
    time += r.mission_time;
    ledger += r.metrics.risk.total;
    max_ledger = std::max(max_ledger, r.metrics.risk.total);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  // uniform: the kept column counts the missions that flew more than N_0 steps (its guarantee lost).
  char kept_text[64];
  if (uniform) std::snprintf(kept_text, sizeof kept_text, "- (%d over N_0)", over_steps);
  else std::snprintf(kept_text, sizeof kept_text, "%d", kept);
  std::printf("| %s | %s | %g | %d | %d (%.4f) | %.4f | %s | %.1f m | %.1f s | %.3g | %.3g | %.3g | %.0f s |\n", argv[1],
              uniform ? "uniform" : "budget", delta, seeds, contact, static_cast<double>(contact) / seeds,
              WilsonHigh(contact, seeds), kept_text, extra / seeds, time / seeds, ledger / seeds, max_ledger,
              uniform ? scenario.epsilon : least, seconds);
  return 0;
}
