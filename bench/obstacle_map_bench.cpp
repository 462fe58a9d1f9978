// ObstacleMap::Near among 500 obstacles (polygons of 4 to 16 vertices, some with a hole, and
// circles) over a 2 km square, at 1000 query points with the controller's kind of range.
#include "airspace/obstacle_map.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace {

ecaso::Ring Star(std::mt19937_64& rng, const ecaso::Vec2& c, double r_lo, double r_hi, int n) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi), radius(r_lo, r_hi);
  std::vector<double> angles(static_cast<std::size_t>(n));
  for (double& a : angles) a = angle(rng);
  std::sort(angles.begin(), angles.end());
  ecaso::Ring ring;
  for (double a : angles) {
    const double r = radius(rng);
    ring.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
  return ring;
}

void BM_ObstacleMapNear(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> where(0.0, 2000.0);
  std::uniform_int_distribution<int> vertices(4, 16);
  std::vector<ecaso::Obstacle> obstacles;
  for (int k = 0; k < 500; ++k) {
    ecaso::Obstacle o;
    o.name = "o" + std::to_string(k);
    const ecaso::Vec2 c(where(rng), where(rng));
    if (k % 5 == 4) {
      o.shape = ecaso::ObstacleShape::kCircle;
      o.center = c;
      o.radius = 15.0;
    } else {
      o.outer = Star(rng, c, 15.0, 40.0, vertices(rng));
      if (k % 5 == 0) o.holes.push_back(Star(rng, c, 3.0, 10.0, 6));
    }
    obstacles.push_back(std::move(o));
  }
  const ecaso::internal::ObstacleMap map(obstacles);
  std::vector<ecaso::Vec2> points;
  for (int i = 0; i < 1000; ++i) points.emplace_back(where(rng), where(rng));
  const double range = static_cast<double>(state.range(0));
  std::vector<ecaso::internal::ObstacleMap::Nearby> near;
  near.reserve(1024);
  std::size_t found = 0;
  for (auto _ : state) {
    for (const ecaso::Vec2& p : points) {
      map.Near(p, range, near);
      found += near.size();
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["features_per_query"] =
      static_cast<double>(found) / (static_cast<double>(state.iterations()) * static_cast<double>(points.size()));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}

BENCHMARK(BM_ObstacleMapNear)->Arg(10)->Arg(30)->Arg(100)->Unit(benchmark::kMicrosecond);

}  // namespace
