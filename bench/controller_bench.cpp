// One live control step (filters, pair building, solve) of K = 8 and 100 UAVs: the in-process
// cost behind POST /v1/sessions/{id}/steps, without HTTP and JSON.
#include "ecaso/controller.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <optional>
#include <vector>

namespace {

// K UAVs on a ring 6 m apart one step before they close in (as planner_bench's RingStep), each
// bound for the antipode; the fixes are the ring positions.
void ControllerStep(benchmark::State& state, ecaso::PlannerMethod method) {
  const int count = static_cast<int>(state.range(0));
  const double radius = std::max(12.0, 6.0 * count / (2.0 * M_PI));
  std::vector<ecaso::UavSpec> uavs;
  std::vector<std::optional<ecaso::Vec2>> fixes;
  for (int k = 0; k < count; ++k) {
    const double angle = 2.0 * M_PI * k / count;
    const ecaso::Vec2 position = radius * ecaso::Vec2(std::cos(angle), std::sin(angle));
    ecaso::UavSpec u;
    u.id = "U" + std::to_string(k);
    u.target = -position;
    uavs.push_back(u);
    fixes.emplace_back(position);
  }
  ecaso::ControllerSettings settings;
  settings.planner.method = method;
  std::size_t pairs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    ecaso::Controller controller(settings, uavs);
    state.ResumeTiming();
    const ecaso::StepReport& report = controller.Step(fixes);
    benchmark::DoNotOptimize(report.commands.data());
    pairs = report.pairs.size();
  }
  state.counters["pairs"] = static_cast<double>(pairs);
}

void BM_ControllerStepLinearized(benchmark::State& state) { ControllerStep(state, ecaso::PlannerMethod::kLinearized); }
void BM_ControllerStepMiqp(benchmark::State& state) { ControllerStep(state, ecaso::PlannerMethod::kMiqp); }

BENCHMARK(BM_ControllerStepLinearized)->Arg(8)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ControllerStepMiqp)->Arg(8)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
