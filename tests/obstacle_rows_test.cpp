// Keep-out rows (StepProblem::obstacle_rows) in nlp, linearized, fixed-margin and miqp (the
// branch-and-bound and Bonmin), against an independent brute force: a grid over each UAV's
// velocity disc, filtered by the step's constraints, refined around its best point.
#include "step/planners_internal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace ecaso {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// An answer may be worse than the grid's best by what the solvers' 1e-6 m back-offs cost.
constexpr double kNotWorse = 1e-4;
// The refined grid comes this close to the true optimum, relative (a grid point rarely lands
// exactly on a corner of several active rows).
constexpr double kFound = 1e-4;

PlanningUav Uav(Vec2 position, Vec2 target, double v_max) {
  PlanningUav uav;
  uav.position = position;
  uav.target = target;
  uav.v_max = v_max;
  return uav;
}

// normal . x >= offset, scaled to a unit normal.
ObstacleRow Row(int uav, Vec2 normal, double offset) {
  ObstacleRow row;
  row.uav = uav;
  row.normal = normal / normal.norm();
  row.offset = offset / normal.norm();
  return row;
}

PairConstraint Pair(const StepProblem& problem, int a, int b, double required) {
  PairConstraint pair;
  pair.a = a;
  pair.b = b;
  pair.required = required;
  pair.lambda = required;
  pair.sigma = 1.0;
  pair.normal = (problem.uavs[a].position - problem.uavs[b].position).normalized();
  return pair;
}

// How a brute force reads the pairs: as the method's own program does.
enum class Separation { kExact, kHalfPlane, kPolygon };

struct Method {
  std::string name;
  PlannerSettings settings;
  Separation separation;
  bool faces;  ///< holds a keep-out row by one of its faces too (miqp)
};

std::vector<Method> Methods() {
  std::vector<Method> methods;
  auto add = [&](const std::string& name, PlannerMethod method, MiqpSolver solver, Separation separation,
                 bool faces) {
    PlannerSettings settings;
    settings.method = method;
    settings.miqp_solver = solver;
    settings.node_limit = 100000;
    settings.tree_iteration_limit = 100000000;
    methods.push_back({name, settings, separation, faces});
  };
  add("nlp", PlannerMethod::kNlp, MiqpSolver::kBranchAndBound, Separation::kExact, false);
  add("fixed-margin", PlannerMethod::kFixedMargin, MiqpSolver::kBranchAndBound, Separation::kExact, false);
  add("linearized", PlannerMethod::kLinearized, MiqpSolver::kBranchAndBound, Separation::kHalfPlane, false);
  add("miqp", PlannerMethod::kMiqp, MiqpSolver::kBranchAndBound, Separation::kPolygon, true);
  // Without Bonmin in the build, miqp-bonmin is not run.
  if (HasBonmin()) add("miqp-bonmin", PlannerMethod::kMiqp, MiqpSolver::kBonmin, Separation::kPolygon, true);
  return methods;
}

// One UAV's own constraints: speed (7), progress (5) and its keep-out rows, each met at the end
// or (with faces) by a face whose start and end both hold.
bool UavFeasible(const StepProblem& problem, bool faces, int k, const Vec2& v) {
  const PlanningUav& u = problem.uavs[static_cast<std::size_t>(k)];
  if (v.norm() > u.v_max) return false;
  const Vec2 end = u.position + v * problem.tau;
  if ((end - u.target).norm() > (u.position - u.target).norm()) return false;
  for (const ObstacleRow& row : problem.obstacle_rows) {
    if (row.uav != k) continue;
    bool met = row.normal.dot(end) >= row.offset;
    for (int f = 0; faces && !met && f < row.face_count; ++f) {
      const ObstacleFace& face = problem.obstacle_faces[static_cast<std::size_t>(row.first_face + f)];
      met = face.normal.dot(u.position) >= face.offset && face.normal.dot(end) >= face.offset;
    }
    if (!met) return false;
  }
  return true;
}

bool PairFeasible(const StepProblem& problem, Separation separation, const PairConstraint& pair, const Vec2& va,
                  const Vec2& vb) {
  const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
  const Vec2 end = d + (va - vb) * problem.tau, mid = d + (va - vb) * (0.5 * problem.tau);
  switch (separation) {
    case Separation::kExact: return end.norm() >= pair.required && mid.norm() >= pair.required;
    case Separation::kHalfPlane:
      return pair.normal.dot(end) >= pair.required && pair.normal.dot(mid) >= pair.required;
    case Separation::kPolygon:
      for (int j = 0; j < 8; ++j) {
        const double angle = 2.0 * std::numbers::pi * j / 8.0;
        const Vec2 n(std::cos(angle) * pair.normal.x() - std::sin(angle) * pair.normal.y(),
                     std::sin(angle) * pair.normal.x() + std::cos(angle) * pair.normal.y());
        if (n.dot(end) >= pair.required && n.dot(mid) >= pair.required) return true;
      }
      return false;
  }
  return false;
}

struct BruteForce {
  double objective = kInf;
  std::vector<Vec2> velocities;
};

// A grid of spacing h over every UAV's disc (one or two UAVs), then repeated finer grids around
// the best point so far.
BruteForce Solve(const StepProblem& problem, Separation separation, bool faces) {
  const int count = static_cast<int>(problem.uavs.size());
  auto feasible = [&](const std::vector<Vec2>& v) {
    for (int k = 0; k < count; ++k)
      if (!UavFeasible(problem, faces, k, v[static_cast<std::size_t>(k)])) return false;
    for (const PairConstraint& pair : problem.pairs)
      if (!PairFeasible(problem, separation, pair, v[static_cast<std::size_t>(pair.a)], v[static_cast<std::size_t>(pair.b)]))
        return false;
    return true;
  };
  BruteForce best;
  auto consider = [&](const std::vector<Vec2>& v) {
    if (!feasible(v)) return;
    const double objective = StepObjective(problem, v);
    if (objective < best.objective) best = {objective, v};
  };
  const double h = count == 1 ? 0.005 : 0.05;
  std::vector<std::vector<Vec2>> grids(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double r = problem.uavs[static_cast<std::size_t>(k)].v_max;
    for (double x = -r; x <= r; x += h)
      for (double y = -r; y <= r; y += h)
        if (UavFeasible(problem, faces, k, {x, y})) grids[static_cast<std::size_t>(k)].emplace_back(x, y);
  }
  if (count == 1) {
    for (const Vec2& v : grids[0]) consider({v});
  } else {
    for (const Vec2& va : grids[0])
      for (const Vec2& vb : grids[1]) consider({va, vb});
  }
  // Refine: a (2 * 5 + 1)^(2 count) grid around the best, halving a round.
  double half_width = 2.0 * h;
  for (int round = 0; round < 24 && std::isfinite(best.objective); ++round) {
    const std::vector<Vec2> centre = best.velocities;
    const double step = half_width / 5.0;
    const int dims = 2 * count;
    std::vector<int> index(static_cast<std::size_t>(dims), -5);
    while (true) {
      std::vector<Vec2> v = centre;
      for (int d = 0; d < dims; ++d) v[static_cast<std::size_t>(d / 2)][d % 2] += step * index[static_cast<std::size_t>(d)];
      consider(v);
      int d = 0;
      while (d < dims && ++index[static_cast<std::size_t>(d)] > 5) index[static_cast<std::size_t>(d++)] = -5;
      if (d == dims) break;
    }
    half_width = 2.5 * step;
  }
  return best;
}

void ExpectOptimal(const StepProblem& problem, const std::string& label) {
  for (const Method& method : Methods()) {
    SCOPED_TRACE(label + " / " + method.name);
    const BruteForce brute = Solve(problem, method.separation, method.faces);
    ASSERT_TRUE(std::isfinite(brute.objective));
    // Something binds: the straight lines at best speed are not the answer.
    EXPECT_GT(brute.objective, StepObjective(problem, internal::GreedyVelocities(problem)) + 1e-2);
    const StepSolution solution = MakeStepPlanner(method.settings)->Solve(problem, SolveBudget{30.0});
    EXPECT_TRUE(solution.status == SolveStatus::kOptimal) << AsString(solution.status) << " " << solution.detail.message;
    EXPECT_LE(MaxViolation(problem, solution.velocities), 1e-6);
    const double objective = StepObjective(problem, solution.velocities);
    EXPECT_LE(objective, brute.objective + kNotWorse);
    EXPECT_LE(brute.objective, objective * (1.0 + kFound));
  }
}

// A square keep-out polygon [0, 2] x [0, 2] (faces outward) and a UAV above its top-left corner
// bound past its far side: the corner's nearest-point row, -x + y >= 2, blocks the way; the top
// face y >= 2, held at both ends, lets it along the top.
StepProblem BesideASquare(bool with_faces) {
  StepProblem problem;
  problem.tau = 1.0;
  problem.uavs = {Uav({-0.2, 2.2}, {4.0, 0.5}, 1.0)};
  ObstacleRow row = Row(0, {-1.0, 1.0}, 2.0);
  if (with_faces) {
    problem.obstacle_faces = {{{0.0, 1.0}, 2.0}, {{-1.0, 0.0}, 0.0}, {{0.0, -1.0}, 0.0}, {{1.0, 0.0}, 2.0}};
    row.first_face = 0;
    row.face_count = 4;
  }
  problem.obstacle_rows = {row};
  return problem;
}

TEST(ObstacleRows, OneUavOneRowIsHeldAtTheOptimum) {
  StepProblem problem = BesideASquare(false);
  ExpectOptimal(problem, "corner row");
}

TEST(ObstacleRows, OneUavTwoRowsAndALeavingRowAreHeldAtTheOptimum) {
  StepProblem problem;
  problem.tau = 1.0;
  // A wall below (y >= 0) and one to the right (x <= 1); the target lies beyond both.
  problem.uavs = {Uav({0.0, 0.5}, {5.0, -3.0}, 1.5)};
  problem.obstacle_rows = {Row(0, {0.0, 1.0}, 0.0), Row(0, {-1.0, 0.0}, -1.0)};
  ExpectOptimal(problem, "two rows");
  // The UAV starts 0.2 m inside its row (it is leaving an obstacle): hover does not meet it.
  problem.uavs = {Uav({0.0, 0.8}, {3.0, 2.0}, 1.0)};
  problem.obstacle_rows = {Row(0, {0.0, 1.0}, 1.0), Row(0, {-1.0, 0.0}, -0.6)};
  ExpectOptimal(problem, "leaving row");
}

TEST(ObstacleRows, APairWithRowsIsHeldAtTheOptimum) {
  StepProblem problem;
  problem.tau = 1.0;
  // Nearly head-on, in two lanes: A between walls at y = -0.3 and 0.2, B between 0.2 and 0.7.
  // Neither may sidestep as far as it would, nor cross the other's lane: the pair slows down.
  problem.uavs = {Uav({0.0, 0.0}, {4.0, 0.0}, 1.0), Uav({3.0, 0.4}, {-1.0, 0.4}, 1.0)};
  problem.pairs = {Pair(problem, 0, 1, 2.0)};
  problem.obstacle_rows = {Row(0, {0.0, 1.0}, -0.3), Row(0, {0.0, -1.0}, -0.2), Row(1, {0.0, -1.0}, -0.7),
                           Row(1, {0.0, 1.0}, 0.2)};
  // Without the walls the answer differs: they bind.
  StepProblem free = problem;
  free.obstacle_rows.clear();
  EXPECT_LT(Solve(free, Separation::kExact, false).objective, Solve(problem, Separation::kExact, false).objective - 1e-2);
  ExpectOptimal(problem, "pair");
}

TEST(ObstacleRows, MiqpKeepsAFaceWhereTheRowAloneWouldBlock) {
  const StepProblem faces = BesideASquare(true), row_only = BesideASquare(false);
  const BruteForce with_faces = Solve(faces, Separation::kPolygon, true);
  const BruteForce without = Solve(row_only, Separation::kPolygon, false);
  // Along the top face at v_max: it ends where its speed circle meets y = 2.
  const double along = 4.2 - std::sqrt(1.0 - 0.2 * 0.2);
  EXPECT_NEAR(with_faces.objective, along * along + 1.5 * 1.5, 1e-3);
  EXPECT_LT(with_faces.objective, without.objective - 1.0);
  ExpectOptimal(faces, "faces");
  // The methods that hold the row alone answer the row-only optimum.
  for (const Method& method : Methods()) {
    if (method.faces) continue;
    SCOPED_TRACE(method.name);
    const StepSolution solution = MakeStepPlanner(method.settings)->Solve(faces, SolveBudget{30.0});
    EXPECT_NEAR(StepObjective(faces, solution.velocities), without.objective, 1e-3);
  }
}

TEST(ObstacleRows, MiqpFacesBesideAPairAreHeldAtTheOptimum) {
  StepProblem problem = BesideASquare(true);
  // A second UAV, coming the other way along the square's top, must be passed as well.
  problem.uavs.push_back(Uav({3.0, 2.6}, {-2.0, 2.6}, 1.0));
  problem.pairs = {Pair(problem, 0, 1, 1.5)};
  for (const Method& method : Methods()) {
    if (!method.faces) continue;
    SCOPED_TRACE(method.name);
    const BruteForce brute = Solve(problem, method.separation, true);
    ASSERT_TRUE(std::isfinite(brute.objective));
    const StepSolution solution = MakeStepPlanner(method.settings)->Solve(problem, SolveBudget{30.0});
    EXPECT_LE(MaxViolation(problem, solution.velocities), 1e-6);
    const double objective = StepObjective(problem, solution.velocities);
    EXPECT_LE(objective, brute.objective + kNotWorse);
    EXPECT_LE(brute.objective, objective * (1.0 + kFound));
  }
}

TEST(ObstacleRows, TheSlackFallbackGivesUpSeparationBeforeAKeepOutRow) {
  // No velocity separates this pair (required 5 m, at most 3 m apart after the step, and (5)
  // forbids moving apart along x). Unconstrained, the fallback sidesteps A downwards.
  StepProblem problem;
  problem.tau = 1.0;
  problem.uavs = {Uav({0.0, 0.0}, {10.0, 0.0}, 1.0), Uav({1.0, 0.0}, {-10.0, 0.0}, 1.0)};
  problem.pairs = {Pair(problem, 0, 1, 5.0)};
  problem.pairs[0].normal = Vec2(-1.0, -1.0).normalized();
  PlannerSettings settings;
  settings.method = PlannerMethod::kNlp;
  const StepSolution free = internal::SolveWithSlackFallback(problem, internal::kNoGuidance, settings, SolveBudget{30.0});
  ASSERT_LT(free.velocities[0].y(), -0.1);
  // A wall at y = 0 below A: the fallback keeps it.
  problem.obstacle_rows = {Row(0, {0.0, 1.0}, 0.0)};
  const StepSolution walled = internal::SolveWithSlackFallback(problem, internal::kNoGuidance, settings, SolveBudget{30.0});
  EXPECT_EQ(walled.status, SolveStatus::kFallback);
  EXPECT_LE(internal::ObstacleRowViolation(problem, 0, walled.velocities[0]), 1e-6);
  EXPECT_LE(internal::MotionViolation(problem, internal::kNoGuidance, walled.velocities), 1e-6);
}

TEST(ObstacleRows, TheSlackFallbackGetsAsFarOutAsItCan) {
  // 1.5 m inside its row with 1 m of reach: the best it can do is v_max straight out, not
  // towards its target (up to about 1e-5 m/s of sideways drift the penalty allows).
  StepProblem problem;
  problem.tau = 1.0;
  problem.uavs = {Uav({0.0, -0.5}, {5.0, 5.0}, 1.0)};
  problem.obstacle_rows = {Row(0, {0.0, 1.0}, 1.0)};
  PlannerSettings settings;
  settings.method = PlannerMethod::kNlp;
  const StepSolution solution = internal::SolveWithSlackFallback(problem, internal::kNoGuidance, settings, SolveBudget{30.0});
  EXPECT_EQ(solution.status, SolveStatus::kFallback);
  EXPECT_NEAR(solution.velocities[0].x(), 0.0, 1e-4);
  EXPECT_NEAR(solution.velocities[0].y(), 1.0, 1e-6);
}

}  // namespace
}  // namespace ecaso
