// Mission-level cost at fleet scale (issue 9): the uniform grid's pair search, the random-K
// generator, and whole missions under `none` (no solver), so the time is the world's: GPS,
// filters, pair building, continuous-time collision counting, bookkeeping.
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/spatial_grid.h"

#include <benchmark/benchmark.h>

namespace {

ecaso::Scenario RandomFleet(int uavs, ecaso::PlannerMethod method) {
  ecaso::GeneratorSettings settings;
  settings.uavs = uavs;
  settings.seed = 1;
  settings.method = method;
  ecaso::Scenario scenario = *ecaso::GenerateScenario(settings).scenario;
  scenario.output.trajectories = false;
  return scenario;
}

// Candidate pairs at the planner's cull distance (3.74 m + 10 m) on random-K starts.
void BM_GridPairsWithin(benchmark::State& state) {
  const ecaso::Scenario scenario = RandomFleet(static_cast<int>(state.range(0)), ecaso::PlannerMethod::kNone);
  std::vector<ecaso::Vec2> points;
  for (const auto& u : scenario.uavs) points.push_back(u.start);
  ecaso::UniformGrid grid;
  std::vector<ecaso::IndexPair> pairs;
  for (auto _ : state) {
    grid.Build(points, 13.74);
    grid.PairsWithin(13.74, pairs);
    benchmark::DoNotOptimize(pairs.data());
  }
  state.counters["pairs"] = static_cast<double>(pairs.size());
}
BENCHMARK(BM_GridPairsWithin)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_GenerateRandomFleet(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(RandomFleet(static_cast<int>(state.range(0)), ecaso::PlannerMethod::kNone));
}
BENCHMARK(BM_GenerateRandomFleet)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// A whole random-K mission with straight lines: the world's cost per step is time / steps.
void BM_WorldMissionStraightLines(benchmark::State& state) {
  const ecaso::Scenario scenario = RandomFleet(static_cast<int>(state.range(0)), ecaso::PlannerMethod::kNone);
  int steps = 0;
  for (auto _ : state) {
    const ecaso::MissionResult result = ecaso::RunMission(scenario);
    steps = result.steps;
    benchmark::DoNotOptimize(result.metrics.collisions);
  }
  state.counters["steps"] = steps;
}
BENCHMARK(BM_WorldMissionStraightLines)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
