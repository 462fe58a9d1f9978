// miqp's two solvers of the step MIQCP (planner.miqp_solver) on the same recorded steps: the
// paper scenario's fleet (examples/paper-8uav.json starts and targets, flown on exact positions
// with miqp) and random-K fleets (fleet_steps.h, flown with qp), seeds 1 to 3. Each benchmark
// iteration solves every recorded step once with the default budgets (node_limit 50,
// tree_iteration_limit 150); the counters give the step wall time p50 over all steps and over
// the steps with at least one pair, the max, and how many steps each status took.
#include "ecaso/planner.h"
#include "fleet_steps.h"
#include "json_codec.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <sstream>

namespace {

using ecaso::MiqpSolver;
using ecaso::PlannerMethod;

ecaso::bench::Fleet PaperFleet() {
  std::ifstream file(std::string(ECASO_SOURCE_DIR) + "/examples/paper-8uav.json");
  std::stringstream text;
  text << file.rdbuf();
  const ecaso::Scenario scenario = *ecaso::json::ParseScenarioText(text.str()).scenario;
  ecaso::bench::Fleet fleet;
  for (const ecaso::UavSpec& uav : scenario.uavs) {
    fleet.starts.push_back(uav.start);
    fleet.targets.push_back(uav.target);
  }
  return fleet;
}

ecaso::PlannerSettings Miqp(MiqpSolver solver) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kMiqp;
  settings.miqp_solver = solver;
  return settings;
}

const std::vector<ecaso::StepProblem>& PaperSteps() {
  static const std::vector<ecaso::StepProblem> steps =
      ecaso::bench::FlownSteps(PaperFleet(), Miqp(MiqpSolver::kBranchAndBound), 40, 1);
  return steps;
}

const std::vector<ecaso::StepProblem>& RandomSteps(int uav_count) {
  static std::map<int, std::vector<ecaso::StepProblem>> cache;
  auto it = cache.find(uav_count);
  if (it != cache.end()) return it->second;
  ecaso::PlannerSettings flying;
  flying.method = PlannerMethod::kQp;
  const int steps = std::clamp(static_cast<int>(1.5 * std::sqrt(uav_count)), 8, 60);
  std::vector<ecaso::StepProblem>& kept = cache[uav_count];
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const std::vector<ecaso::StepProblem> flown =
        ecaso::bench::FlownSteps(ecaso::bench::RandomFleet(uav_count, seed), flying, steps, 1);
    kept.insert(kept.end(), flown.begin(), flown.end());
  }
  return kept;
}

using ecaso::bench::Percentile;

void SolveAll(benchmark::State& state, const std::vector<ecaso::StepProblem>& problems, MiqpSolver solver) {
  auto planner = ecaso::MakeStepPlanner(Miqp(solver));
  std::vector<double> all_ms, pair_ms;
  std::array<int, ecaso::kSolveStatusCount> statuses{};
  for (auto _ : state) {
    statuses.fill(0);
    for (const ecaso::StepProblem& problem : problems) {
      const auto began = std::chrono::steady_clock::now();
      const ecaso::StepSolution solution = planner->Solve(problem, ecaso::SolveBudget{60.0});
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - began).count();
      benchmark::DoNotOptimize(solution.objective);
      all_ms.push_back(ms);
      if (!problem.pairs.empty()) pair_ms.push_back(ms);
      ++statuses[static_cast<int>(solution.status)];
    }
  }
  state.counters["steps"] = static_cast<double>(problems.size());
  state.counters["with_pairs"] = static_cast<double>(
      std::count_if(problems.begin(), problems.end(), [](const ecaso::StepProblem& p) { return !p.pairs.empty(); }));
  state.counters["p50_ms"] = Percentile(all_ms, 0.5);
  state.counters["p50_pairs_ms"] = Percentile(pair_ms, 0.5);
  state.counters["max_ms"] = all_ms.empty() ? 0.0 : *std::max_element(all_ms.begin(), all_ms.end());
  state.counters["optimal"] = statuses[static_cast<int>(ecaso::SolveStatus::kOptimal)];
  state.counters["budget"] = statuses[static_cast<int>(ecaso::SolveStatus::kBudgetReached)];
  state.counters["fallback"] = statuses[static_cast<int>(ecaso::SolveStatus::kFallback)] +
                               statuses[static_cast<int>(ecaso::SolveStatus::kFailed)];
}

void MiqpPaperSteps(benchmark::State& state, MiqpSolver solver) { SolveAll(state, PaperSteps(), solver); }

void MiqpRandomSteps(benchmark::State& state, MiqpSolver solver) {
  SolveAll(state, RandomSteps(static_cast<int>(state.range(0))), solver);
}

}  // namespace

BENCHMARK_CAPTURE(MiqpPaperSteps, branch_and_bound, MiqpSolver::kBranchAndBound)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(MiqpPaperSteps, bonmin, MiqpSolver::kBonmin)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(MiqpRandomSteps, branch_and_bound, MiqpSolver::kBranchAndBound)
    ->Arg(8)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(MiqpRandomSteps, bonmin, MiqpSolver::kBonmin)
    ->Arg(8)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond)->Iterations(1);
