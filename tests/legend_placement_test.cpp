// The legend goes where it hides the least: checked against counts made here, corner by corner.
#include "legend_placement.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

namespace {

using ecaso::render::LegendPlacement;
using ecaso::render::internal::LeastCrowdedCorner;

using Points = std::vector<std::pair<double, double>>;

int CountInBox(const Points& points, double x0, double x1, double y0, double y1) {
  int count = 0;
  for (const auto& [x, y] : points) count += (x >= x0 && x <= x1 && y >= y0 && y <= y1) ? 1 : 0;
  return count;
}

TEST(LegendPlacement, AvoidsTheCornerWhereTheDataAre) {
  // A curve falling from the top-left to the bottom-right, as extra distance against epsilon.
  Points falling;
  for (int i = 0; i <= 100; ++i) falling.emplace_back(i / 100.0, 1.0 - i / 100.0);
  const auto choice = LeastCrowdedCorner(falling, 0.3, 0.3);
  EXPECT_TRUE(choice.corner == LegendPlacement::kTopRight || choice.corner == LegendPlacement::kBottomLeft);
  EXPECT_EQ(choice.covered, 0);
  // Data in the top-right too: only the bottom-left is free.
  Points more = falling;
  for (int i = 0; i <= 20; ++i) more.emplace_back(0.8 + i / 100.0, 0.9);
  const auto second = LeastCrowdedCorner(more, 0.3, 0.3);
  EXPECT_EQ(second.corner, LegendPlacement::kBottomLeft);
  EXPECT_EQ(second.covered, 0);
}

TEST(LegendPlacement, TiesGoToTopLeftThenClockwise) {
  EXPECT_EQ(LeastCrowdedCorner({}, 0.3, 0.3).corner, LegendPlacement::kTopLeft);
  const Points top_left_only = {{0.1, 0.9}};
  EXPECT_EQ(LeastCrowdedCorner(top_left_only, 0.3, 0.3).corner, LegendPlacement::kTopRight);
}

TEST(LegendPlacement, ReportsTheLeastCountOfAnyCorner) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Points points;
    const int count = 1 + trial * 7;
    // Skewed towards a random corner so the answer varies.
    const double cx = unit(rng), cy = unit(rng);
    for (int i = 0; i < count; ++i) points.emplace_back(cx + (unit(rng) - cx) * unit(rng), cy + (unit(rng) - cy) * unit(rng));
    const double w = 0.2 + 0.3 * unit(rng), h = 0.2 + 0.3 * unit(rng);
    const std::map<LegendPlacement, int> counted = {
        {LegendPlacement::kTopLeft, CountInBox(points, 0.0, w, 1.0 - h, 1.0)},
        {LegendPlacement::kTopRight, CountInBox(points, 1.0 - w, 1.0, 1.0 - h, 1.0)},
        {LegendPlacement::kBottomRight, CountInBox(points, 1.0 - w, 1.0, 0.0, h)},
        {LegendPlacement::kBottomLeft, CountInBox(points, 0.0, w, 0.0, h)}};
    int least = count + 1;
    for (const auto& [corner, n] : counted) least = std::min(least, n);
    const auto choice = LeastCrowdedCorner(points, w, h);
    EXPECT_EQ(choice.covered, least) << "trial " << trial;
    EXPECT_EQ(counted.at(choice.corner), least) << "trial " << trial;
  }
}

}  // namespace
