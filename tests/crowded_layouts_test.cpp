// The crowded layouts (line-swap, crossing, dense, formation, rvo-circle): each checked against
// its definition, rebuilt here point by point, and the same seed giving the same fleet.
#include "ecaso/scenario_generator.h"
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

namespace {

using ecaso::GeneratedLayout;
using ecaso::Scenario;
using ecaso::Vec2;

Scenario Make(GeneratedLayout layout, int uavs, std::uint64_t seed = 1) {
  ecaso::GeneratorSettings settings;
  settings.layout = layout;
  settings.uavs = uavs;
  settings.seed = seed;
  const ecaso::GeneratedScenario generated = ecaso::GenerateScenario(settings);
  EXPECT_TRUE(generated.scenario) << generated.error;
  const auto errors = ecaso::Validate(*generated.scenario);
  EXPECT_TRUE(errors.empty()) << errors.front().path << ": " << errors.front().message;
  return *generated.scenario;
}

using Points = std::set<std::pair<double, double>>;
std::pair<double, double> Key(const Vec2& p) { return {p.x(), p.y()}; }

double LeastPairDistance(const std::vector<Vec2>& points) {
  double least = INFINITY;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j) least = std::min(least, (points[i] - points[j]).norm());
  return least;
}

TEST(LineSwap, TwoFacingRowsTradePlaces) {
  for (const int k : {2, 40}) {
    const Scenario s = Make(GeneratedLayout::kLineSwap, k);
    ASSERT_EQ(static_cast<int>(s.uavs.size()), k);
    const int row = k / 2;
    for (int i = 0; i < row; ++i) {
      const auto& south = s.uavs[static_cast<std::size_t>(i)];
      const auto& north = s.uavs[static_cast<std::size_t>(row + i)];
      EXPECT_EQ(south.start, Vec2(6.0 * i, 0.0));
      EXPECT_EQ(south.target, Vec2(6.0 * i, 100.0));
      EXPECT_EQ(north.start, Vec2(6.0 * i, 100.0));
      EXPECT_EQ(north.target, Vec2(6.0 * i, 0.0));
    }
  }
  EXPECT_EQ(ecaso::DefaultUavs(GeneratedLayout::kLineSwap), 40);
}

TEST(Crossing, FourBlocksEachLandWhereTheOppositeOneStarted) {
  const Scenario s = Make(GeneratedLayout::kCrossing, 64);
  ASSERT_EQ(s.uavs.size(), 64u);
  const Vec2 centres[4] = {Vec2(0.0, 50.0), Vec2(50.0, 0.0), Vec2(0.0, -50.0), Vec2(-50.0, 0.0)};
  Points block_starts[4], starts, targets;
  for (int b = 0; b < 4; ++b)
    for (const double dx : {-9.0, -3.0, 3.0, 9.0})
      for (const double dy : {-9.0, -3.0, 3.0, 9.0}) block_starts[b].insert(Key(centres[b] + Vec2(dx, dy)));
  std::vector<Vec2> start_points;
  for (const auto& u : s.uavs) {
    int block = -1;
    for (int b = 0; b < 4; ++b)
      if (block_starts[b].count(Key(u.start))) block = b;
    ASSERT_GE(block, 0) << u.id << " starts in no block";
    // Straight across through the centre, into the opposite block's start.
    EXPECT_EQ(u.target, Vec2(u.start - 2.0 * centres[block])) << u.id;
    EXPECT_EQ(block_starts[(block + 2) % 4].count(Key(u.target)), 1u) << u.id;
    starts.insert(Key(u.start));
    targets.insert(Key(u.target));
    start_points.push_back(u.start);
  }
  EXPECT_EQ(starts.size(), 64u);
  EXPECT_EQ(targets, starts);
  EXPECT_DOUBLE_EQ(LeastPairDistance(start_points), 6.0);
}

TEST(Dense, RandomRulesAtAHundredSquareMetresAUav) {
  const int k = 256;
  const Scenario s = Make(GeneratedLayout::kDense, k, 3);
  ASSERT_EQ(static_cast<int>(s.uavs.size()), k);
  const double side = std::sqrt(100.0 * k);
  std::vector<Vec2> starts, targets;
  for (const auto& u : s.uavs) {
    for (const Vec2& p : {u.start, u.target}) {
      ASSERT_GE(p.minCoeff(), 0.0);
      ASSERT_LE(p.maxCoeff(), side);
    }
    ASSERT_GE((u.target - u.start).norm(), side / 3.0);
    starts.push_back(u.start);
    targets.push_back(u.target);
  }
  EXPECT_GE(LeastPairDistance(starts), 3.0);
  EXPECT_GE(LeastPairDistance(targets), 3.0);
  // Spread over the square, not bunched: each quarter holds some starts.
  int quarters[4] = {0, 0, 0, 0};
  for (const Vec2& p : starts) ++quarters[(p.x() >= side / 2 ? 1 : 0) + (p.y() >= side / 2 ? 2 : 0)];
  for (const int q : quarters) EXPECT_GT(q, k / 8);
}

TEST(Formation, AGridToADerangementOfItselfHoveringOnArrival) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    const Scenario s = Make(GeneratedLayout::kFormation, 100, seed);
    ASSERT_EQ(s.uavs.size(), 100u);
    Points grid, starts, targets;
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j) grid.insert({6.0 * i, 6.0 * j});
    for (const auto& u : s.uavs) {
      EXPECT_NE(u.target, u.start) << u.id;
      EXPECT_EQ(u.on_arrival, ecaso::OnArrival::kHover) << u.id;
      starts.insert(Key(u.start));
      targets.insert(Key(u.target));
    }
    EXPECT_EQ(starts, grid);
    EXPECT_EQ(targets, grid);  // 100 distinct targets on the grid: a permutation
  }
}

TEST(RvoCircle, RvoTwosCircleDemo) {
  const int k = 250;
  const Scenario s = Make(GeneratedLayout::kRvoCircle, k);
  ASSERT_EQ(static_cast<int>(s.uavs.size()), k);
  EXPECT_EQ(s.tau, 0.25);
  for (int i = 0; i < k; ++i) {
    const auto& u = s.uavs[static_cast<std::size_t>(i)];
    const double angle = 2.0 * M_PI * i / k;
    ASSERT_NEAR((u.start - 200.0 * Vec2(std::cos(angle), std::sin(angle))).norm(), 0.0, 1e-9);
    ASSERT_EQ(u.target, Vec2(-u.start));
    ASSERT_EQ(u.radius, 1.5);
    ASSERT_EQ(u.v_max, 2.0);
  }
}

TEST(CrowdedLayouts, TheSameSeedGivesTheSameFleet) {
  for (const GeneratedLayout layout : {GeneratedLayout::kLineSwap, GeneratedLayout::kCrossing, GeneratedLayout::kDense,
                                       GeneratedLayout::kFormation, GeneratedLayout::kRvoCircle}) {
    const int k = ecaso::DefaultUavs(layout);
    const Scenario a = Make(layout, k, 5), b = Make(layout, k, 5), c = Make(layout, k, 6);
    bool moved = false;
    for (std::size_t i = 0; i < a.uavs.size(); ++i) {
      ASSERT_EQ(a.uavs[i].start, b.uavs[i].start);
      ASSERT_EQ(a.uavs[i].target, b.uavs[i].target);
      moved = moved || a.uavs[i].target != c.uavs[i].target;
    }
    EXPECT_EQ(a.seed, 5u);
    EXPECT_EQ(c.seed, 6u);
    // The seed draws the layout only where the layout is random.
    const bool seeded = layout == GeneratedLayout::kDense || layout == GeneratedLayout::kFormation;
    EXPECT_EQ(moved, seeded) << ecaso::AsString(layout);
  }
}

TEST(CrowdedLayouts, ABadSizeNamesUavs) {
  const std::pair<GeneratedLayout, int> bad[] = {{GeneratedLayout::kLineSwap, 3},  {GeneratedLayout::kCrossing, 60},
                                                 {GeneratedLayout::kCrossing, 324}, {GeneratedLayout::kFormation, 1},
                                                 {GeneratedLayout::kFormation, 10}, {GeneratedLayout::kRvoCircle, 401}};
  for (const auto& [layout, k] : bad) {
    ecaso::GeneratorSettings settings;
    settings.layout = layout;
    settings.uavs = k;
    const auto out = ecaso::GenerateScenario(settings);
    EXPECT_FALSE(out.scenario) << ecaso::AsString(layout) << " " << k;
    EXPECT_EQ(out.error.rfind("uavs ", 0), 0u) << out.error;
  }
  ecaso::GeneratorSettings flat;
  flat.layout = GeneratedLayout::kLineSwap;
  flat.uavs = 40;
  flat.dimensions = 3;
  EXPECT_EQ(ecaso::GenerateScenario(flat).error.rfind("dims ", 0), 0u);
}

}  // namespace
