// RouteMap: the visibility graph over 500 random obstacles on 1 km^2, and 1000 routes across it.
#include "airspace/route_map.h"

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::Obstacle;
using ecaso::Vec2;
using ecaso::internal::RouteMap;

// Half rotated rectangles, half star-shaped polygons (concave, simple), 5 to 40 m across, each
// with a 1 m buffer, anywhere on [0, 1000]^2: overlaps are allowed and merge.
std::vector<Obstacle> RandomObstacles(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> at(0.0, 1000.0), side(5.0, 40.0), unit(0.0, 1.0);
  std::vector<Obstacle> out;
  for (int k = 0; k < count; ++k) {
    Obstacle o;
    o.name = "o" + std::to_string(k);
    o.buffer = 1.0;
    const Vec2 c(at(rng), at(rng));
    const double turn = 2.0 * std::numbers::pi * unit(rng);
    if (k % 2 == 0) {
      const double w = side(rng) / 2, h = side(rng) / 2;
      for (const Vec2& v : {Vec2(-w, -h), Vec2(w, -h), Vec2(w, h), Vec2(-w, h)})
        o.outer.push_back(c + Eigen::Rotation2Dd(turn) * v);
    } else {
      const int n = 5 + static_cast<int>(unit(rng) * 5);
      const double r = side(rng) / 2;
      for (int i = 0; i < n; ++i) {
        const double a = turn + 2.0 * std::numbers::pi * i / n;
        const double radius = r * (0.4 + 0.6 * unit(rng));
        o.outer.push_back(c + radius * Vec2(std::cos(a), std::sin(a)));
      }
    }
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<std::pair<Vec2, Vec2>> RandomQueries(const RouteMap& map, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> at(0.0, 1000.0);
  std::vector<std::pair<Vec2, Vec2>> out;
  const auto free_point = [&] {
    for (;;) {
      const Vec2 p(at(rng), at(rng));
      if (map.Clear(p, p)) return p;
    }
  };
  while (static_cast<int>(out.size()) < count) out.emplace_back(free_point(), free_point());
  return out;
}

void BM_RouteMapBuild(benchmark::State& state) {
  const auto obstacles = RandomObstacles(static_cast<int>(state.range(0)), 7);
  for (auto _ : state) benchmark::DoNotOptimize(RouteMap(obstacles, 1.0));
}
BENCHMARK(BM_RouteMapBuild)->Arg(500)->Unit(benchmark::kMillisecond);

void BM_RouteMapRoutes(benchmark::State& state) {
  const RouteMap map(RandomObstacles(static_cast<int>(state.range(0)), 7), 1.0);
  const auto queries = RandomQueries(map, 1000, 11);
  long found = 0;
  for (auto _ : state)
    for (const auto& [a, b] : queries) found += map.Route(a, b).has_value();
  state.counters["routes_found"] = static_cast<double>(found) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_RouteMapRoutes)->Arg(500)->Unit(benchmark::kMillisecond);

}  // namespace
