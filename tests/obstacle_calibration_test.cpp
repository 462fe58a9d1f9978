// The keep-out rows hold the chance constraint of docs/method.md, "Obstacles": over a whole step,
// the probability that the true body touches an obstacle grown by its buffer is at most
// obstacle_epsilon. Each case lets the rows admit the velocity that grazes the obstacle closest,
// then counts by Monte Carlo how often the true step (the estimate's plus the error) touches it,
// with the test's own geometry: point-in-polygon by crossings and segment distances.
#include "airspace/obstacle_map.h"
#include "controller/keep_out_rule.h"
#include "ecaso/kalman.h"
#include "ecaso/planner.h"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ecaso::internal {
namespace {

constexpr double kEpsilon = 0.05;  // large enough for a tight Monte Carlo estimate
constexpr int kSamples = 100000;
constexpr double kTau = 1.0;
constexpr double kRadius = 0.5;
constexpr double kVMax = 4.0;

double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = ab.squaredNorm() > 0.0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool SegmentsCross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

bool InsideRing(const Ring& ring, const Vec2& p) {
  bool inside = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

// Least distance from the segment [a, b] to the obstacle's region: 0 when it enters it.
double Clearance(const Obstacle& o, const Vec2& a, const Vec2& b) {
  if (o.shape == ObstacleShape::kCircle) return std::max(0.0, SegmentDistance(o.center, a, b) - o.radius);
  if (InsideRing(o.outer, a) || InsideRing(o.outer, b)) return 0.0;
  double least = INFINITY;
  for (std::size_t i = 0; i < o.outer.size(); ++i) {
    const Vec2& c = o.outer[i];
    const Vec2& d = o.outer[(i + 1) % o.outer.size()];
    if (SegmentsCross(a, b, c, d)) return 0.0;
    least = std::min({least, SegmentDistance(c, a, b), SegmentDistance(d, a, b), SegmentDistance(a, c, d),
                      SegmentDistance(b, c, d)});
  }
  return least;
}

struct Case {
  Obstacle obstacle;
  Vec2 position;   // the estimate
  double sigma;    // the plan's sigma
  Eigen::Matrix2d error_covariance;  // of the true error the world draws
};

// Among the velocities the rows admit, the one whose planned step comes closest to the obstacle:
// per direction (a tenth of a degree apart) the fastest the rows admit, since the rows are
// linear. Then the touch rate of the true step by Monte Carlo.
struct Outcome {
  double rate = 0.0;
  double admitted_clearance = 0.0;
  int rows = 0;
};

Outcome Fly(const Case& c, std::uint64_t seed) {
  const ObstacleMap map({c.obstacle});
  KeepOutRule rule(kEpsilon);
  rule.Reset(map);
  StepProblem problem;
  problem.tau = kTau;
  problem.uavs.push_back({c.position, c.position, kVMax});
  const KeepOutOutcome rows = rule.Apply(map, 0, {c.position, c.sigma, kRadius, kVMax}, kTau, false, problem);
  EXPECT_FALSE(rows.escaping);
  Outcome out;
  out.rows = rows.rows;
  for (const ObstacleRow& row : problem.obstacle_rows) EXPECT_GE(row.normal.dot(c.position), row.offset);
  Vec2 worst = Vec2::Zero();
  double least = INFINITY;
  for (int k = 0; k < 3600; ++k) {
    const Vec2 u(std::cos(k * M_PI / 1800.0), std::sin(k * M_PI / 1800.0));
    double speed = kVMax;
    for (const ObstacleRow& row : problem.obstacle_rows)
      if (row.normal.dot(u) < 0.0) speed = std::min(speed, (row.normal.dot(c.position) - row.offset) / (-row.normal.dot(u) * kTau));
    const Vec2 v = speed * u;
    const double clearance = Clearance(c.obstacle, c.position, c.position + v * kTau);
    if (clearance < least) least = clearance, worst = v;
  }
  out.admitted_clearance = least;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix2d root = c.error_covariance.llt().matrixL();
  int touches = 0;
  for (int i = 0; i < kSamples; ++i) {
    const Vec2 e = root * Vec2(normal(rng), normal(rng));
    const Vec2 a = c.position + e;
    if (Clearance(c.obstacle, a, a + worst * kTau) < kRadius + c.obstacle.buffer) ++touches;
  }
  out.rate = static_cast<double>(touches) / kSamples;
  return out;
}

// Four standard deviations of a binomial rate at eps.
double Slack() { return 4.0 * std::sqrt(kEpsilon * (1.0 - kEpsilon) / kSamples); }

Obstacle Square(double buffer) {
  Obstacle o;
  o.name = "block";
  o.outer = {{0, 0}, {40, 0}, {40, 40}, {0, 40}};
  o.buffer = buffer;
  return o;
}

Eigen::Matrix2d Isotropic(double sigma) { return sigma * sigma * Eigen::Matrix2d::Identity(); }

// A settled filter's sigma: its predicted variance after ten fixes, and its posterior to draw from.
struct FilterSigma {
  double plan;
  Eigen::Matrix2d posterior;
};
FilterSigma SettledFilter(double gps_sigma) {
  KalmanFilter filter(kTau, gps_sigma, 0.0);
  filter.Initialize(Vec2::Zero());
  for (int i = 0; i < 10; ++i) {
    filter.Predict(Vec2::Zero());
    filter.Update(Vec2::Zero());
  }
  return {std::sqrt(filter.PredictedPositionVariance()), filter.covariance().topLeftCorner<2, 2>()};
}

TEST(ObstacleCalibration, AnEdgeGrazedAlongItsLengthIsTouchedAtEpsilon) {
  // Below the middle of the bottom edge, moving along it: the half-plane is the edge's own line,
  // so the bound is nearly exact.
  const double sigma = 1.0;
  const Outcome out = Fly({Square(1.0), Vec2(16.0, -6.0), sigma, Isotropic(sigma)}, 1);
  EXPECT_EQ(out.rows, 1);
  EXPECT_LE(out.rate, kEpsilon + Slack());
  EXPECT_GE(out.rate, kEpsilon - Slack());
}

TEST(ObstacleCalibration, ACornerGrazedDiagonallyIsTouchedAtMostEpsilon) {
  const double sigma = 1.0;
  const Outcome out = Fly({Square(0.0), Vec2(-3.5, -3.5), sigma, Isotropic(sigma)}, 2);
  EXPECT_EQ(out.rows, 1);
  EXPECT_LE(out.rate, kEpsilon + Slack());
  EXPECT_GT(out.rate, 0.2 * kEpsilon);  // not so far inside as to say nothing
}

TEST(ObstacleCalibration, ACircleGrazedAlongItsTangentIsTouchedAtMostEpsilon) {
  Obstacle mast;
  mast.name = "mast";
  mast.shape = ObstacleShape::kCircle;
  mast.center = Vec2(0.0, 20.0);
  mast.radius = 15.0;
  mast.buffer = 0.5;
  const double sigma = 0.8;
  const Outcome out = Fly({mast, Vec2(-2.0, 1.0), sigma, Isotropic(sigma)}, 3);
  EXPECT_EQ(out.rows, 1);
  EXPECT_LE(out.rate, kEpsilon + Slack());
  EXPECT_GT(out.rate, 0.5 * kEpsilon);
}

TEST(ObstacleCalibration, TheInnerCornerOfAnLShapeSplitsEpsilonOverItsRows) {
  // An L: the UAV in its notch is near two edges that are not one convex piece.
  Obstacle l;
  l.name = "L";
  l.outer = {{0, 0}, {30, 0}, {30, 10}, {10, 10}, {10, 30}, {0, 30}};
  const double sigma = 0.7;
  const Outcome out = Fly({l, Vec2(14.0, 14.0), sigma, Isotropic(sigma)}, 4);
  EXPECT_GE(out.rows, 2);
  EXPECT_LE(out.rate, kEpsilon + Slack());
}

TEST(ObstacleCalibration, UnderFilterUncertaintyAnEdgeIsTouchedAtMostEpsilon) {
  const FilterSigma filter = SettledFilter(2.0);
  const Outcome out = Fly({Square(1.0), Vec2(16.0, -3.0), filter.plan, filter.posterior}, 5);
  EXPECT_EQ(out.rows, 1);
  EXPECT_LE(out.rate, kEpsilon + Slack());
  EXPECT_GT(out.rate, 0.3 * kEpsilon);
}

TEST(ObstacleCalibration, UnderFilterUncertaintyACornerIsTouchedAtMostEpsilon) {
  const FilterSigma filter = SettledFilter(2.0);
  const Outcome out = Fly({Square(0.0), Vec2(-1.5, -1.5), filter.plan, filter.posterior}, 6);
  EXPECT_LE(out.rate, kEpsilon + Slack());
}

TEST(ObstacleCalibration, NoStepTheRowsAdmitTunnelsThroughAThinWall) {
  // A wall 0.2 m thick, far thinner than a step of 4 m: every admitted step's segment, not only
  // its end, stays clear of it.
  Obstacle wall;
  wall.name = "wall";
  wall.outer = {{0, 0}, {0.2, 0}, {0.2, 40}, {0, 40}};
  const double sigma = 0.3;
  const Outcome out = Fly({wall, Vec2(-3.0, 20.0), sigma, Isotropic(sigma)}, 7);
  EXPECT_GE(out.admitted_clearance, kRadius);
  EXPECT_LE(out.rate, kEpsilon + Slack());
}

}  // namespace
}  // namespace ecaso::internal
