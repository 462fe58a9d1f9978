// ObstacleMap against brute force over every edge of random polygons with holes and circles:
// Near, SignedDistance (an independent crossing-number test), SegmentClearance (dense sampling)
// and Candidates (a superset).
#include "airspace/obstacle_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <tuple>
#include <vector>

namespace {

using ecaso::Obstacle;
using ecaso::ObstacleShape;
using ecaso::Ring;
using ecaso::Vec2;
using ecaso::internal::ObstacleMap;

// A star-shaped ring around c: sorted angles, radii in [r_lo, r_hi], so it is simple.
Ring StarRing(std::mt19937_64& rng, const Vec2& c, double r_lo, double r_hi, int n, bool clockwise) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi), radius(r_lo, r_hi);
  std::vector<double> angles(static_cast<std::size_t>(n));
  for (double& a : angles) a = angle(rng);
  std::sort(angles.begin(), angles.end());
  if (clockwise) std::reverse(angles.begin(), angles.end());
  Ring ring;
  for (double a : angles) {
    const double r = radius(rng);
    ring.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
  return ring;
}

std::vector<Obstacle> RandomObstacles(std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> where(0.0, 100.0), buffer(0.0, 2.0);
  std::uniform_int_distribution<int> vertices(3, 14);
  std::vector<Obstacle> out;
  for (int k = 0; k < count; ++k) {
    Obstacle o;
    o.name = "o" + std::to_string(k);
    const Vec2 c(where(rng), where(rng));
    o.buffer = buffer(rng);
    if (k % 4 == 3) {
      o.shape = ObstacleShape::kCircle;
      o.center = c;
      o.radius = 1.0 + buffer(rng) * 3.0;
    } else {
      o.outer = StarRing(rng, c, 5.0, 12.0, vertices(rng), k % 2 == 0);
      // A hole well inside the outer ring (its radii below the outer's least).
      if (k % 3 != 0) o.holes.push_back(StarRing(rng, c, 1.0, 3.5, vertices(rng), k % 2 == 1));
    }
    out.push_back(o);
  }
  return out;
}

double SegmentDistance(const Vec2& a, const Vec2& b, const Vec2& p, Vec2* nearest = nullptr) {
  const Vec2 d = b - a;
  double t = d.squaredNorm() > 0 ? (p - a).dot(d) / d.squaredNorm() : 0.0;
  t = std::max(0.0, std::min(1.0, t));
  const Vec2 q = a + t * d;
  if (nearest) *nearest = q;
  return (p - q).norm();
}

struct Edge {
  int feature;
  Vec2 a, b;
};
std::vector<Edge> EdgesOf(const Obstacle& o) {
  std::vector<Edge> edges;
  int f = 0;
  auto add = [&](const Ring& r) {
    for (std::size_t i = 0; i < r.size(); ++i) edges.push_back({f++, r[i], r[(i + 1) % r.size()]});
  };
  add(o.outer);
  for (const Ring& h : o.holes) add(h);
  return edges;
}

// Crossing number over every ring: a point is in the region when a ray crosses an odd number of edges.
bool CrossingInside(const Obstacle& o, const Vec2& p) {
  int crossings = 0;
  for (const Edge& e : EdgesOf(o)) {
    if ((e.a.y() > p.y()) == (e.b.y() > p.y())) continue;
    const double x = e.a.x() + (p.y() - e.a.y()) / (e.b.y() - e.a.y()) * (e.b.x() - e.a.x());
    if (x > p.x()) ++crossings;
  }
  return crossings % 2 == 1;
}

double BruteSigned(const Obstacle& o, const Vec2& p) {
  if (o.shape == ObstacleShape::kCircle) return (p - o.center).norm() - o.radius;
  double d = 1e300;
  for (const Edge& e : EdgesOf(o)) d = std::min(d, SegmentDistance(e.a, e.b, p));
  return CrossingInside(o, p) ? -d : d;
}

TEST(ObstacleMap, NearEqualsBruteForceOverAllEdges) {
  const std::vector<Obstacle> obstacles = RandomObstacles(11, 60);
  const ObstacleMap map(obstacles);
  ASSERT_EQ(map.size(), 60);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> where(-10.0, 110.0), range(0.0, 15.0);
  std::vector<ObstacleMap::Nearby> found;
  found.reserve(256);
  const auto capacity = found.capacity();
  for (int q = 0; q < 300; ++q) {
    const Vec2 p(where(rng), where(rng));
    const double r = range(rng);
    struct Hit {
      int obstacle, feature;
      Vec2 nearest;
      double distance;
    };
    std::vector<Hit> brute;
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
      const Obstacle& o = obstacles[k];
      if (o.shape == ObstacleShape::kCircle) {
        const double d = std::abs((p - o.center).norm() - o.radius);
        if (d <= r) brute.push_back({static_cast<int>(k), 0, o.center + (p - o.center).normalized() * o.radius, d});
        continue;
      }
      for (const Edge& e : EdgesOf(o)) {
        Vec2 q2;
        const double d = SegmentDistance(e.a, e.b, p, &q2);
        if (d <= r) brute.push_back({static_cast<int>(k), e.feature, q2, d});
      }
    }
    map.Near(p, r, found);
    ASSERT_EQ(found.size(), brute.size()) << "query " << q;
    for (std::size_t i = 0; i < brute.size(); ++i) {
      EXPECT_EQ(found[i].obstacle, brute[i].obstacle);
      EXPECT_EQ(found[i].feature, brute[i].feature);
      EXPECT_NEAR(found[i].distance, brute[i].distance, 1e-9);
      EXPECT_LT((found[i].nearest - brute[i].nearest).norm(), 1e-9);
    }
  }
  EXPECT_EQ(found.capacity(), capacity);
}

TEST(ObstacleMap, SignedDistanceMatchesCrossingNumberAndEdgeDistance) {
  const std::vector<Obstacle> obstacles = RandomObstacles(12, 40);
  const ObstacleMap map(obstacles);
  std::mt19937_64 rng(6);
  std::normal_distribution<double> offset(0.0, 8.0);
  int inside = 0, in_hole = 0;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[k];
    const Vec2 c = o.shape == ObstacleShape::kCircle ? o.center : o.outer[0];
    for (int q = 0; q < 200; ++q) {
      // Around the obstacle, with some points far off.
      const Vec2 p = c + Vec2(offset(rng), offset(rng)) * (q % 10 == 0 ? 10.0 : 1.0);
      const double expected = BruteSigned(o, p);
      EXPECT_NEAR(map.SignedDistance(static_cast<int>(k), p), expected, 1e-9) << o.name << " q " << q;
      inside += expected < 0;
      Obstacle outer_only = o;
      outer_only.holes.clear();
      if (!o.holes.empty() && expected > 0 && CrossingInside(outer_only, p)) ++in_hole;
    }
  }
  EXPECT_GT(inside, 500);  // both signs exercised, holes too
  EXPECT_GT(in_hole, 20);
}

TEST(ObstacleMap, SegmentClearanceMatchesDenseSampling) {
  const std::vector<Obstacle> obstacles = RandomObstacles(13, 16);
  const ObstacleMap map(obstacles);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> offset(0.0, 9.0);
  constexpr int kSamples = 1001;
  int crossing = 0;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[k];
    const Vec2 c = o.shape == ObstacleShape::kCircle ? o.center : o.outer[0];
    for (int q = 0; q < 25; ++q) {
      const Vec2 a = c + Vec2(offset(rng), offset(rng)), b = c + Vec2(offset(rng), offset(rng));
      double least = 1e300;
      for (int i = 0; i < kSamples; ++i) least = std::min(least, BruteSigned(o, a + (b - a) * (i / double(kSamples - 1))));
      const double h = (b - a).norm() / (kSamples - 1);
      const double got = map.SegmentClearance(static_cast<int>(k), a, b);
      // The signed distance is 1-Lipschitz: the true least is within h / 2 below the sampled one.
      EXPECT_LE(got, least + 1e-7) << o.name << " q " << q;
      EXPECT_GE(got, least - 0.5 * h - 1e-7) << o.name << " q " << q;
      EXPECT_LE(got, std::min(BruteSigned(o, a), BruteSigned(o, b)) + 1e-9);
      crossing += least < 0;
    }
  }
  EXPECT_GT(crossing, 30);
}

TEST(ObstacleMap, CandidatesAreASupersetOfBruteForce) {
  const std::vector<Obstacle> obstacles = RandomObstacles(14, 80);
  const ObstacleMap map(obstacles);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> where(-10.0, 110.0), step(-6.0, 6.0), grow(0.0, 3.0);
  std::vector<int> out;
  int total = 0;
  for (int q = 0; q < 60; ++q) {
    const Vec2 a(where(rng), where(rng));
    const Vec2 b = a + Vec2(step(rng), step(rng));
    const double g = grow(rng);
    map.Candidates(a, b, g, out);
    EXPECT_TRUE(std::is_sorted(out.begin(), out.end()));
    EXPECT_EQ(std::adjacent_find(out.begin(), out.end()), out.end());
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
      double least = 1e300;
      for (int i = 0; i <= 100; ++i) least = std::min(least, BruteSigned(obstacles[k], a + (b - a) * (i / 100.0)));
      if (least <= obstacles[k].buffer + g) {
        ++total;
        EXPECT_TRUE(std::binary_search(out.begin(), out.end(), static_cast<int>(k))) << "query " << q << " obstacle " << k;
      }
    }
  }
  EXPECT_GT(total, 15);
}

double Area2(const Ring& r) {
  double a = 0;
  for (std::size_t i = 0; i < r.size(); ++i) a += r[i].x() * r[(i + 1) % r.size()].y() - r[(i + 1) % r.size()].x() * r[i].y();
  return a;
}

TEST(ObstacleMap, ConvexAndItsAnticlockwiseRing) {
  Obstacle hexagon;  // clockwise, with a vertex (10, 5) that makes no turn
  hexagon.name = "hex";
  hexagon.outer = {{0, 0}, {0, 10}, {10, 10}, {10, 5}, {10, 0}, {5, -3}};
  Obstacle star;
  star.name = "star";
  star.outer = {{0, 0}, {10, 0}, {10, 10}, {5, 3}, {0, 10}};
  Obstacle holed;
  holed.name = "holed";
  holed.outer = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  holed.holes = {{{2, 2}, {4, 2}, {4, 4}}};
  Obstacle circle;
  circle.name = "c";
  circle.shape = ObstacleShape::kCircle;
  circle.radius = 2;
  const ObstacleMap map({hexagon, star, holed, circle});
  EXPECT_TRUE(map.Convex(0));
  EXPECT_FALSE(map.Convex(1));
  EXPECT_FALSE(map.Convex(2));
  EXPECT_TRUE(map.Convex(3));
  const Ring& ring = map.ConvexRing(0);
  ASSERT_EQ(ring.size(), 5u);  // the collinear vertex makes no face
  EXPECT_GT(Area2(ring), 0.0);
  EXPECT_EQ(std::find(ring.begin(), ring.end(), Vec2(10, 5)), ring.end());
  for (const Vec2& v : ring) EXPECT_NE(std::find(hexagon.outer.begin(), hexagon.outer.end(), v), hexagon.outer.end());
  EXPECT_TRUE(map.ConvexRing(1).empty());
  EXPECT_TRUE(map.ConvexRing(3).empty());
}

TEST(ObstacleMap, EmptyMapAnswersNothing) {
  const ObstacleMap map;
  EXPECT_TRUE(map.empty());
  std::vector<ObstacleMap::Nearby> near{{}};
  map.Near(Vec2(1, 2), 100.0, near);
  EXPECT_TRUE(near.empty());
  std::vector<int> candidates{1};
  map.Candidates(Vec2(0, 0), Vec2(5, 5), 1.0, candidates);
  EXPECT_TRUE(candidates.empty());
}

}  // namespace
