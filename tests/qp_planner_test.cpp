// The qp method: its answers keep the exact separation over the whole step (and its look-ahead)
// and meet (5), (7), checked with this file's own arithmetic; on two-UAV encounters they are
// within 2 % of the brute-force global optimum; at sigma = 1 mm no pair tunnels.
#include "step/closest_approach.h"
#include "ecaso/controller.h"
#include "ecaso/mission.h"
#include "ecaso/planner.h"
#include "step/planners_internal.h"
#include "controller/roundabout.h"
#include "scenario_files.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace {

using ecaso::PlannerMethod;
using ecaso::StepProblem;
using ecaso::Vec2;
using ecaso::internal::StepGuidance;

// Every pair within R + `reach` m is a candidate, with lambda at sigma 1 m (R = 3.736 m) and the
// roundabout-turned normal the controller would give it.
void AddCandidatePairs(StepProblem& problem, double reach) {
  const int count = static_cast<int>(problem.uavs.size());
  const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
  for (int a = 0; a < count; ++a)
    for (int b = a + 1; b < count; ++b) {
      const Vec2 offset = problem.uavs[a].position - problem.uavs[b].position;
      if (offset.norm() > 3.7362570177765697 + reach) continue;
      problem.pairs.push_back({a, b, 3.7362570177765697, 3.7362570177765697, std::sqrt(2.0),
                               ecaso::internal::RoundaboutNormal(offset, greedy[a] - greedy[b], 20.0 * M_PI / 180.0)});
    }
}

// count UAVs at least 4 m apart in a square of side `side` (m), each bound for near the far
// corner; every pair within R + 10 m is a candidate.
StepProblem RandomCrowd(std::uint64_t seed, int count, double side = 25.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coordinate(0.0, side);
  StepProblem problem;
  problem.tau = 1.0;
  while (static_cast<int>(problem.uavs.size()) < count) {
    const Vec2 p(coordinate(rng), coordinate(rng));
    bool clear = true;
    for (const auto& u : problem.uavs) clear = clear && (u.position - p).norm() >= 4.0;
    if (clear) problem.uavs.push_back({p, Vec2(side, side) - p + Vec2(coordinate(rng), 0.0) * 0.2, 5.0});
  }
  AddCandidatePairs(problem, 10.0);
  return problem;
}

// count UAVs on a ring spaced `spacing` m apart (jittered by up to 0.1 m), each bound for its
// antipode: every neighbour pair closes, so the binding pairs join the whole ring into one
// component (qp re-solves such components from their last active rows, SolveLargeOrDense).
StepProblem ConvergingRing(std::uint64_t seed, int count, double spacing) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  const double radius = count * spacing / (2.0 * M_PI);
  StepProblem problem;
  problem.tau = 1.0;
  for (int k = 0; k < count; ++k) {
    const double angle = 2.0 * M_PI * k / count;
    const Vec2 p = radius * Vec2(std::cos(angle), std::sin(angle)) + Vec2(jitter(rng), jitter(rng));
    problem.uavs.push_back({p, -p, 5.0});
  }
  AddCandidatePairs(problem, 30.0);
  return problem;
}

// Least |d + s dv| over s in [0, 1]: the world's closest approach over one step (its closed form
// is checked against brute force in mission_test).
double LeastOverChord(const Vec2& d, const Vec2& dv) {
  return ecaso::internal::ClosestApproachOverStep(d, dv, Vec2::Zero(), Vec2::Zero(), 1.0).distance;
}

// qp's objective, from this file's own arithmetic: the least change from each UAV's straight-line
// velocity (towards the target at v_max, never overshooting).
Vec2 StraightLine(const ecaso::PlanningUav& u, double tau) {
  const Vec2 to_target = u.target - u.position;
  const double distance = to_target.norm();
  if (distance == 0.0) return Vec2::Zero();
  return to_target / distance * std::min(u.v_max, distance / tau);
}

// With UavGuidance::along_track_weight w: 1/2 (w (change . e)^2 + (change . e_perp)^2), e the
// straight line's direction.
double VelocityChange(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities) {
  double sum = 0.0;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const Vec2 straight = StraightLine(problem.uavs[k], problem.tau);
    const Vec2 change = velocities[k] - straight;
    const double along = straight.norm() > 0.0 ? change.dot(straight.normalized()) : 0.0;
    sum += 0.5 * (change.squaredNorm() + (guidance.Uav(k).along_track_weight - 1.0) * along * along);
  }
  return sum;
}

// The answer's limits and whole-step separation, by this file's own arithmetic.
void ExpectSafeAnswer(const StepProblem& problem, const ecaso::PlannerSettings& settings, std::uint64_t seed) {
  const ecaso::StepSolution qp = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
  ASSERT_EQ(qp.status, ecaso::SolveStatus::kOptimal) << "seed " << seed;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const auto& u = problem.uavs[k];
    const Vec2& v = qp.velocities[k];
    EXPECT_LE(v.norm(), u.v_max + 1e-9);
    EXPECT_LE((u.position + v * problem.tau - u.target).norm(), (u.position - u.target).norm() + 1e-9);
  }
  // Every pair starts >= 4 m apart, outside R: its means keep R at every instant of the step,
  // and, with the default look-ahead of 3 s, over the 3 s ahead too.
  for (const auto& pair : problem.pairs) {
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    const Vec2 w = (qp.velocities[pair.a] - qp.velocities[pair.b]) * problem.tau;
    EXPECT_GE(LeastOverChord(d, w), pair.required - 1e-9) << "seed " << seed;
    const double ahead = std::clamp(std::min((problem.uavs[pair.a].target - problem.uavs[pair.a].position).norm(),
                                             (problem.uavs[pair.b].target - problem.uavs[pair.b].position).norm()) /
                                        5.0,
                                    1.0, settings.look_ahead);
    EXPECT_GE(LeastOverChord(d, w * ahead), pair.required - 1e-9) << "seed " << seed;
  }
  double objective = 0.0;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k)
    objective += (problem.uavs[k].position + qp.velocities[k] - problem.uavs[k].target).squaredNorm();
  EXPECT_NEAR(objective, qp.objective, 1e-9 * std::max(1.0, objective));
}

TEST(QpPlanner, WholeStepSeparationAndMotionLimitsOnRandomCrowds) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) ExpectSafeAnswer(RandomCrowd(seed, 12), settings, seed);
}

// Rings of 96 UAVs converging on their centre: components of the whole ring (192 columns), which
// qp re-solves from the rows last active by the sparse working-set method.
TEST(QpPlanner, WholeStepSeparationAndMotionLimitsOnAConvergingRing) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const StepProblem ring = ConvergingRing(seed, 96, 4.2);
    ExpectSafeAnswer(ring, settings, seed);
    EXPECT_EQ(ecaso::MakeStepPlanner(settings)->Solve(ring, ecaso::SolveBudget{60.0}).largest_cluster, 96);
  }
}

// Crowds of 150 UAVs that all head the same way: one candidate cluster of hundreds of pairs,
// solved over several constraint-generation rounds and re-linearisations, in which the planner
// re-checks only the pairs of UAVs whose velocity a round changed. A pair that it failed to
// re-check would be left violated, and its chord could pass inside R.
TEST(QpPlanner, WholeStepSeparationAndMotionLimitsOnLargeCrowds) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) ExpectSafeAnswer(RandomCrowd(seed, 150, 65.0), settings, seed);
}

// The global optimum of one encounter, by brute force: min VelocityChange subject to (5), (7)
// and the least distance over the whole step's chord >= R (not convex: either side of the other
// UAV). A grid over both velocities, then a seeded random search, shrinking, from its best points.
double BruteForceEncounter(const StepProblem& problem, const StepGuidance& guidance) {
  const auto& a = problem.uavs[0];
  const auto& b = problem.uavs[1];
  const Vec2 d = a.position - b.position;
  const double required = problem.pairs[0].required;
  auto feasible = [&](const Vec2& va, const Vec2& vb) {
    for (const auto& [u, v] : {std::pair{a, va}, std::pair{b, vb}}) {
      if (v.norm() > u.v_max) return false;
      if ((u.position + v * problem.tau - u.target).norm() > (u.position - u.target).norm()) return false;
    }
    return LeastOverChord(d, (va - vb) * problem.tau) >= required;
  };
  auto cost = [&](const Vec2& va, const Vec2& vb) { return VelocityChange(problem, guidance, {va, vb}); };
  struct Point {
    Vec2 va, vb;
    double cost;
  };
  std::vector<Point> best;
  const int n = 24;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k)
        for (int l = 0; l <= n; ++l) {
          const Vec2 va(-5.0 + 10.0 * i / n, -5.0 + 10.0 * j / n), vb(-5.0 + 10.0 * k / n, -5.0 + 10.0 * l / n);
          if (feasible(va, vb)) best.push_back({va, vb, cost(va, vb)});
        }
  std::sort(best.begin(), best.end(), [](const Point& x, const Point& y) { return x.cost < y.cost; });
  best.resize(std::min<std::size_t>(best.size(), 40));
  double answer = best.empty() ? 1e300 : best.front().cost;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gaussian;
  for (Point p : best) {
    for (double step = 0.3; step > 1e-7; step *= 0.7) {
      for (int tries = 0; tries < 400; ++tries) {
        Point q = p;
        q.va += step * Vec2(gaussian(rng), gaussian(rng));
        q.vb += step * Vec2(gaussian(rng), gaussian(rng));
        if (!feasible(q.va, q.vb)) continue;
        q.cost = cost(q.va, q.vb);
        if (q.cost < p.cost) p = q;
      }
    }
    answer = std::min(answer, p.cost);
  }
  return answer;
}

// Encounters (head-on, crossing, overtaking) with look_ahead = tau, so qp's program is the
// step's own: its answer must be feasible for the exact whole-step condition, and within 2 % of
// the brute-force global optimum (the polygons and one half-plane per pair cost a little).
class EncountersNearTheBruteForceOptimum : public ::testing::TestWithParam<double> {};

// The parameter is UAV 0's along-track weight: 1 is qp's plain least velocity change; 9 is what
// the controller gives a UAV on the critical path, so that slowing costs it 9 times as much as
// turning. The brute force minimises the same weighted objective with its own arithmetic.
TEST_P(EncountersNearTheBruteForceOptimum, WithinTwoPercent) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  settings.look_ahead = 0.0;
  constexpr double kRequired = 3.7362570177765697;
  struct Encounter {
    Vec2 pa, ta, pb, tb;
  };
  const std::vector<Encounter> encounters = {
      {{0, 0}, {0, 60}, {0.5, 9}, {0.5, -50}},     // head-on, slightly offset
      {{0, 0}, {0, 60}, {-6, 6}, {50, 6}},         // crossing at right angles
      {{0, 0}, {40, 30}, {7, -2}, {-30, 35}},      // crossing at an angle
      {{0, 0}, {0, 60}, {1.0, 4.5}, {1.0, 8.0}},   // catching up with a slow one near its target
  };
  for (std::size_t e = 0; e < encounters.size(); ++e) {
    StepProblem problem;
    problem.tau = 1.0;
    problem.uavs.push_back({encounters[e].pa, encounters[e].ta, 5.0});
    problem.uavs.push_back({encounters[e].pb, encounters[e].tb, 5.0});
    StepGuidance guidance;
    guidance.Reset(problem.uavs.size());
    guidance.uavs[0].along_track_weight = GetParam();
    const Vec2 offset = problem.uavs[0].position - problem.uavs[1].position;
    const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
    problem.pairs.push_back({0, 1, kRequired, kRequired, std::sqrt(2.0),
                             ecaso::internal::RoundaboutNormal(offset, greedy[0] - greedy[1], 20.0 * M_PI / 180.0)});
    const ecaso::StepSolution qp =
        ecaso::internal::MakeGuidedStepPlanner(settings)->SolveGuided(problem, guidance, ecaso::SolveBudget{60.0});
    ASSERT_EQ(qp.status, ecaso::SolveStatus::kOptimal) << "encounter " << e;
    const Vec2 dv = (qp.velocities[0] - qp.velocities[1]) * problem.tau;
    EXPECT_GE(LeastOverChord(offset, dv), kRequired - 1e-9) << "encounter " << e;
    const double brute = BruteForceEncounter(problem, guidance);
    const double ours = VelocityChange(problem, guidance, qp.velocities);
    // qp's feasible set lies inside the exact one; the search converges to about 1e-4.
    EXPECT_GE(ours, brute * (1.0 - 1e-4) - 1e-6) << "encounter " << e;
    EXPECT_LE(ours, brute * 1.02 + 1e-6) << "encounter " << e << ": brute force " << brute;
  }
}

INSTANTIATE_TEST_SUITE_P(AlongTrackWeights, EncountersNearTheBruteForceOptimum, ::testing::Values(1.0, 9.0));

// Recorded: random-64 (the generator's, seed 1) with every sigma = 1 mm, so R is about
// D_th = 1 m against a closing distance of 10 m a step. With end and midpoint rows only, qp had 35
// collisions here; with the chord kept in one half-plane, none.
TEST(QpPlanner, NoTunnellingAtMillimetreSigma) {
  const ecaso::Scenario scenario = ecaso::test::ScenarioFromFile(ecaso::test::SourcePath("tests/data/random-64-sigma-1mm.json"));
  ASSERT_FALSE(scenario.uavs.empty());
  const ecaso::MissionResult result = ecaso::RunMission(scenario);
  EXPECT_EQ(result.status, ecaso::MissionStatus::kCompleted);
  EXPECT_EQ(result.metrics.collisions, 0);
  EXPECT_GT(result.metrics.min_clearance, 0.0);
}

constexpr double kInsideRequired = 3.7362570177765697;

// Head-on crossers that start 2.6 to 3.7 m apart, inside kInsideRequired, laterally offset: a
// flies +y, b flies -y, b starts ahead of a by `along` and beside it by `lateral`.
template <class Visit>
int ForEachInsideEncounter(Visit visit) {
  int cases = 0;
  for (double gap = 2.6; gap < kInsideRequired; gap += 0.1) {
    for (double lateral : {0.3, 1.0, 2.0}) {
      const double along = std::sqrt(gap * gap - lateral * lateral);
      StepProblem problem;
      problem.tau = 1.0;
      problem.uavs.push_back({Vec2(0.0, 0.0), Vec2(0.0, 60.0), 5.0});
      problem.uavs.push_back({Vec2(lateral, along), Vec2(lateral, -60.0), 5.0});
      const Vec2 offset = problem.uavs[0].position - problem.uavs[1].position;
      const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
      problem.pairs.push_back({0, 1, kInsideRequired, kInsideRequired, std::sqrt(2.0),
                               ecaso::internal::RoundaboutNormal(offset, greedy[0] - greedy[1], 20.0 * M_PI / 180.0)});
      visit(problem, offset, "gap " + std::to_string(gap) + " lateral " + std::to_string(lateral));
      ++cases;
    }
  }
  return cases;
}

// random-256 seed 10: a pair that starts a step inside its required distance was let
// slide past the other UAV, meeting R only at t + tau/2 and t + tau, and its means passed
// sqrt(R^2 - (L/4)^2) = 2.78 m apart in between (0.86 m true). Such pairs must instead never
// come closer than where they started, and still meet R at the end of the step. The least
// distance over the chord is computed here.
TEST(QpPlanner, PairStartingInsideItsCircleNeverClosesInTheStep) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  const int cases = ForEachInsideEncounter([&](const StepProblem& problem, const Vec2& offset, const std::string& label) {
    const ecaso::StepSolution solution = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
    ASSERT_EQ(solution.status, ecaso::SolveStatus::kOptimal) << label;
    const Vec2 dv = (solution.velocities[0] - solution.velocities[1]) * problem.tau;
    EXPECT_GE(LeastOverChord(offset, dv), offset.norm() * (1.0 - 1e-9)) << label;
    EXPECT_GE((offset + dv).norm(), kInsideRequired * (1.0 - 1e-9)) << label;
  });
  EXPECT_EQ(cases, 36);
}

// The same encounters without the no-closing rows (planner.rules.no_closing_rows: false): the
// end and midpoint rows alone let some of these pairs come closer within the step than they
// started, which the rows forbid (closed form over the chord).
TEST(QpPlanner, WithoutTheNoClosingRowsSomeInsidePairsClose) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  settings.rules.no_closing_rows = false;
  int closing = 0;
  ForEachInsideEncounter([&](const StepProblem& problem, const Vec2& offset, const std::string&) {
    const ecaso::StepSolution solution = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
    const Vec2 dv = (solution.velocities[0] - solution.velocities[1]) * problem.tau;
    closing += LeastOverChord(offset, dv) < offset.norm() * (1.0 - 1e-6);
  });
  EXPECT_GT(closing, 0);
}

// random-512 seed 8287663969196408 at eps 1e-5 under `filter`, step 72: B hovers 0.37 m short of
// its pad, which lies on A's straight line, and new fixes put A 2 cm inside the pair's circle
// (R = 1.7943 m). Getting out to R would take A away from its target or B away from its pad,
// which Eq. 5 forbids both, so the rows that also forbid closing had no answer. The retry without
// them let A slide past B (0.71 m true). A step whose inside pairs cannot get out must still keep
// them from closing: the means never come closer than where they started (closed form over the
// chord), whatever the status.
TEST(QpPlanner, APairThatCannotGetOutOfItsCircleStillNeverCloses) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  settings.look_ahead = 3.0;
  constexpr double kRequired = 1.7942576603075810;
  StepProblem problem;
  problem.tau = 1.0;
  problem.uavs.push_back({Vec2(207.5865, 43.4921), Vec2(196.4439, 11.2084), 5.0});  // A, passing
  problem.uavs.push_back({Vec2(207.0176, 41.8117), Vec2(207.1243, 42.1657), 5.0});  // B, at its pad
  const Vec2 offset = problem.uavs[0].position - problem.uavs[1].position;
  ASSERT_LT(offset.norm(), kRequired - 0.015);
  const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
  problem.pairs.push_back({0, 1, kRequired, kRequired, 0.1655,
                           ecaso::internal::RoundaboutNormal(offset, greedy[0] - greedy[1], 20.0 * M_PI / 180.0)});
  const ecaso::StepSolution solution = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
  const Vec2 dv = (solution.velocities[0] - solution.velocities[1]) * problem.tau;
  EXPECT_GE(LeastOverChord(offset, dv), offset.norm() * (1.0 - 1e-9)) << ecaso::AsString(solution.status);
  // Neither the rows that get the pair out nor the retry without the no-closing rows can answer
  // (the first has no feasible point, the second closes the pair): the fourth stage does.
  EXPECT_EQ(solution.detail.stage, "inside pairs held");
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_LE(ecaso::internal::UavMotionViolation(problem, ecaso::internal::kNoGuidance, k, solution.velocities[k]), 1e-9);
}

// The wedge behind the jams of random-512 seed 5 and random-1000 seed 3: C must pass between A
// and B, which hover on their pads; C is exactly R from each, on the side away from its target.
// Every velocity of C that keeps both chords clear points away from its target (the pair cone
// spans 54 to 126 degrees, C's target lies at -46), and Eq. 5 allows only those within 90
// degrees of it, so hover is C's only admissible velocity. The stall rule lifts Eq. 5 and turns
// C's goal 75 degrees, right first: here that side is closed too (the goal, at -121 degrees, is
// more than 90 from both edges of the cone), and the left turn (29 degrees) must let C slide out,
// with both chords still clear, in closed form.
TEST(QpPlanner, TheStallRuleOpensAWedge) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  constexpr double kRequired = 3.7362570177765697;
  const Vec2 a_at(3.58, 4.37), b_at(9.66, 4.33);
  const Vec2 half = (b_at - a_at) / 2.0;
  const Vec2 up = Vec2(-half.y(), half.x()).normalized();
  const Vec2 c_at = a_at + half + up * std::sqrt(std::pow(kRequired + 1e-7, 2) - half.squaredNorm());
  StepProblem problem;
  problem.tau = 1.0;
  problem.uavs.push_back({c_at, c_at + Vec2(60.2, -63.3), 5.0});  // C
  problem.uavs.push_back({a_at, a_at, 5.0});                       // A, on its pad
  problem.uavs.push_back({b_at, b_at, 5.0});                       // B, on its pad
  const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
  for (int b = 1; b < 3; ++b) {
    const Vec2 offset = problem.uavs[0].position - problem.uavs[b].position;
    problem.pairs.push_back({0, b, kRequired, kRequired, std::sqrt(2.0),
                             ecaso::internal::RoundaboutNormal(offset, greedy[0] - greedy[b], 20.0 * M_PI / 180.0)});
  }
  const ecaso::StepSolution jammed = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
  EXPECT_LT(jammed.velocities[0].norm(), 1e-6) << "hover must be C's only answer without the rule";

  StepGuidance stalled;
  stalled.Reset(problem.uavs.size());
  stalled.uavs[0].may_retreat = true;
  stalled.uavs[0].turn = -75.0 * M_PI / 180.0;
  const ecaso::StepSolution right =
      ecaso::internal::MakeGuidedStepPlanner(settings)->SolveGuided(problem, stalled, ecaso::SolveBudget{60.0});
  EXPECT_LT(right.velocities[0].norm(), 1e-6) << "the right side must be closed here";
  stalled.uavs[0].turn = 75.0 * M_PI / 180.0;
  const ecaso::StepSolution solution =
      ecaso::internal::MakeGuidedStepPlanner(settings)->SolveGuided(problem, stalled, ecaso::SolveBudget{60.0});
  ASSERT_EQ(solution.status, ecaso::SolveStatus::kOptimal);
  EXPECT_GT(solution.velocities[0].norm(), 1.0);
  EXPECT_LE(solution.velocities[0].norm(), 5.0 * (1.0 + 1e-9));
  for (const auto& pair : problem.pairs) {
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    const Vec2 dv = (solution.velocities[pair.a] - solution.velocities[pair.b]) * problem.tau;
    EXPECT_GE(LeastOverChord(d, dv), kRequired - 1e-6) << pair.a << "-" << pair.b;
  }
}

}  // namespace

namespace ecaso {
namespace {

// Slack fallback size guard: 100 UAVs on a 1 cm ring, each pair asked for 3 m, cannot part in
// one step, so the half-plane QP (miqp's warm start) falls back to its slack problem: 4,950 pairs
// in one component, whose dense factors would be two 5,150 x 5,150 matrices (424 MB). The step
// hovers instead, every velocity exactly zero, and the process does not grow by that much.
TEST(QpPlanner, ASlackProblemTooLargeForTheDenseMethodHovers) {
  StepProblem problem;
  const int count = 100;
  for (int k = 0; k < count; ++k) {
    const double a = 2.0 * M_PI * k / count;
    PlanningUav uav;
    uav.position = Vec2(0.01 * std::cos(a), 0.01 * std::sin(a));
    uav.target = Vec2(-100.0 * std::cos(a), -100.0 * std::sin(a));
    uav.v_max = 5.0;
    problem.uavs.push_back(uav);
  }
  for (int a = 0; a < count; ++a)
    for (int b = a + 1; b < count; ++b) {
      PairConstraint pair;
      pair.a = a;
      pair.b = b;
      pair.required = pair.lambda = 3.0;
      pair.sigma = 0.5;
      pair.normal = (problem.uavs[a].position - problem.uavs[b].position).normalized();
      problem.pairs.push_back(pair);
    }
  PlannerSettings settings;
  settings.method = PlannerMethod::kMiqp;
  const std::unique_ptr<StepPlanner> planner = internal::MakeHalfPlaneQpPlanner(settings);
  rusage before{};
  ::getrusage(RUSAGE_SELF, &before);
  const StepSolution solution = planner->Solve(problem, SolveBudget{20.0});
  rusage after{};
  ::getrusage(RUSAGE_SELF, &after);
  ASSERT_EQ(solution.velocities.size(), problem.uavs.size());
  for (const Vec2& v : solution.velocities) EXPECT_EQ(v, Vec2::Zero());
  EXPECT_EQ(solution.status, SolveStatus::kFallback);
  EXPECT_NE(solution.detail.message.find("too-large"), std::string::npos) << solution.detail.message;
  EXPECT_EQ(solution.detail.stage, "hover");
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 200L * 1024) << "KiB of peak growth";
}

}  // namespace
}  // namespace ecaso
