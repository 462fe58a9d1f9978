// Mission-level cost at fleet scale: the uniform grid's pair search, the random-K
// generator, whole missions under `none` (no solver), so the time is the world's: GPS, filters,
// pair building, continuous-time collision counting, bookkeeping; and whole missions under the
// default method.
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "step/spatial_grid.h"
#include "fleet_steps.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <sys/resource.h>

namespace {

ecaso::Scenario RandomFleet(int uavs, ecaso::PlannerMethod method, std::uint64_t seed = 1) {
  ecaso::GeneratorSettings settings;
  settings.uavs = uavs;
  settings.seed = seed;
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

double ProcessCpuMs() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return 1e3 * static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-3 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// A whole random-K mission (seed given, 1 to 10 for K <= 1000) under the default method, through
// the real mission loop (controller cull with the look-ahead, decomposition, filters, world): the
// wall time of the mission, and from its metrics the planner's step p50, mean and max, the detour
// and the collisions. cpu_per_step_ms is the whole loop's process CPU per step (planner, filters,
// world), the figure that a shared machine does not inflate; the step p50 of one seed moves with
// whether one big cluster falls in the median, so the README compares medians over seeds.
// max_rss_mb is the process's peak so far: run one K alone (--benchmark_filter=...Default/10000)
// to read a mission's own peak.
void BM_WholeMissionDefault(benchmark::State& state) {
  const ecaso::Scenario scenario = RandomFleet(static_cast<int>(state.range(0)), ecaso::PlannerSettings{}.method,
                                               static_cast<std::uint64_t>(state.range(1)));
  ecaso::MissionResult result;
  double cpu_ms = 0.0;
  for (auto _ : state) {
    const double cpu_before = ProcessCpuMs();
    result = ecaso::RunMission(scenario);
    cpu_ms = ProcessCpuMs() - cpu_before;
    benchmark::DoNotOptimize(result.metrics.collisions);
  }
  state.counters["steps"] = result.steps;
  state.counters["step_p50_ms"] = result.metrics.solver.p50_ms;
  state.counters["step_mean_ms"] = result.metrics.solver.total_ms / std::max(1, result.metrics.solver.solves);
  state.counters["step_max_ms"] = result.metrics.solver.max_ms;
  state.counters["cpu_per_step_ms"] = cpu_ms / std::max(1, result.steps);
  state.counters["extra_percent"] = 100.0 * result.metrics.extra_distance / result.metrics.straight_distance;
  state.counters["collisions"] = result.metrics.collisions;
  state.counters["completed"] = result.status == ecaso::MissionStatus::kCompleted;
  state.counters["deadlock"] = result.status == ecaso::MissionStatus::kDeadlock;
  state.counters["arrived"] = static_cast<double>(
      std::count_if(result.uavs.begin(), result.uavs.end(), [](const ecaso::UavOutcome& u) { return u.arrived; }));
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["max_rss_mb"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
}
BENCHMARK(BM_WholeMissionDefault)
    ->ArgsProduct({{8, 64, 128, 256, 512, 1000}, benchmark::CreateDenseRange(1, 10, 1)})
    ->Args({10000, 1})
    ->Unit(benchmark::kMillisecond)->Iterations(1);

// The mean of `values` (0 when there are none).
double Mean(const std::vector<double>& values) {
  double total = 0.0;
  for (double v : values) total += v;
  return values.empty() ? 0.0 : total / static_cast<double>(values.size());
}

// The step percentiles of random-K pooled over seeds 1 to 15: every step of
// every mission in one sample. A seed's own p50 moves with whether its median step holds a big
// cluster (random-128's range from 0.05 to 0.38 ms over ten seeds), so the median of per-seed
// medians jumps between the two regimes; the pooled median is steadier (README, "Performance").
void BM_PooledStepsDefault(benchmark::State& state) {
  constexpr int kSeeds = 15;
  const int uavs = static_cast<int>(state.range(0));
  std::vector<ecaso::Scenario> scenarios;
  for (int seed = 1; seed <= kSeeds; ++seed)
    scenarios.push_back(RandomFleet(uavs, ecaso::PlannerSettings{}.method, static_cast<std::uint64_t>(seed)));
  std::vector<double> step_ms;
  int collisions = 0, completed = 0;
  double cpu_ms = 0.0;
  int steps = 0;
  for (auto _ : state) {
    step_ms.clear();
    collisions = completed = steps = 0;
    const double cpu_before = ProcessCpuMs();
    for (const ecaso::Scenario& scenario : scenarios) {
      const ecaso::MissionResult result = ecaso::RunMission(scenario);
      step_ms.insert(step_ms.end(), result.metrics.solver.step_ms.begin(), result.metrics.solver.step_ms.end());
      collisions += result.metrics.collisions;
      completed += result.status == ecaso::MissionStatus::kCompleted;
      steps += result.steps;
    }
    cpu_ms = ProcessCpuMs() - cpu_before;
  }
  state.counters["seeds"] = kSeeds;
  state.counters["steps"] = steps;
  state.counters["step_p50_ms"] = ecaso::bench::Percentile(step_ms, 0.5);
  state.counters["step_p90_ms"] = ecaso::bench::Percentile(step_ms, 0.9);
  state.counters["step_mean_ms"] = Mean(step_ms);
  state.counters["step_max_ms"] = ecaso::bench::Percentile(step_ms, 1.0);
  state.counters["cpu_per_step_ms"] = cpu_ms / std::max(1, steps);
  state.counters["collisions"] = collisions;
  state.counters["completed"] = completed;
}
BENCHMARK(BM_PooledStepsDefault)->Arg(8)->Arg(64)->Arg(128)->Arg(256)->Arg(512)->Arg(1000)
    ->Unit(benchmark::kMillisecond)->Iterations(1);

// t(2K)/t(K) with the machine's drift taken out: this VM's speed moves by 1.5 to 2
// times within a minute, so the pooled bench above, which flies all of K's seeds and then all of
// 2K's, can read a ratio off two different speeds. Here each seed's K mission and its 2K mission
// are flown back to back, seeds 1 to 15, for three rounds, and the ratio is taken of the pooled
// p50 and mean over everything. Args: K and the larger fleet (1000 for 512).
void BM_PooledStepRatioDefault(benchmark::State& state) {
  constexpr int kSeeds = 15;
  constexpr int kRounds = 3;
  const int small_uavs = static_cast<int>(state.range(0));
  const int large_uavs = static_cast<int>(state.range(1));
  std::vector<ecaso::Scenario> small_fleets, large_fleets;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    small_fleets.push_back(RandomFleet(small_uavs, ecaso::PlannerSettings{}.method, static_cast<std::uint64_t>(seed)));
    large_fleets.push_back(RandomFleet(large_uavs, ecaso::PlannerSettings{}.method, static_cast<std::uint64_t>(seed)));
  }
  std::vector<double> small_ms, large_ms;
  for (auto _ : state) {
    small_ms.clear();
    large_ms.clear();
    for (int round = 0; round < kRounds; ++round) {
      for (int s = 0; s < kSeeds; ++s) {
        const ecaso::MissionResult small = ecaso::RunMission(small_fleets[static_cast<std::size_t>(s)]);
        small_ms.insert(small_ms.end(), small.metrics.solver.step_ms.begin(), small.metrics.solver.step_ms.end());
        const ecaso::MissionResult large = ecaso::RunMission(large_fleets[static_cast<std::size_t>(s)]);
        large_ms.insert(large_ms.end(), large.metrics.solver.step_ms.begin(), large.metrics.solver.step_ms.end());
      }
    }
  }
  state.counters["small_p50_ms"] = ecaso::bench::Percentile(small_ms, 0.5);
  state.counters["large_p50_ms"] = ecaso::bench::Percentile(large_ms, 0.5);
  state.counters["p50_ratio"] = ecaso::bench::Percentile(large_ms, 0.5) / ecaso::bench::Percentile(small_ms, 0.5);
  state.counters["mean_ratio"] = Mean(large_ms) / Mean(small_ms);
}
BENCHMARK(BM_PooledStepRatioDefault)->Args({64, 128})->Args({128, 256})->Args({256, 512})->Args({512, 1000})
    ->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
