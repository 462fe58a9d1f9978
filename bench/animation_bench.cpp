// The mission animation of a fleet: 1,000 UAVs over 100 steps (101 frames) at 1024 x 1024, random
// straight crossings of a 1 km area, encoded to GIF with the thread's GL context reused.
#include "ecaso/render/mission_animation.h"

#include <benchmark/benchmark.h>

#include <random>
#include <string>

namespace {

struct FleetMission {
  ecaso::Scenario scenario;
  ecaso::MissionResult result;
};

FleetMission MakeFleetMission(int uavs, int steps) {
  FleetMission mission;
  mission.scenario.name = "random-" + std::to_string(uavs);
  mission.scenario.area = ecaso::Area{ecaso::Vec2(0, 0), ecaso::Vec2(1000, 1000)};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coordinate(0.0, 1000.0);
  for (int k = 0; k < uavs; ++k) {
    ecaso::UavSpec uav;
    uav.id = "u" + std::to_string(k);
    uav.start = {coordinate(rng), coordinate(rng)};
    uav.target = {coordinate(rng), coordinate(rng)};
    mission.scenario.uavs.push_back(uav);
    ecaso::Trajectory trajectory;
    trajectory.id = uav.id;
    for (int i = 0; i <= steps; ++i) {
      trajectory.t.push_back(i);
      trajectory.true_pos.push_back(uav.start + (uav.target - uav.start) * (static_cast<double>(i) / steps));
    }
    mission.result.trajectories.push_back(trajectory);
    ecaso::UavOutcome outcome;
    outcome.id = uav.id;
    outcome.arrived = true;
    outcome.extra_distance = static_cast<double>(k % 10);
    mission.result.uavs.push_back(outcome);
  }
  mission.result.steps = steps;
  return mission;
}

void BM_FleetAnimationGif(benchmark::State& state) {
  const FleetMission mission = MakeFleetMission(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  ecaso::render::AnimationOptions options;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::vector<unsigned char> gif = ecaso::render::RenderMissionGif(mission.scenario, mission.result, options);
    bytes = gif.size();
    benchmark::DoNotOptimize(gif.data());
  }
  state.counters["gif_bytes"] = static_cast<double>(bytes);
  state.counters["frames"] = static_cast<double>(state.range(1) + 1);
}
BENCHMARK(BM_FleetAnimationGif)->Args({1000, 100})->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
