// Obstacles and zones in 3D as prisms: a UAV flies over a building lower than the ceiling, under
// a zone whose floor is above it, and round one taller than the ceiling; the vertical keep-out
// row's rate against Monte Carlo; the prism clearance (incursions, the ledger) against sampling
// with Boost.Geometry's own distance and point-in-polygon.
#include "test_support.h"
#include "airspace/obstacle_map.h"
#include "controller/keep_out_rule.h"
#include "ecaso/mission.h"
#include "ecaso/validation.h"
#include "step/planners_internal.h"

#include <boost/geometry.hpp>
#include <boost/math/distributions/normal.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::Obstacle;
using ecaso::Scenario;
using ecaso::Vec2;

// A 20 m square block across the line y = 0 from x = 20 to 40.
Obstacle Block(std::optional<double> lower, std::optional<double> upper) {
  Obstacle o;
  o.name = "block";
  o.outer = {Vec2(20, -10), Vec2(40, -10), Vec2(40, 10), Vec2(20, 10)};
  o.lower = lower;
  o.upper = upper;
  return o;
}

// One UAV from (0, 0) to (60, 0) at altitude z, in a band [0, 60] m.
Scenario Crossing(double z, const Obstacle& block) {
  Scenario s;
  s.dimensions = 3;
  s.altitude = ecaso::AltitudeBand{0.0, 60.0};
  s.uavs = {ecaso::test::Uav3("a", Vec2(0, 0), z, Vec2(60, 0), z, 1.5)};
  s.obstacles = {block};
  s.max_steps = 200;
  return s;
}

struct Flight {
  ecaso::MissionResult result;
  double widest = 0.0;    // largest |y|, m
  double highest = 0.0;   // largest true altitude over the block's footprint, m
  double lowest = 1e9;    // least true altitude over it, m
};

Flight Fly(const Scenario& s) {
  EXPECT_TRUE(ecaso::Validate(s).empty());
  Flight f{ecaso::RunMission(s)};
  const ecaso::Trajectory& t = f.result.trajectories.at(0);
  for (std::size_t i = 0; i < t.true_pos.size(); ++i) {
    f.widest = std::max(f.widest, std::abs(t.true_pos[i].y()));
    if (t.true_pos[i].x() >= 20.0 && t.true_pos[i].x() <= 40.0 && std::abs(t.true_pos[i].y()) <= 10.0) {
      f.highest = std::max(f.highest, t.true_z[i]);
      f.lowest = std::min(f.lowest, t.true_z[i]);
    }
  }
  return f;
}

TEST(Prism3d, FliesOverOrUnderAPrismTheBandLeavesRoomForAndRoundOneItDoesNot) {
  // Margin over a top: r + Phi^-1(1 - 0.01) 1.5 = 4.0 m.
  const double margin = 0.5 + 2.3263478740408408 * 1.5;
  {
    // Already above a 10 m building: straight over it.
    const Flight f = Fly(Crossing(20.0, Block(std::nullopt, 10.0)));
    EXPECT_EQ(f.result.status, ecaso::MissionStatus::kCompleted);
    EXPECT_EQ(f.result.metrics.incursions, 0);
    EXPECT_LT(f.widest, 1.0);
  }
  {
    // At 20 m before a 30 m building under a 60 m ceiling: it climbs over instead of round.
    const Flight f = Fly(Crossing(20.0, Block(std::nullopt, 30.0)));
    EXPECT_EQ(f.result.status, ecaso::MissionStatus::kCompleted);
    EXPECT_EQ(f.result.metrics.incursions, 0);
    EXPECT_LT(f.widest, 1.0);
    EXPECT_GT(f.lowest, 30.0 + 0.5);
    EXPECT_LT(f.highest, 30.0 + margin + 6.0);
  }
  {
    // Under a zone from 40 m up: straight under it.
    const Flight f = Fly(Crossing(20.0, Block(40.0, std::nullopt)));
    EXPECT_EQ(f.result.status, ecaso::MissionStatus::kCompleted);
    EXPECT_EQ(f.result.metrics.incursions, 0);
    EXPECT_LT(f.widest, 1.0);
  }
  {
    // A 100 m tower under a 60 m ceiling: round it, clear of the 10 m half-width.
    const Flight f = Fly(Crossing(20.0, Block(std::nullopt, 100.0)));
    EXPECT_EQ(f.result.status, ecaso::MissionStatus::kCompleted);
    EXPECT_EQ(f.result.metrics.incursions, 0);
    EXPECT_GT(f.widest, 10.5);
  }
}

TEST(Prism3d, TheWorldCountsAStraightFlightThroughAPrismAndNotOneOverIt) {
  for (const double z : {8.0, 20.0}) {
    Scenario s = Crossing(z, Block(std::nullopt, 10.0));
    s.planner.method = ecaso::PlannerMethod::kNone;
    const ecaso::MissionResult result = ecaso::RunMission(s);
    // The body of 0.5 m at 8 m meets the 10 m top; at 20 m it is 9.5 m above it.
    EXPECT_EQ(result.metrics.incursions, z < 10.5 ? 1 : 0) << z;
  }
}

// The vertical row, through the planner: a UAV at the margin over a building that would descend
// to a target beyond it holds the row exactly; the true altitude N(z, s_v^2) then touches the
// building's top with probability eps.
TEST(Prism3d, VerticalRowTouchRateIsEpsilon) {
  const double eps = 0.05, radius = 0.5, sigma_v = 1.5, top = 10.0, tau = 1.0;
  const double z_q = boost::math::quantile(boost::math::complement(boost::math::normal(), eps));
  const double over = top + radius + z_q * sigma_v;
  ecaso::internal::ObstacleMap map({Block(std::nullopt, top)});
  ecaso::internal::KeepOutRule rule(eps);
  rule.Reset(map);
  ecaso::StepProblem problem;
  problem.tau = tau;
  problem.three_d = true;
  problem.altitude = ecaso::AltitudeBand{0.0, 60.0};
  ecaso::PlanningUav u;
  u.position = Vec2(30, 0);
  u.target = Vec2(60, 0);
  u.v_max = 5.0;
  u.z = over;
  u.target_z = 0.5 * over;
  u.v_max_vertical = 2.0;
  u.sigma_vertical = sigma_v;
  problem.uavs = {u};
  ecaso::internal::KeepOut3Uav keep_out;
  keep_out.plane = {u.position, 1.0, radius, u.v_max};
  keep_out.z = u.z;
  keep_out.sigma_vertical = sigma_v;
  keep_out.goal = u.target;
  double vz = 0.0;
  keep_out.straight_end = u.position + ecaso::internal::GreedyVelocity3(u, tau, vz) * tau;
  keep_out.straight_end_z = u.z + vz * tau;
  ASSERT_LT(vz, 0.0);
  const ecaso::internal::VerticalLimits limits = ecaso::internal::VerticalLimitsOf(problem, 0);
  keep_out.climb_low = limits.low;
  keep_out.climb_high = limits.high;
  keep_out.band = problem.altitude;
  const ecaso::internal::KeepOutOutcome outcome = rule.Apply3(map, 0, keep_out, tau, problem);
  ASSERT_EQ(outcome.rows, 1);
  ASSERT_EQ(problem.obstacle_rows[0].normal_z, 1.0);

  ecaso::PlannerSettings settings;
  const ecaso::StepSolution solution =
      ecaso::internal::MakeQp3dPlanner(settings)->SolveGuided(problem, ecaso::internal::StepGuidance{}, ecaso::SolveBudget{5.0});
  ASSERT_EQ(solution.velocities_z.size(), 1u);
  const double z0 = u.z, z1 = u.z + solution.velocities_z[0] * tau;
  EXPECT_NEAR(z1, over, 1e-6);  // the row binds: the planner keeps the altitude it asks, no more
  // Horizontally inside the footprint over the whole step: a touch is the body's bottom at or
  // below the top at some instant, the lower end of the linear chord.
  const Vec2 end = u.position + solution.velocities[0] * tau;
  ASSERT_LT(end.x(), 40.0);
  std::mt19937_64 rng(32);
  std::normal_distribution<double> error(0.0, sigma_v);
  const int draws = 200000;
  int touches = 0;
  for (int i = 0; i < draws; ++i) {
    const double e = error(rng);
    if (std::min(z0, z1) + e - radius <= top) ++touches;
  }
  const double rate = static_cast<double>(touches) / draws;
  EXPECT_NEAR(rate, eps, 4.0 * std::sqrt(eps * (1 - eps) / draws)) << rate;
}

// PrismClearance on random chords near an L-shaped prism against dense sampling, each sample's
// horizontal signed distance from Boost.Geometry (within, distance to the ring).
TEST(Prism3d, PrismClearanceMatchesSampling) {
  namespace bg = boost::geometry;
  using Point = bg::model::d2::point_xy<double>;
  using Polygon = bg::model::polygon<Point>;
  Obstacle l;
  l.name = "l";
  l.outer = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 4), Vec2(4, 4), Vec2(4, 10), Vec2(0, 10)};
  l.lower = 5.0;
  l.upper = 15.0;
  Polygon polygon;
  bg::model::linestring<Point> boundary;  // a ring is areal to bg::distance: 0 inside
  for (const Vec2& v : l.outer) bg::append(polygon.outer(), Point(v.x(), v.y())), bg::append(boundary, Point(v.x(), v.y()));
  bg::append(polygon.outer(), Point(l.outer[0].x(), l.outer[0].y()));
  bg::append(boundary, Point(l.outer[0].x(), l.outer[0].y()));
  bg::correct(polygon);
  const ecaso::internal::ObstacleMap map({l});
  const double grow = 0.7;
  const auto sampled = [&](const Vec2& p, double z) {
    const Point q(p.x(), p.y());
    const double to_ring = bg::distance(q, boundary);
    const double h = (bg::within(q, polygon) ? -to_ring : to_ring) - grow;
    const double v = std::max(*l.lower - grow - z, z - *l.upper - grow);
    return std::max(h, v);
  };
  std::mt19937_64 rng(3201);
  std::uniform_real_distribution<double> across(-4.0, 14.0), up(0.0, 20.0), step(-3.0, 3.0);
  int contacts = 0, clear = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vec2 a(across(rng), across(rng));
    const double za = up(rng);
    const Vec2 b = a + Vec2(step(rng), step(rng));
    const double zb = za + step(rng);
    const double exact = map.PrismClearance(0, a, za, b, zb, *l.lower, *l.upper, grow);
    double least = INFINITY;
    const int samples = 4000;
    for (int i = 0; i <= samples; ++i) {
      const double t = static_cast<double>(i) / samples;
      least = std::min(least, sampled(a + t * (b - a), za + t * (zb - za)));
    }
    // The sampled least is at most a sample spacing (Lipschitz) above the true least.
    const double spacing = std::max((b - a).norm(), std::abs(zb - za)) / samples;
    EXPECT_LE(exact, least + 1e-7) << trial;
    EXPECT_GE(exact, least - spacing - 1e-7) << trial;
    if (least < -spacing) {
      ++contacts;
      EXPECT_LT(exact, 0.0) << trial;
    }
    if (least > 0.0) {
      ++clear;
      EXPECT_GT(exact, -1e-7) << trial;
    }
  }
  // Both verdicts occur among the draws.
  EXPECT_GT(contacts, 20);
  EXPECT_GT(clear, 20);
}

}  // namespace
