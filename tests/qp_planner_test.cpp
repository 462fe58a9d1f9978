// The qp method: its answers meet the exact separation at t + tau and t + tau/2 and (5), (7)
// (checked with this file's own arithmetic), re-linearisation never ends worse than the first
// convex solve, and at sigma = 1 mm, where the midpoint rows bound nothing, no pair tunnels.
#include "ecaso/mission.h"
#include "ecaso/planner.h"
#include "planners_internal.h"
#include "roundabout.h"
#include "scenario_files.h"
#include "test_files.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

namespace {

using ecaso::PlannerMethod;
using ecaso::StepProblem;
using ecaso::Vec2;

StepProblem RandomCrowd(std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coordinate(0.0, 25.0);
  StepProblem problem;
  problem.tau = 1.0;
  while (static_cast<int>(problem.uavs.size()) < count) {
    const Vec2 p(coordinate(rng), coordinate(rng));
    bool clear = true;
    for (const auto& u : problem.uavs) clear = clear && (u.position - p).norm() >= 4.0;
    if (clear) problem.uavs.push_back({p, Vec2(25.0, 25.0) - p + Vec2(coordinate(rng), 0.0) * 0.2, 5.0});
  }
  const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
  for (int a = 0; a < count; ++a)
    for (int b = a + 1; b < count; ++b) {
      const Vec2 offset = problem.uavs[a].position - problem.uavs[b].position;
      if (offset.norm() > 3.7362570177765697 + 10.0) continue;
      problem.pairs.push_back({a, b, 3.7362570177765697, 3.7362570177765697, std::sqrt(2.0),
                               ecaso::internal::RoundaboutNormal(offset, greedy[a] - greedy[b], 20.0 * M_PI / 180.0)});
    }
  return problem;
}

TEST(QpPlanner, ExactSeparationAndNoWorseThanTheFirstConvexSolve) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  int improved = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const StepProblem problem = RandomCrowd(seed, 12);
    const ecaso::StepSolution qp = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
    const ecaso::StepSolution first = ecaso::internal::MakeDecomposingPlanner(
        ecaso::internal::MakeHalfPlaneQpPlanner(settings))->Solve(problem, ecaso::SolveBudget{60.0});
    ASSERT_EQ(qp.status, ecaso::SolveStatus::kOptimal) << "seed " << seed;
    ASSERT_EQ(first.status, ecaso::SolveStatus::kOptimal) << "seed " << seed;
    for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
      const auto& u = problem.uavs[k];
      const Vec2& v = qp.velocities[k];
      EXPECT_LE(v.norm(), u.v_max + 1e-9);
      EXPECT_LE((u.position + v * problem.tau - u.target).norm(), (u.position - u.target).norm() + 1e-9);
    }
    for (const auto& pair : problem.pairs) {
      const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
      const Vec2 w = (qp.velocities[pair.a] - qp.velocities[pair.b]) * problem.tau;
      EXPECT_GE((d + w).norm(), pair.required - 1e-9);
      EXPECT_GE((d + 0.5 * w).norm(), pair.required - 1e-9);
    }
    double objective = 0.0;
    for (std::size_t k = 0; k < problem.uavs.size(); ++k)
      objective += (problem.uavs[k].position + qp.velocities[k] - problem.uavs[k].target).squaredNorm();
    EXPECT_NEAR(objective, qp.objective, 1e-9 * std::max(1.0, objective));
    EXPECT_LE(qp.objective, first.objective + 1e-9);
    improved += qp.objective < first.objective - 1e-6;
  }
  EXPECT_GE(improved, 3);  // re-linearisation does shorten the detour on most crowds
}

// Recorded: random-64 (issue 9's generator, seed 1) with every sigma = 1 mm, so R is about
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

// Least |d + s dv| over s in [0, 1], in closed form (the projection of the origin on the chord).
double LeastOverChord(const Vec2& d, const Vec2& dv) {
  const double length2 = dv.squaredNorm();
  const double s = length2 > 0.0 ? std::clamp(-d.dot(dv) / length2, 0.0, 1.0) : 0.0;
  return (d + s * dv).norm();
}

// random-256 seed 10 (issue 9): a pair that starts a step inside its required distance was let
// slide past the other UAV, meeting R only at t + tau/2 and t + tau, and its means passed
// sqrt(R^2 - (L/4)^2) = 2.78 m apart in between (0.86 m true). Head-on crossers that start
// 2.6 to 3.7 m apart, laterally offset, must instead never come closer than where they started,
// and still meet R at the end of the step. The least distance over the chord is computed here.
TEST(QpPlanner, PairStartingInsideItsCircleNeverClosesInTheStep) {
  ecaso::PlannerSettings settings;
  settings.method = PlannerMethod::kQp;
  constexpr double kRequired = 3.7362570177765697;
  int cases = 0;
  for (double gap = 2.6; gap < kRequired; gap += 0.1) {
    for (double lateral : {0.3, 1.0, 2.0}) {
      const double along = std::sqrt(gap * gap - lateral * lateral);
      StepProblem problem;
      problem.tau = 1.0;
      // a flies +y, b flies -y, b starts ahead of a by `along` and beside it by `lateral`.
      problem.uavs.push_back({Vec2(0.0, 0.0), Vec2(0.0, 60.0), 5.0});
      problem.uavs.push_back({Vec2(lateral, along), Vec2(lateral, -60.0), 5.0});
      const Vec2 offset = problem.uavs[0].position - problem.uavs[1].position;
      const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
      problem.pairs.push_back({0, 1, kRequired, kRequired, std::sqrt(2.0),
                               ecaso::internal::RoundaboutNormal(offset, greedy[0] - greedy[1], 20.0 * M_PI / 180.0)});
      const ecaso::StepSolution solution = ecaso::MakeStepPlanner(settings)->Solve(problem, ecaso::SolveBudget{60.0});
      ASSERT_EQ(solution.status, ecaso::SolveStatus::kOptimal) << "gap " << gap << " lateral " << lateral;
      const Vec2 dv = (solution.velocities[0] - solution.velocities[1]) * problem.tau;
      EXPECT_GE(LeastOverChord(offset, dv), offset.norm() * (1.0 - 1e-9)) << "gap " << gap << " lateral " << lateral;
      EXPECT_GE((offset + dv).norm(), kRequired * (1.0 - 1e-9)) << "gap " << gap << " lateral " << lateral;
      ++cases;
    }
  }
  EXPECT_EQ(cases, 36);
}

}  // namespace
