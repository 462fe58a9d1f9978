// The first control step of circle-K under qp, with the swap plan's search in it and without
// (planner.swap_plan false): what a crowded symmetric swap pays once, at its start, for landing
// within 1.10 of its time bound (docs/method.md "Swap plan"). The fixes are the declared starts.
#include "ecaso/controller.h"
#include "ecaso/scenario_generator.h"

#include <benchmark/benchmark.h>

#include <optional>
#include <vector>

namespace {

void FirstStep(benchmark::State& state, bool swap_plan) {
  ecaso::GeneratorSettings generator;
  generator.layout = ecaso::GeneratedLayout::kCircle;
  generator.uavs = static_cast<int>(state.range(0));
  generator.method = ecaso::PlannerMethod::kQp;
  const ecaso::Scenario scenario = *ecaso::GenerateScenario(generator).scenario;
  ecaso::ControllerSettings settings = ecaso::ControllerSettingsOf(scenario);
  settings.planner.swap_plan = swap_plan;
  std::vector<std::optional<ecaso::Vec2>> fixes;
  for (const ecaso::UavSpec& uav : scenario.uavs) fixes.emplace_back(uav.start);
  for (auto _ : state) {
    state.PauseTiming();
    ecaso::Controller controller(settings, scenario.uavs);
    state.ResumeTiming();
    const ecaso::StepReport& report = controller.Step(fixes);
    benchmark::DoNotOptimize(report.commands.data());
  }
}

void BM_CircleFirstStepWithSwapPlan(benchmark::State& state) { FirstStep(state, true); }
void BM_CircleFirstStepWithoutSwapPlan(benchmark::State& state) { FirstStep(state, false); }

BENCHMARK(BM_CircleFirstStepWithSwapPlan)->Arg(16)->Arg(64)->Arg(128)->Arg(256)->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CircleFirstStepWithoutSwapPlan)->Arg(16)->Arg(64)->Arg(128)->Arg(256)->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
