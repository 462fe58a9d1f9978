// The per-cluster decomposition of a step: the clusters match a breadth-first search of the
// pair graph, the cluster-by-cluster answer equals the joint solve's on seeded problems with
// several clusters, it does not depend on the order of the clusters, and one tiny budget bounds
// the whole Solve.
#include "ecaso/planner.h"
#include "step/planners_internal.h"
#include "controller/roundabout.h"
#include "step/step_decomposition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <random>

namespace {

using ecaso::PlannerMethod;
using ecaso::PlannerSettings;
using ecaso::SolveBudget;
using ecaso::SolveStatus;
using ecaso::StepProblem;
using ecaso::StepSolution;
using ecaso::Vec2;
using ecaso::internal::StepGuidance;

constexpr double kRequired = 3.7362570177765697;  // lambda at eps 0.01, s = sqrt(2) m, D_th 1 m

// `clusters` groups of 2..5 UAVs, each group packed around its own centre 200 m from the next
// and heading through it, so each group conflicts inside and never with another. UAVs of a group
// are listed together; `order` says in which order the groups are listed.
StepProblem SeveralClusters(std::uint64_t seed, int clusters, const std::vector<int>& order) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> size(2, 5);
  std::vector<std::vector<ecaso::PlanningUav>> groups(clusters);
  for (int c = 0; c < clusters; ++c) {
    const Vec2 centre(200.0 * c, 0.0);
    const int count = size(rng);
    for (int k = 0; k < count; ++k) {
      const double angle = 2.0 * M_PI * k / count + 0.3 * unit(rng);
      const Vec2 offset = (4.5 + unit(rng)) * Vec2(std::cos(angle), std::sin(angle));
      groups[c].push_back({centre + offset, centre - 12.0 * offset, 5.0});
    }
  }
  StepProblem problem;
  problem.tau = 1.0;
  for (int c : order)
    for (const auto& uav : groups[c]) problem.uavs.push_back(uav);
  const std::vector<Vec2> greedy = ecaso::internal::GreedyVelocities(problem);
  for (int a = 0; a < static_cast<int>(problem.uavs.size()); ++a)
    for (int b = a + 1; b < static_cast<int>(problem.uavs.size()); ++b) {
      const Vec2 offset = problem.uavs[a].position - problem.uavs[b].position;
      if (offset.norm() > kRequired + 10.0) continue;
      problem.pairs.push_back({a, b, kRequired, kRequired, std::sqrt(2.0),
                               ecaso::internal::RoundaboutNormal(offset, greedy[a] - greedy[b], 20.0 * M_PI / 180.0)});
    }
  return problem;
}

std::vector<int> Identity(int n) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  return order;
}

// Components by breadth-first search, independently of the union-find under test.
int CountComponentsByBfs(const StepProblem& problem, int& isolated) {
  const int n = static_cast<int>(problem.uavs.size());
  std::vector<std::vector<int>> adjacent(n);
  for (const auto& pair : problem.pairs) {
    adjacent[pair.a].push_back(pair.b);
    adjacent[pair.b].push_back(pair.a);
  }
  std::vector<bool> seen(n, false);
  int components = 0;
  isolated = 0;
  for (int k = 0; k < n; ++k) {
    if (seen[k]) continue;
    if (adjacent[k].empty()) {
      ++isolated;
      continue;
    }
    ++components;
    std::queue<int> queue;
    queue.push(k);
    seen[k] = true;
    while (!queue.empty()) {
      const int u = queue.front();
      queue.pop();
      for (int v : adjacent[u])
        if (!seen[v]) seen[v] = true, queue.push(v);
    }
  }
  return components;
}

TEST(StepDecomposition, ClustersMatchABreadthFirstSearch) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    StepProblem problem = SeveralClusters(seed, 6, Identity(6));
    // An extra UAV far from everyone is isolated.
    problem.uavs.push_back({Vec2(-500.0, 0.0), Vec2(-600.0, 0.0), 5.0});
    int isolated = 0;
    const int components = CountComponentsByBfs(problem, isolated);
    ecaso::internal::StepDecomposition decomposition;
    decomposition.Build(problem);
    EXPECT_EQ(decomposition.cluster_count(), components);
    EXPECT_EQ(static_cast<int>(decomposition.isolated().size()), isolated);
    EXPECT_GE(components, 2);
    EXPECT_EQ(isolated, 1 + 0);
  }
}

void ExpectSameAnswer(const StepSolution& a, const StepSolution& b, double tolerance) {
  ASSERT_EQ(a.velocities.size(), b.velocities.size());
  for (std::size_t k = 0; k < a.velocities.size(); ++k)
    EXPECT_LT((a.velocities[k] - b.velocities[k]).norm(), tolerance) << "UAV " << k;
  EXPECT_NEAR(a.objective, b.objective, 1e-6 * std::max(1.0, b.objective));
}

const SolveBudget kGenerous{60.0};

// linearized (Ipopt) and the half-plane QP are strictly convex programs: one optimum, which the
// joint solve and the cluster-by-cluster solve must both find.
TEST(DecomposingPlanner, ClusterByClusterEqualsTheJointSolveForConvexMethods) {
  PlannerSettings linearized;
  linearized.method = PlannerMethod::kLinearized;
  int clustered = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    StepProblem problem = SeveralClusters(seed, 4, Identity(4));
    for (bool midpoints : {false, true}) {
      problem.midpoint_checks = midpoints;
      const StepSolution joint_ipopt = ecaso::internal::MakeClusterPlanner(linearized)->Solve(problem, kGenerous);
      const StepSolution split_ipopt = ecaso::MakeStepPlanner(linearized)->Solve(problem, kGenerous);
      ASSERT_EQ(joint_ipopt.status, SolveStatus::kOptimal);
      ASSERT_EQ(split_ipopt.status, SolveStatus::kOptimal);
      ExpectSameAnswer(split_ipopt, joint_ipopt, 1e-4);

      const StepSolution joint_qp = ecaso::internal::MakeHalfPlaneQpPlanner(linearized)->Solve(problem, kGenerous);
      const StepSolution split_qp = ecaso::internal::MakeDecomposingPlanner(
                                        ecaso::internal::MakeHalfPlaneQpPlanner(linearized))->Solve(problem, kGenerous);
      ASSERT_EQ(joint_qp.status, SolveStatus::kOptimal);
      ASSERT_EQ(split_qp.status, SolveStatus::kOptimal);
      ExpectSameAnswer(split_qp, joint_qp, 1e-7);
      EXPECT_GE(split_qp.clusters, 2);
      clustered += split_qp.clusters;
      // Separation binds: the answer is not the unconstrained greedy one.
      EXPECT_GT(split_qp.objective, ecaso::StepObjective(problem, ecaso::internal::GreedyVelocities(problem)) + 1e-3);
    }
  }
  EXPECT_GE(clustered, 12 * 2);
}

// The controller's guidance reaches each cluster with its own UAVs and pairs: the decomposed qp
// step equals, bit for bit, qp run on each cluster by hand, its sub-problem and sub-guidance built
// here from a breadth-first search; an isolated UAV flies its guided greedy velocity.
TEST(DecomposingPlanner, EachClusterGetsItsShareOfTheGuidance) {
  PlannerSettings qp;
  qp.method = PlannerMethod::kQp;
  StepProblem problem = SeveralClusters(4, 3, {2, 0, 1});
  problem.uavs.push_back({Vec2(-500.0, 0.0), Vec2(-600.0, 0.0), 5.0});
  const std::size_t n = problem.uavs.size();
  StepGuidance guidance;
  guidance.Reset(n);
  for (std::size_t k = 0; k < n; ++k) {
    guidance.uavs[k].along_track_weight = k % 3 == 0 ? 9.0 : 1.0;
    guidance.uavs[k].may_retreat = k % 4 == 1;
    guidance.uavs[k].turn = k % 5 == 2 ? 0.5 : 0.0;
  }
  for (std::size_t i = 0; i < problem.pairs.size(); ++i) guidance.moves_as_one.push_back(i % 3 == 1);
  ecaso::internal::GreedyVelocities(problem, guidance, guidance.greedy);
  guidance.greedy[n - 1] = Vec2(0.0, 3.0);
  guidance.look_ahead = 6.0;

  const StepSolution guided = ecaso::internal::MakeGuidedStepPlanner(qp)->SolveGuided(problem, guidance, kGenerous);
  EXPECT_EQ(guided.velocities[n - 1], Vec2(0.0, 3.0));
  const StepSolution plain = ecaso::MakeStepPlanner(qp)->Solve(problem, kGenerous);
  int changed = 0;
  for (std::size_t k = 0; k + 1 < n; ++k) changed += guided.velocities[k] != plain.velocities[k];
  EXPECT_GT(changed, 0) << "the guidance must matter here";

  std::vector<std::vector<int>> adjacent(n);
  for (const auto& pair : problem.pairs) {
    adjacent[pair.a].push_back(pair.b);
    adjacent[pair.b].push_back(pair.a);
  }
  std::vector<bool> seen(n, false);
  int clusters = 0;
  for (std::size_t first = 0; first < n; ++first) {
    if (seen[first] || adjacent[first].empty()) continue;
    std::vector<int> members{static_cast<int>(first)};
    seen[first] = true;
    for (std::size_t head = 0; head < members.size(); ++head)
      for (int v : adjacent[members[head]])
        if (!seen[v]) seen[v] = true, members.push_back(v);
    std::sort(members.begin(), members.end());
    std::vector<int> local(n, -1);
    StepProblem sub;
    sub.tau = problem.tau;
    sub.midpoint_checks = problem.midpoint_checks;
    StepGuidance sub_guidance;
    sub_guidance.look_ahead = guidance.look_ahead;
    for (int k : members) {
      local[k] = static_cast<int>(sub.uavs.size());
      sub.uavs.push_back(problem.uavs[k]);
      sub_guidance.uavs.push_back(guidance.uavs[k]);
      sub_guidance.greedy.push_back(guidance.greedy[k]);
    }
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      ecaso::PairConstraint pair = problem.pairs[i];
      if (local[pair.a] < 0) continue;
      pair.a = local[pair.a];
      pair.b = local[pair.b];
      sub.pairs.push_back(pair);
      sub_guidance.moves_as_one.push_back(guidance.moves_as_one[i]);
    }
    const StepSolution part = ecaso::internal::MakeQpPlanner(qp)->SolveGuided(sub, sub_guidance, kGenerous);
    for (std::size_t j = 0; j < members.size(); ++j)
      EXPECT_EQ(guided.velocities[members[j]], part.velocities[j]) << "UAV " << members[j];
    ++clusters;
  }
  EXPECT_EQ(clusters, 3);
  EXPECT_EQ(guided.clusters, 3);
}

// The same clusters listed in another order give the same velocities, bit for bit, UAV by UAV.
TEST(DecomposingPlanner, AnswerDoesNotDependOnClusterOrder) {
  for (PlannerMethod method : {PlannerMethod::kQp, PlannerMethod::kNlp, PlannerMethod::kMiqp}) {
    PlannerSettings settings;
    settings.method = method;
    const StepProblem forward = SeveralClusters(3, 3, {0, 1, 2});
    const StepProblem reversed = SeveralClusters(3, 3, {2, 0, 1});
    const StepSolution a = ecaso::MakeStepPlanner(settings)->Solve(forward, kGenerous);
    const StepSolution b = ecaso::MakeStepPlanner(settings)->Solve(reversed, kGenerous);
    // Map UAVs by position: they are the same UAVs in another order.
    for (std::size_t i = 0; i < forward.uavs.size(); ++i) {
      std::size_t j = 0;
      while (j < reversed.uavs.size() && reversed.uavs[j].position != forward.uavs[i].position) ++j;
      ASSERT_LT(j, reversed.uavs.size());
      EXPECT_EQ(a.velocities[i], b.velocities[j]) << ecaso::AsString(method) << " UAV " << i;
    }
    EXPECT_EQ(a.status, b.status);
  }
}

// A budget that has run out before the call bounds the whole Solve: no cluster is solved, every
// clustered UAV hovers, isolated UAVs keep their closed form, and the step says so.
TEST(DecomposingPlanner, ATinyBudgetBoundsTheWholeSolve) {
  StepProblem problem = SeveralClusters(5, 4, Identity(4));
  problem.uavs.push_back({Vec2(-500.0, 0.0), Vec2(-600.0, 0.0), 5.0});
  for (PlannerMethod method : {PlannerMethod::kQp, PlannerMethod::kLinearized, PlannerMethod::kNlp,
                               PlannerMethod::kFixedMargin, PlannerMethod::kMiqp}) {
    PlannerSettings settings;
    settings.method = method;
    const StepSolution solution = ecaso::MakeStepPlanner(settings)->Solve(problem, SolveBudget{0.0});
    EXPECT_TRUE(solution.wall_clock_hit) << ecaso::AsString(method);
    EXPECT_EQ(solution.status, SolveStatus::kFallback) << ecaso::AsString(method);
    EXPECT_EQ(solution.iterations, 0) << ecaso::AsString(method);
    const std::size_t last = problem.uavs.size() - 1;
    for (std::size_t k = 0; k < last; ++k) EXPECT_EQ(solution.velocities[k], Vec2::Zero());
    EXPECT_NEAR((solution.velocities[last] - Vec2(-5.0, 0.0)).norm(), 0.0, 1e-12);
  }
}

// The cluster planners themselves bound their own call the same way, fallback included.
TEST(ClusterPlanners, ATinyBudgetStopsEverySolverRun) {
  const StepProblem problem = SeveralClusters(7, 1, Identity(1));
  for (PlannerMethod method : {PlannerMethod::kQp, PlannerMethod::kLinearized, PlannerMethod::kNlp,
                               PlannerMethod::kMiqp}) {
    PlannerSettings settings;
    settings.method = method;
    const StepSolution solution = ecaso::internal::MakeClusterPlanner(settings)->Solve(problem, SolveBudget{1e-9});
    EXPECT_TRUE(solution.wall_clock_hit) << ecaso::AsString(method);
    EXPECT_NE(solution.status, SolveStatus::kOptimal) << ecaso::AsString(method);
    EXPECT_LE(ecaso::MaxViolation(StepProblem{problem.tau, problem.uavs, {}, false, {}, {}}, solution.velocities), 1e-6);
  }
}

}  // namespace
