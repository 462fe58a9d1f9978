// The search behind swap_plan.h; see there for what each function promises.
#include "swap_plan/swap_plan.h"

#include "step/spatial_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecaso::internal {
namespace {

// Reused by every iteration: one step's midpoints, the grid over them and its candidate pairs.
struct PairWorkspace {
  std::vector<Vec2> midpoints;
  UniformGrid grid;
  std::vector<IndexPair> pairs;
};

// Extra reach of a step's neighbour list, m: the list is rebuilt only once some UAV has moved,
// or the step's longest flight grown, by enough to use it up.
constexpr double kNeighbourSkin = 1.5;

// Per step, the pairs that may come within the separation (a Verlet list): built from the grid
// over the step's midpoints at a reach of separation + the longest flight + kNeighbourSkin, and
// kept while every pair outside it must still be farther apart than the separation anywhere in
// the step.
struct NeighbourLists {
  std::vector<std::vector<IndexPair>> pairs;  // per step, sorted by (a, b)
  std::vector<Vec2> reference;                // each step's midpoints at its last build
  std::vector<double> reference_longest;      // per step, its longest flight then, m
  std::vector<bool> built;
};

double LongestStepAt(const SwapPlan& plan, int t) {
  double longest = 0.0;
  for (int k = 0; k < plan.uavs; ++k) longest = std::max(longest, (plan.At(t + 1, k) - plan.At(t, k)).norm());
  return longest;
}

// Every pair (a, b), a < b, sorted by (a, b), whose offset at the middle of step t is within
// `radius` + the step's longest flight (`longest`, m): a superset of the pairs that come within
// `radius` anywhere in the step (each UAV is within half its flight of its midpoint throughout).
void PairsNearInStep(const SwapPlan& plan, int t, double radius, double longest, PairWorkspace& workspace) {
  workspace.midpoints.resize(static_cast<std::size_t>(plan.uavs));
  for (int k = 0; k < plan.uavs; ++k) workspace.midpoints[static_cast<std::size_t>(k)] = 0.5 * (plan.At(t, k) + plan.At(t + 1, k));
  const double reach = radius + longest;
  workspace.grid.Build(workspace.midpoints, reach);
  workspace.grid.PairsWithin(reach, workspace.pairs);
}

// Step t's neighbour list, rebuilt if it no longer covers every pair that can come within
// `separation`: a pair outside it was reach apart at the build, its midpoints' offset has since
// shrunk by at most twice the largest move of a midpoint, and the reach it needs has grown by
// the growth of the longest flight.
const std::vector<IndexPair>& NeighboursInStep(const SwapPlan& plan, int t, double separation, PairWorkspace& workspace,
                                               NeighbourLists& lists) {
  const std::size_t first = static_cast<std::size_t>(t * plan.uavs);
  const double longest = LongestStepAt(plan, t);
  if (lists.built[static_cast<std::size_t>(t)]) {
    double moved = 0.0;
    for (int k = 0; k < plan.uavs; ++k)
      moved = std::max(moved, (0.5 * (plan.At(t, k) + plan.At(t + 1, k)) - lists.reference[first + static_cast<std::size_t>(k)]).norm());
    if (longest - lists.reference_longest[static_cast<std::size_t>(t)] + 2.0 * moved < kNeighbourSkin)
      return lists.pairs[static_cast<std::size_t>(t)];
  }
  PairsNearInStep(plan, t, separation + kNeighbourSkin, longest, workspace);
  lists.pairs[static_cast<std::size_t>(t)] = workspace.pairs;
  std::copy(workspace.midpoints.begin(), workspace.midpoints.end(), lists.reference.begin() + static_cast<std::ptrdiff_t>(first));
  lists.reference_longest[static_cast<std::size_t>(t)] = longest;
  lists.built[static_cast<std::size_t>(t)] = true;
  return lists.pairs[static_cast<std::size_t>(t)];
}

// The penalty's gradient with respect to every position (the fixed ends get one too; it is not
// applied). Pairs farther apart than `cull` at both ends of a step cannot fall short in it while
// its steps keep the limit (the exact check has no cull). The terms are summed in the order of
// the double loop over (t, a, b), so the neighbour lists change no bit of the result.
void PenaltyGradient(const SwapPlan& plan, double separation, double step_limit, double speed_weight,
                     PairWorkspace& workspace, NeighbourLists& lists, std::vector<Vec2>& gradient) {
  std::fill(gradient.begin(), gradient.end(), Vec2::Zero());
  const double cull = separation + 2.0 * step_limit + 0.5;
  const auto g = [&](int t, int k) -> Vec2& { return gradient[static_cast<std::size_t>(t * plan.uavs + k)]; };
  for (int t = 0; t < plan.steps; ++t) {
    // Only pairs that come within the separation add a term.
    const std::vector<IndexPair>& pairs = NeighboursInStep(plan, t, separation, workspace, lists);
    std::size_t next_pair = 0;
    for (int a = 0; a < plan.uavs; ++a) {
      const Vec2 step = plan.At(t + 1, a) - plan.At(t, a);
      const double length = step.norm();
      if (length > step_limit) {
        const Vec2 push = 2.0 * speed_weight * (length - step_limit) / length * step;
        g(t + 1, a) += push;
        g(t, a) -= push;
      }
      for (; next_pair < pairs.size() && pairs[next_pair].first == a; ++next_pair) {
        const int b = pairs[next_pair].second;
        const Vec2 d0 = plan.At(t, a) - plan.At(t, b), d1 = plan.At(t + 1, a) - plan.At(t + 1, b);
        if (d0.norm() > cull && d1.norm() > cull) continue;
        double s = 0.0;
        const double d = ClosestApproachInStep(d0, d1, s);
        if (d >= separation) continue;
        const Vec2 away = d > 1e-9 ? Vec2((d0 + s * (d1 - d0)) / d) : Vec2::UnitX();
        const Vec2 pull = -2.0 * (separation - d) * away;
        g(t, a) += (1.0 - s) * pull;
        g(t, b) -= (1.0 - s) * pull;
        g(t + 1, a) += s * pull;
        g(t + 1, b) -= s * pull;
      }
    }
  }
}

// The exact check, with pairs found through the grid: the least separation over the pairs near
// enough to come within `radius`. Exact whenever it is at most `radius`; above, the caller
// falls back to every pair.
SwapPlanCheck CheckNearPairs(const SwapPlan& plan, double radius, PairWorkspace& workspace) {
  SwapPlanCheck check{std::numeric_limits<double>::infinity(), 0.0};
  for (int t = 0; t < plan.steps; ++t) {
    const double longest = LongestStepAt(plan, t);
    check.longest_step = std::max(check.longest_step, longest);
    PairsNearInStep(plan, t, radius, longest, workspace);
    for (const IndexPair& pair : workspace.pairs) {
      double s = 0.0;
      const double d = ClosestApproachInStep(plan.At(t, pair.first) - plan.At(t, pair.second),
                                             plan.At(t + 1, pair.first) - plan.At(t + 1, pair.second), s);
      check.least_separation = std::min(check.least_separation, d);
    }
  }
  return check;
}

SwapPlanCheck CheckEveryPair(const SwapPlan& plan) {
  SwapPlanCheck check{std::numeric_limits<double>::infinity(), 0.0};
  for (int t = 0; t < plan.steps; ++t)
    for (int a = 0; a < plan.uavs; ++a) {
      check.longest_step = std::max(check.longest_step, (plan.At(t + 1, a) - plan.At(t, a)).norm());
      for (int b = a + 1; b < plan.uavs; ++b) {
        double s = 0.0;
        const double d = ClosestApproachInStep(plan.At(t, a) - plan.At(t, b), plan.At(t + 1, a) - plan.At(t + 1, b), s);
        check.least_separation = std::min(check.least_separation, d);
      }
    }
  return check;
}

SwapPlanCheck CheckWith(const SwapPlan& plan, double radius, PairWorkspace& workspace) {
  const SwapPlanCheck near = CheckNearPairs(plan, radius, workspace);
  return near.least_separation <= radius ? near : CheckEveryPair(plan);
}

// Sweeps of the projection: on circle-64's search it either needed none (the iterate already kept
// the limit) or had not converged after 20,000, so a plan that needs more is left unprojected
// (and fails the check) rather than paid for.
constexpr int kProjectionSweeps = 200;

// Shortens every step longer than the limit, moving only free positions, until none is.
void ProjectOntoSpeed(SwapPlan& plan, double step_limit) {
  for (int sweep = 0; sweep < kProjectionSweeps; ++sweep) {
    bool changed = false;
    for (int k = 0; k < plan.uavs; ++k)
      for (int t = 0; t < plan.steps; ++t) {
        Vec2& from = plan.At(t, k);
        Vec2& to = plan.At(t + 1, k);
        const Vec2 step = to - from;
        const double excess = step.norm() - step_limit;
        if (excess <= 0.0) continue;
        changed = true;
        const Vec2 along = step.normalized();
        const bool from_free = t > 0, to_free = t + 1 < plan.steps;
        if (from_free && to_free) {
          from += 0.5 * excess * along;
          to -= 0.5 * excess * along;
        } else if (from_free) {
          from += excess * along;
        } else if (to_free) {
          to -= excess * along;
        }
      }
    if (!changed) return;
  }
}

// A circular arc from start to target through the point `offset` to the right of the chord's
// midpoint, flown at constant speed over the plan's steps (offset 0: the straight line).
void ArcStart(SwapPlan& plan, int k, const Vec2& start, const Vec2& target, double offset) {
  const Vec2 chord = target - start;
  const double half = 0.5 * chord.norm();
  const Vec2 along = chord / (2.0 * half), right(along.y(), -along.x());
  const double radius = offset > 0.0 ? (half * half + offset * offset) / (2.0 * offset) : 0.0;
  const Vec2 centre = 0.5 * (start + target) - (radius - offset) * right;
  const double first = std::atan2((start - centre).y(), (start - centre).x());
  // Bulging to the right, the arc runs anticlockwise about its centre: the minor arc while the
  // offset is under half the chord (the centre on the left), the major one beyond.
  const double minor = offset > 0.0 ? 2.0 * std::asin(std::min(1.0, half / radius)) : 0.0;
  const double sweep = offset > half ? 2.0 * M_PI - minor : minor;
  for (int t = 0; t <= plan.steps; ++t) {
    const double f = static_cast<double>(t) / plan.steps;
    const double angle = first + f * sweep;
    plan.At(t, k) = offset > 0.0 ? Vec2(centre + radius * Vec2(std::cos(angle), std::sin(angle))) : Vec2(start + f * chord);
  }
  plan.At(0, k) = start;
  plan.At(plan.steps, k) = target;
}

}  // namespace

double ClosestApproachInStep(const Vec2& d0, const Vec2& d1, double& s) {
  const Vec2 change = d1 - d0;
  const double squared = change.squaredNorm();
  s = squared > 1e-18 ? std::clamp(-d0.dot(change) / squared, 0.0, 1.0) : 0.0;
  return (d0 + s * change).norm();
}

SwapPlanCheck CheckSwapPlan(const SwapPlan& plan) {
  // Any radius gives the exact answer (CheckWith); 10 m keeps the grid's pairs few in a fleet
  // lambda (3 to 5 m) apart.
  PairWorkspace workspace;
  return CheckWith(plan, 10.0, workspace);
}

SwapPlan ArcPlan(const std::vector<Vec2>& starts, const std::vector<Vec2>& targets, int steps, double offset,
                 double odd_offset) {
  SwapPlan plan;
  plan.uavs = static_cast<int>(starts.size());
  plan.steps = steps;
  plan.positions.assign(static_cast<std::size_t>((steps + 1) * plan.uavs), Vec2::Zero());
  for (int k = 0; k < plan.uavs; ++k)
    ArcStart(plan, k, starts[static_cast<std::size_t>(k)], targets[static_cast<std::size_t>(k)],
             k % 2 == 1 ? odd_offset : offset);
  return plan;
}

SwapPlan SearchSwapPlan(SwapPlan plan, double separation, double step_limit, int iterations, SwapPlanCheck& best_check,
                        std::chrono::steady_clock::time_point deadline, bool* stopped) {
  if (stopped) *stopped = false;
  const SwapPlan start = plan;
  const std::size_t size = plan.positions.size();
  std::vector<Vec2> gradient(size), first(size, Vec2::Zero()), second(size, Vec2::Zero());
  PairWorkspace workspace;
  NeighbourLists lists;
  lists.pairs.resize(static_cast<std::size_t>(plan.steps));
  lists.reference.resize(size);
  lists.reference_longest.resize(static_cast<std::size_t>(plan.steps));
  lists.built.assign(static_cast<std::size_t>(plan.steps), false);
  SwapPlan best = plan;
  best_check = {-1.0, 0.0};
  // Aim a little over the separation, and a little under the speed, so that the optimum lands
  // on the right side of both.
  const double aim = separation + 0.01, limit = step_limit - 0.003;
  for (int iteration = 1; iteration <= iterations; ++iteration) {
    const double progress = static_cast<double>(iteration) / iterations;
    const double rate = 0.002 + 0.05 * (1.0 + std::cos(M_PI * progress));
    PenaltyGradient(plan, aim, limit, 10.0 * std::pow(100.0, progress), workspace, lists, gradient);
    const double first_correction = 1.0 - std::pow(0.9, iteration), second_correction = 1.0 - std::pow(0.999, iteration);
    for (int t = 1; t < plan.steps; ++t)
      for (int k = 0; k < plan.uavs; ++k) {
        const std::size_t i = static_cast<std::size_t>(t * plan.uavs + k);
        first[i] = 0.9 * first[i] + 0.1 * gradient[i];
        second[i] = 0.999 * second[i] + 0.001 * gradient[i].cwiseProduct(gradient[i]);
        const Vec2 scale = (second[i] / second_correction).cwiseSqrt().array() + 1e-8;
        plan.positions[i] -= rate * (first[i] / first_correction).cwiseQuotient(scale);
      }
    // Every iteration: one of circle-256 takes milliseconds, and a session's deadline is tau / 2.
    if (std::chrono::steady_clock::now() > deadline) {
      best_check = {-1.0, 0.0};
      if (stopped) *stopped = true;
      return start;
    }
    if (iteration % 200 != 0 && iteration != iterations) continue;
    SwapPlan projected = plan;
    ProjectOntoSpeed(projected, step_limit - 1e-9);
    const SwapPlanCheck check = CheckWith(projected, 2.0 * separation, workspace);
    if (check.longest_step <= step_limit + 1e-9 && check.least_separation > best_check.least_separation) {
      best_check = check;
      best = projected;
    }
  }
  return best;
}

}  // namespace ecaso::internal
