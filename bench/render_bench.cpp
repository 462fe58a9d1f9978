// The mission picture at 1024 x 1024 with the thread's GL context reused: a paper-like 8-UAV
// mission (Fig. 2 layout, 100 m area, 40 steps of curved paths with GPS fixes and estimates).
#include "ecaso/render/mission_png.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

namespace {

struct PaperLikeMission {
  ecaso::Scenario scenario;
  ecaso::MissionResult result;
};

PaperLikeMission MakePaperLikeMission() {
  constexpr double kSide = 100.0;  // m
  constexpr int kSteps = 40;
  const ecaso::Vec2 targets[8] = {{kSide, kSide},     {0, 0},        {0, kSide},         {kSide, 0},
                                  {kSide, kSide / 2}, {0, kSide / 2}, {kSide / 2, kSide}, {kSide / 2, 0}};
  PaperLikeMission mission;
  mission.scenario.name = "paper-8uav";
  mission.scenario.area = ecaso::Area{ecaso::Vec2(0, 0), ecaso::Vec2(kSide, kSide)};
  mission.result.name = mission.scenario.name;
  mission.result.steps = kSteps;
  mission.result.mission_time = kSteps;
  mission.result.metrics.safety_distance = 3.74;
  std::mt19937 rng(1);
  std::normal_distribution<double> gps_noise(0.0, 1.0);
  for (int k = 0; k < 8; ++k) {
    ecaso::UavSpec uav;
    uav.id = std::string("U") + std::to_string(k + 1);
    uav.target = targets[k];
    uav.start = ecaso::Vec2(kSide, kSide) - targets[k];
    mission.scenario.uavs.push_back(uav);

    // Each path bows to its left around the centre, as the avoiding missions do.
    const ecaso::Vec2 direction = (uav.target - uav.start).normalized();
    const ecaso::Vec2 left(-direction.y(), direction.x());
    ecaso::Trajectory trajectory;
    trajectory.id = uav.id;
    for (int i = 0; i <= kSteps; ++i) {
      const double progress = static_cast<double>(i) / kSteps;
      const ecaso::Vec2 position =
          uav.start + progress * (uav.target - uav.start) + left * 8.0 * std::sin(std::numbers::pi * progress);
      trajectory.t.push_back(i);
      trajectory.true_pos.push_back(position);
      if (i == kSteps) break;
      trajectory.gps.push_back(position + ecaso::Vec2(gps_noise(rng), gps_noise(rng)));
      trajectory.estimate.push_back(position + 0.3 * ecaso::Vec2(gps_noise(rng), gps_noise(rng)));
      trajectory.velocity.push_back(ecaso::Vec2::Zero());
    }
    mission.result.trajectories.push_back(trajectory);
  }
  ecaso::ClosestApproach closest;
  closest.t = 20.0;
  closest.a = mission.scenario.uavs[0].id;
  closest.b = mission.scenario.uavs[1].id;
  closest.position_a = ecaso::Vec2(51.9, 51.9);
  closest.position_b = ecaso::Vec2(48.1, 48.1);
  closest.distance = (closest.position_a - closest.position_b).norm();
  mission.result.closest_approach = closest;
  mission.result.metrics.min_separation = closest.distance;
  return mission;
}

void BM_RenderPaperMission1024(benchmark::State& state) {
  const PaperLikeMission mission = MakePaperLikeMission();
  const ecaso::render::RenderOptions options;  // 1024 x 1024, GPS and estimates shown
  // The first render creates this thread's context and font atlas; time only the reuse.
  benchmark::DoNotOptimize(ecaso::render::RenderMissionPng(mission.scenario, mission.result, options));
  std::size_t png_bytes = 0;
  for (auto _ : state) {
    const std::vector<unsigned char> png = ecaso::render::RenderMissionPng(mission.scenario, mission.result, options);
    png_bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_bytes"] = static_cast<double>(png_bytes);
}
BENCHMARK(BM_RenderPaperMission1024)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
