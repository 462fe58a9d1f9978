// The uniform grid against brute force: the same pairs, in the same order, on seeded point sets.
#include "step/spatial_grid.h"

#include <gtest/gtest.h>

#include <random>

namespace {

using ecaso::IndexPair;
using ecaso::Vec2;

std::vector<IndexPair> BruteForce(const std::vector<Vec2>& points, double radius) {
  std::vector<IndexPair> pairs;
  for (int i = 0; i < static_cast<int>(points.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(points.size()); ++j)
      if ((points[i] - points[j]).squaredNorm() <= radius * radius) pairs.emplace_back(i, j);
  return pairs;
}

std::vector<Vec2> Uniform(int count, double side, std::uint64_t seed, Vec2 origin = Vec2::Zero()) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side);
  std::vector<Vec2> points;
  for (int i = 0; i < count; ++i) points.push_back(origin + Vec2(u(rng), u(rng)));
  return points;
}

struct GridCase {
  int count;
  double side;
  double radius;
  std::uint64_t seed;
};

class GridAgainstBruteForce : public ::testing::TestWithParam<GridCase> {};

TEST_P(GridAgainstBruteForce, SamePairsInTheSameOrder) {
  const GridCase c = GetParam();
  const std::vector<Vec2> points = Uniform(c.count, c.side, c.seed);
  const std::vector<IndexPair> expected = BruteForce(points, c.radius);
  EXPECT_EQ(ecaso::PairsWithin(points, c.radius), expected);
  // A bigger cell than the radius still finds exactly the pairs within the radius.
  ecaso::UniformGrid grid;
  grid.Build(points, 2.5 * c.radius);
  std::vector<IndexPair> pairs;
  grid.PairsWithin(c.radius, pairs);
  EXPECT_EQ(pairs, expected);
}

INSTANTIATE_TEST_SUITE_P(Seeded, GridAgainstBruteForce,
                         ::testing::Values(GridCase{2, 10.0, 20.0, 1},       // one cell, one pair
                                           GridCase{50, 100.0, 14.0, 2},     // sparse
                                           GridCase{400, 100.0, 14.0, 3},    // dense: many pairs
                                           GridCase{1000, 632.0, 33.7, 4},   // random-1000 density, planner reach
                                           GridCase{3000, 50.0, 1.0, 5},     // many points a cell
                                           GridCase{500, 1e6, 1e-3, 6}));    // far more cells than points

TEST(UniformGrid, PointsOnCellBoundariesAndNegativeCoordinatesAreFound) {
  // Exact multiples of the cell size, on both sides of zero, with the pair at exactly the radius.
  std::vector<Vec2> points;
  for (int x = -3; x <= 3; ++x)
    for (int y = -3; y <= 3; ++y) points.emplace_back(2.0 * x, 2.0 * y);
  EXPECT_EQ(ecaso::PairsWithin(points, 2.0), BruteForce(points, 2.0));
  EXPECT_EQ(ecaso::PairsWithin(points, 2.0).size(), 2u * 7u * 6u);  // horizontal and vertical neighbours
}

TEST(UniformGrid, CoincidentPointsAndAFarOutlier) {
  std::vector<Vec2> points = {Vec2(1, 1), Vec2(1, 1), Vec2(1, 1), Vec2(1e12, -1e12), Vec2(1.5, 1)};
  EXPECT_EQ(ecaso::PairsWithin(points, 1.0), (std::vector<IndexPair>{{0, 1}, {0, 2}, {0, 4}, {1, 2}, {1, 4}, {2, 4}}));
}

TEST(UniformGrid, RebuildingReusesTheGridAndForgetsOldPoints) {
  ecaso::UniformGrid grid;
  std::vector<IndexPair> pairs;
  const std::vector<Vec2> first = Uniform(300, 100.0, 11);
  grid.Build(first, 8.0);
  grid.PairsWithin(8.0, pairs);
  EXPECT_EQ(pairs, BruteForce(first, 8.0));
  const std::vector<Vec2> second = Uniform(120, 60.0, 12, Vec2(-30.0, 5.0));
  grid.Build(second, 8.0);
  grid.PairsWithin(8.0, pairs);
  EXPECT_EQ(pairs, BruteForce(second, 8.0));
}

TEST(UniformGrid, ForEachNearVisitsEveryPointWithinOneCellOnce) {
  const std::vector<Vec2> points = Uniform(800, 120.0, 21);
  ecaso::UniformGrid grid;
  grid.Build(points, 5.0);
  const std::vector<Vec2> probes = Uniform(200, 130.0, 22, Vec2(-5.0, -5.0));
  for (const Vec2& probe : probes) {
    std::vector<int> seen(points.size(), 0);
    grid.ForEachNear(probe, [&](int j) { ++seen[static_cast<std::size_t>(j)]; });
    for (std::size_t j = 0; j < points.size(); ++j) {
      ASSERT_LE(seen[j], 1);
      if ((points[j] - probe).norm() <= 5.0) {
        ASSERT_EQ(seen[j], 1) << "point " << j << " missed";
      }
    }
  }
}

TEST(UniformGrid, EmptyAndSinglePointSetsHaveNoPairs) {
  EXPECT_TRUE(ecaso::PairsWithin({}, 1.0).empty());
  EXPECT_TRUE(ecaso::PairsWithin({Vec2(3, 4)}, 1.0).empty());
}

}  // namespace
