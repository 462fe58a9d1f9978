// RouteMap's shortest routes against closed forms, brute force and an independent clearance
// computation, and the reachability check of Validate().
#include "airspace/route_map.h"
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::Obstacle;
using ecaso::ObstacleShape;
using ecaso::Ring;
using ecaso::Vec2;
using ecaso::internal::RouteMap;


double Length(const std::vector<Vec2>& route) {
  double sum = 0.0;
  for (std::size_t i = 1; i < route.size(); ++i) sum += (route[i] - route[i - 1]).norm();
  return sum;
}

Obstacle Polygon(const std::string& name, Ring outer, double buffer, std::vector<Ring> holes = {}) {
  Obstacle o;
  o.name = name;
  o.outer = std::move(outer);
  o.holes = std::move(holes);
  o.buffer = buffer;
  return o;
}

Obstacle Box(const std::string& name, Vec2 lo, Vec2 hi, double buffer = 0.0) {
  return Polygon(name, {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}}, buffer);
}

// A rectangle of half sizes `half` turned by `turn` about `center`, grown by `grow` on every side.
Ring Rectangle(const Vec2& center, const Vec2& half, double turn, double grow = 0.0) {
  const Vec2 u(std::cos(turn), std::sin(turn)), v(-std::sin(turn), std::cos(turn));
  const double w = half.x() + grow, h = half.y() + grow;
  return {center - w * u - h * v, center + w * u - h * v, center + w * u + h * v, center - w * u + h * v};
}

double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

bool InRing(const Vec2& p, const Ring& ring) {  // crossing number
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    if ((ring[i].y() > p.y()) != (ring[j].y() > p.y()) &&
        p.x() < (ring[j].x() - ring[i].x()) * (p.y() - ring[i].y()) / (ring[j].y() - ring[i].y()) + ring[i].x())
      in = !in;
  return in;
}

// Signed distance from p to the obstacle itself (buffer not included), negative inside.
double Distance(const Obstacle& o, const Vec2& p) {
  if (o.shape == ObstacleShape::kCircle) return (p - o.center).norm() - o.radius;
  double d = std::numeric_limits<double>::infinity();
  const auto ring_distance = [&](const Ring& r) {
    for (std::size_t i = 0; i < r.size(); ++i) d = std::min(d, SegmentDistance(p, r[i], r[(i + 1) % r.size()]));
  };
  ring_distance(o.outer);
  bool inside = InRing(p, o.outer);
  for (const Ring& hole : o.holes) {
    ring_distance(hole);
    if (InRing(p, hole)) inside = false;
  }
  return inside ? -d : d;
}

// The least, over points 1 cm apart along the route, of the distance to any obstacle beyond its buffer.
double LeastMargin(const std::vector<Obstacle>& obstacles, const std::vector<Vec2>& route) {
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < route.size(); ++i) {
    const int samples = 2 + static_cast<int>((route[i] - route[i - 1]).norm() / 0.01);
    for (int s = 0; s <= samples; ++s) {
      const Vec2 p = route[i - 1] + (route[i] - route[i - 1]) * (static_cast<double>(s) / samples);
      for (const Obstacle& o : obstacles) least = std::min(least, Distance(o, p) - o.buffer);
    }
  }
  return least;
}

TEST(RouteMap, StraightClearLineIsTwoPoints) {
  const RouteMap map({Box("b", {10, 10}, {20, 20}, 1.0)}, 0.5);
  const auto route = map.Route({0, 0}, {30, 0});
  ASSERT_TRUE(route);
  ASSERT_EQ(route->size(), 2u);
  EXPECT_EQ((*route)[0], Vec2(0, 0));
  EXPECT_EQ((*route)[1], Vec2(30, 0));
}

TEST(RouteMap, AroundASquareTheClosedForm) {
  // Square [-5, 5]^2, buffer 1, clearance 0.5: the grown square's half side is H = 6.5, and the
  // route from (-20, 0) to (20, 0) runs to (-H, H), along the top, and down to the target.
  const double h = 5.0, buffer = 1.0, clearance = 0.5, L = 20.0, H = h + buffer + clearance;
  const RouteMap map({Box("sq", {-h, -h}, {h, h}, buffer)}, clearance);
  const auto route = map.Route({-L, 0}, {L, 0});
  ASSERT_TRUE(route);
  EXPECT_EQ(route->size(), 4u);
  EXPECT_NEAR(Length(*route), 2.0 * std::hypot(L - H, H) + 2.0 * H, 1e-6);
}

TEST(RouteMap, CornerCostsTakeTheRouteRoundTheOtherSide) {
  // From (-L, y0) to (L, y0) round the square grown to half side H: over the top is shorter by
  // gap = 2 (hypot(L - H, H + y0) - hypot(L - H, H - y0)); a cost on the two top corners that
  // exceeds it sends the route under, through the two bottom corners, and one below it does not.
  const double h = 5.0, buffer = 1.0, clearance = 0.5, L = 20.0, y0 = 1.0, H = h + buffer + clearance;
  const double gap = 2.0 * (std::hypot(L - H, H + y0) - std::hypot(L - H, H - y0));
  const RouteMap map({Box("sq", {-h, -h}, {h, h}, buffer)}, clearance);
  ASSERT_EQ(map.corner_count(), 4);
  for (const double share : {0.4, 0.6}) {
    const RouteMap::CornerCost cost = [&](int, int to) { return map.corner(to).y() > 0.0 ? share * gap : 0.0; };
    std::vector<int> corners;
    const auto route = map.Route({-L, y0}, {L, y0}, cost, &corners);
    ASSERT_TRUE(route);
    ASSERT_EQ(corners.size(), 2u);
    const double side = share < 0.5 ? H : -H;
    for (const int c : corners) EXPECT_NEAR(map.corner(c).y(), side, 1e-6) << share;
    EXPECT_NEAR(Length(*route), 2.0 * std::hypot(L - H, H - (share < 0.5 ? y0 : -y0)) + 2.0 * H, 1e-6);
  }
}

TEST(RouteMap, AroundACircleBetweenTheTangentArcAndItsPolygon) {
  Obstacle mast;
  mast.name = "mast";
  mast.shape = ObstacleShape::kCircle;
  mast.center = {0, 0};
  mast.radius = 5.0;
  mast.buffer = 1.0;
  const double clearance = 1.0, R = 7.0, L = 30.0;
  const RouteMap map({mast}, clearance);
  const auto route = map.Route({-L, 0}, {L, 0});
  ASSERT_TRUE(route);
  // Tangent, arc, tangent around the circle of radius R.
  const double exact = 2.0 * std::sqrt(L * L - R * R) + R * (std::numbers::pi - 2.0 * std::acos(R / L));
  EXPECT_GE(Length(*route), exact - 1e-9);
  EXPECT_LE(Length(*route), exact * 1.02);
  EXPECT_GE(LeastMargin({mast}, *route), clearance - 1e-6);
}

// Whether the segment [p, q] stays out of the open convex polygon (anticlockwise or not):
// a separating axis among the polygon's edge normals and the segment's normal.
bool OutsideConvex(const Vec2& p, const Vec2& q, const Ring& poly) {
  const double eps = 1e-7;
  std::vector<Vec2> axes;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 e = poly[(i + 1) % poly.size()] - poly[i];
    axes.emplace_back(-e.y(), e.x());
  }
  if ((q - p).norm() > 0) axes.emplace_back(-(q - p).y(), (q - p).x());
  for (Vec2 axis : axes) {
    axis.normalize();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec2& v : poly) lo = std::min(lo, v.dot(axis)), hi = std::max(hi, v.dot(axis));
    const double a = std::min(p.dot(axis), q.dot(axis)), b = std::max(p.dot(axis), q.dot(axis));
    if (b <= lo + eps || a >= hi - eps) return true;
  }
  return false;
}

TEST(RouteMap, MatchesBruteForceOnSmallRandomScenes) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> at(0.0, 100.0), half(4.0, 20.0), turn(0.0, std::numbers::pi);
  const double buffer = 0.5, clearance = 1.0;
  int compared = 0;
  for (int scene = 0; scene < 40; ++scene) {
    std::vector<Obstacle> obstacles;
    std::vector<Ring> grown;
    std::vector<Vec2> corners;
    for (int k = 0; k < 3; ++k) {
      const Vec2 c(at(rng), at(rng)), hs(half(rng), half(rng) / 3.0);
      const double t = turn(rng);
      obstacles.push_back(Polygon("r" + std::to_string(k), Rectangle(c, hs, t), buffer));
      grown.push_back(Rectangle(c, hs, t, buffer + clearance));
      corners.insert(corners.end(), grown.back().begin(), grown.back().end());
    }
    const auto clear = [&](const Vec2& p, const Vec2& q) {
      return std::all_of(grown.begin(), grown.end(), [&](const Ring& g) { return OutsideConvex(p, q, g); });
    };
    const auto free_point = [&] {
      for (;;) {
        const Vec2 p(at(rng), at(rng));
        if (std::all_of(grown.begin(), grown.end(), [&](const Ring& g) { return !InRing(p, g); }) &&
            std::all_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) { return Distance(o, p) > buffer + clearance + 1e-3; }))
          return p;
      }
    };
    const RouteMap map(obstacles, clearance);
    for (int query = 0; query < 5; ++query) {
      const Vec2 a = free_point(), b = free_point();
      // Every path through at most 3 distinct grown corners.
      double best = clear(a, b) ? (b - a).norm() : std::numeric_limits<double>::infinity();
      std::vector<Vec2> best_path;
      const auto consider = [&](double length, std::vector<Vec2> path) {
        if (length < best) best = length, best_path = std::move(path);
      };
      const std::size_t n = corners.size();
      for (std::size_t i = 0; i < n; ++i) {
        if (!clear(a, corners[i])) continue;
        const double di = (corners[i] - a).norm();
        if (clear(corners[i], b)) consider(di + (b - corners[i]).norm(), {corners[i]});
        for (std::size_t j = 0; j < n; ++j) {
          if (j == i || !clear(corners[i], corners[j])) continue;
          const double dj = di + (corners[j] - corners[i]).norm();
          if (clear(corners[j], b)) consider(dj + (b - corners[j]).norm(), {corners[i], corners[j]});
          for (std::size_t k = 0; k < n; ++k)
            if (k != i && k != j && clear(corners[j], corners[k]) && clear(corners[k], b))
              consider(dj + (corners[k] - corners[j]).norm() + (b - corners[k]).norm(), {corners[i], corners[j], corners[k]});
        }
      }
      const auto route = map.Route(a, b);
      const auto text = [](const std::vector<Vec2>& path) {
        std::string out;
        for (const Vec2& v : path) out += " (" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ")";
        return out;
      };
      SCOPED_TRACE("scene " + std::to_string(scene) + " query " + std::to_string(query) + ": from" + text({a}) + " to" +
                   text({b}) + ", brute force via" + text(best_path) + ", route" + (route ? text(*route) : " none"));
      if (!route) {
        EXPECT_TRUE(std::isinf(best));
        continue;
      }
      for (std::size_t i = 1; i < route->size(); ++i) EXPECT_TRUE(clear((*route)[i - 1], (*route)[i]));
      if (route->size() <= 5) EXPECT_NEAR(Length(*route), best, 1e-6);
      else EXPECT_LE(Length(*route), best + 1e-6);
      ++compared;
    }
  }
  EXPECT_GE(compared, 150);
}

// A star-shaped (concave) polygon with n vertices around c.
Ring Star(std::mt19937& rng, const Vec2& c, double r, int n) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Ring ring;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    ring.push_back(c + r * (0.4 + 0.6 * unit(rng)) * Vec2(std::cos(a), std::sin(a)));
  }
  return ring;
}

TEST(RouteMap, EveryRouteSegmentKeepsTheClearance) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> at(0.0, 120.0);
  std::vector<Obstacle> obstacles;
  for (int k = 0; k < 12; ++k)
    obstacles.push_back(Polygon("s" + std::to_string(k), Star(rng, {at(rng), at(rng)}, 12.0, 7), 0.5 * (k % 3)));
  obstacles.push_back(Polygon("yard", Rectangle({60, 60}, {15, 10}, 0.3), 1.0, {Rectangle({60, 60}, {8, 4}, 0.3)}));
  Obstacle mast;
  mast.name = "mast";
  mast.shape = ObstacleShape::kCircle;
  mast.center = {30, 90};
  mast.radius = 6.0;
  mast.buffer = 1.0;
  obstacles.push_back(mast);
  const double clearance = 1.5;
  const RouteMap map(obstacles, clearance);
  int routes = 0;
  for (int query = 0; query < 40; ++query) {
    Vec2 a, b;
    const auto free_point = [&] {
      for (;;) {
        const Vec2 p(at(rng), at(rng));
        if (std::all_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) { return Distance(o, p) > o.buffer + clearance * 1.5; }))
          return p;
      }
    };
    a = free_point();
    b = free_point();
    const auto route = map.Route(a, b);
    if (!route) continue;
    ++routes;
    EXPECT_EQ(route->front(), a);
    EXPECT_EQ(route->back(), b);
    EXPECT_GE(LeastMargin(obstacles, *route), clearance - 1e-6) << "query " << query;
    EXPECT_GE(Length(*route), (b - a).norm() - 1e-9);
  }
  EXPECT_GE(routes, 30);
}

TEST(RouteMap, EnclosedTargetHasNoRoute) {
  // A courtyard: a block with a hole; and a closed box of four walls.
  const Obstacle yard = Polygon("courtyard-block", Rectangle({0, 0}, {20, 20}, 0.0), 0.5, {Rectangle({0, 0}, {10, 10}, 0.0)});
  const std::vector<Obstacle> walls{Box("w-south", {50, 0}, {70, 1}), Box("w-north", {50, 19}, {70, 20}),
                                    Box("w-west", {50, 0}, {51, 20}), Box("w-east", {69, 0}, {70, 20})};
  std::vector<Obstacle> all = walls;
  all.push_back(yard);
  const RouteMap map(all, 1.0);
  EXPECT_FALSE(map.Route({-40, 0}, {0, 0}));
  EXPECT_FALSE(map.Route({0, 0}, {-40, 0}));
  EXPECT_FALSE(map.Route({-40, 0}, {60, 10}));
  EXPECT_FALSE(map.Route({0, 0}, {60, 10}));
  const auto inside = map.Route({-5, -5}, {5, 5});  // within the courtyard
  ASSERT_TRUE(inside);
  EXPECT_EQ(inside->size(), 2u);
  EXPECT_TRUE(map.Route({-40, 0}, {40, 10}));
  // A clearance too wide for the gap between the walls of a box with an opening closes it.
  std::vector<Obstacle> open = {Box("w-south", {50, 0}, {70, 1}), Box("w-north", {50, 19}, {70, 20}),
                                Box("w-west", {50, 0}, {51, 20}), Box("w-east-1", {69, 0}, {70, 9}),
                                Box("w-east-2", {69, 11}, {70, 20})};
  EXPECT_TRUE(RouteMap(open, 0.9).Route({60, 10}, {90, 10}));
  EXPECT_FALSE(RouteMap(open, 1.1).Route({60, 10}, {90, 10}));
}

TEST(RouteMap, AnEndNearAWallLeavesByItsShortestWay) {
  const std::vector<Obstacle> square{Box("sq", {0, 0}, {10, 10})};
  const RouteMap map(square, 2.0);
  const auto route = map.Route({5, 11}, {5, 30});
  ASSERT_TRUE(route);
  ASSERT_EQ(route->size(), 3u);
  EXPECT_NEAR(((*route)[1] - Vec2(5, 12)).norm(), 0.0, 1e-6);
  // And joins the same way at the far end.
  const auto back = map.Route({5, 30}, {5, 11});
  ASSERT_TRUE(back);
  ASSERT_EQ(back->size(), 3u);
  EXPECT_NEAR(((*back)[1] - Vec2(5, 12)).norm(), 0.0, 1e-6);
  EXPECT_EQ(back->back(), Vec2(5, 11));
}

ecaso::Scenario Courtyard() {
  ecaso::Scenario s;
  s.obstacles.push_back(Polygon("courtyard-block", Rectangle({0, 0}, {20, 20}, 0.0), 0.5, {Rectangle({0, 0}, {10, 10}, 0.0)}));
  s.obstacles.push_back(Box("shed", {40, 40}, {45, 45}));
  for (int k = 0; k < 3; ++k) {
    ecaso::UavSpec u;
    u.id = "u" + std::to_string(k);
    u.start = {-40.0, 10.0 * k};
    u.target = {40.0, 10.0 * k};
    u.radius = 0.5 + 0.25 * k;
    s.uavs.push_back(u);
  }
  return s;
}

std::vector<ecaso::FieldError> At(const std::vector<ecaso::FieldError>& errors, const std::string& path) {
  std::vector<ecaso::FieldError> out;
  for (const auto& e : errors)
    if (e.path == path) out.push_back(e);
  return out;
}

TEST(RouteValidation, EnclosedTargetNamesTheUavAndTheObstacle) {
  ecaso::Scenario s = Courtyard();
  EXPECT_TRUE(ecaso::Validate(s, {}).empty());
  s.uavs[2].target = {2, 3};
  const auto errors = ecaso::Validate(s, {});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "uavs[2].target");
  EXPECT_NE(errors[0].message.find("UAV \"u2\" cannot be reached"), std::string::npos) << errors[0].message;
  EXPECT_NE(errors[0].message.find("obstacle \"courtyard-block\" encloses it"), std::string::npos) << errors[0].message;
}

TEST(RouteValidation, EnclosedWaypointAndEnclosedStart) {
  ecaso::Scenario s = Courtyard();
  s.uavs[0].waypoints.push_back({{-2, 4}, 1.0});
  s.uavs[1].start = {1, 1};
  const auto errors = ecaso::Validate(s, {});
  const auto waypoint = At(errors, "uavs[0].waypoints[0].position");
  ASSERT_EQ(waypoint.size(), 1u);
  EXPECT_NE(waypoint[0].message.find("\"u0\""), std::string::npos);
  EXPECT_NE(waypoint[0].message.find("\"courtyard-block\" encloses it"), std::string::npos) << waypoint[0].message;
  const auto target = At(errors, "uavs[1].target");
  ASSERT_EQ(target.size(), 1u);
  EXPECT_NE(target[0].message.find("encloses uavs[1].start"), std::string::npos) << target[0].message;
  EXPECT_EQ(errors.size(), 2u);
  // A session's start is optional: only waypoint to waypoint and on to the target count.
  const auto session = ecaso::Validate(s, {}, {}, ecaso::ValidationScope::kSession);
  EXPECT_TRUE(At(session, "uavs[1].target").empty());
  EXPECT_EQ(At(session, "uavs[0].target").size(), 1u);  // from the enclosed waypoint
}

}  // namespace

namespace {

TEST(RouteValidation, ASelfIntersectingObstacleIsLeftToTheObstacleChecks) {
  ecaso::Scenario s = Courtyard();
  s.obstacles.push_back(Polygon("bowtie", {{60, 0}, {70, 10}, {70, 0}, {60, 10}}, 0.0));
  s.obstacles.push_back(Polygon("spike", {{80, 0}, {90, 0}, {80, 0.0}, {85, 5}}, 0.0));
  s.uavs[0].target = {1, 1};
  EXPECT_NO_THROW(ecaso::Validate(s, {}));
}

}  // namespace
