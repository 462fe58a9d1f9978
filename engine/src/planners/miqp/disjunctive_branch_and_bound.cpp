// The disjunctive branch-and-bound of the step MIQCP (see disjunctive_branch_and_bound.h).
#include "planners/miqp/disjunctive_branch_and_bound.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecaso::internal {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// The strong-convexity bounds are scaled by this, so that the QP's own rounding (its rows hold
// to 1e-10) can never make them claim more than is true.
constexpr double kBoundSafety = 1.0 - 1e-7;
// Outer approximation converges about quadratically once the active discs are known (the
// tangent at the radial projection of a point delta outside leaves O(delta^2)); a relaxation
// still outside after this many rounds is reported as numerical.
constexpr int kMaxCutRounds = 60;

}  // namespace

const char* AsString(BranchAndBoundOutcome outcome) {
  switch (outcome) {
    case BranchAndBoundOutcome::kProvenOptimal: return "proven optimal";
    case BranchAndBoundOutcome::kInfeasible: return "infeasible";
    case BranchAndBoundOutcome::kNodeLimit: return "node limit";
    case BranchAndBoundOutcome::kDeadline: return "deadline";
    case BranchAndBoundOutcome::kNumerical: return "numerical";
  }
  return "unknown";
}

bool DisjunctiveBranchAndBound::AddCutIfViolated(int uav, const Vec2& center, double radius, const Vec2& v) {
  const Vec2 offset = v - center;
  const double distance = offset.norm();
  if (distance - radius <= kDiscTolerance) return false;
  // The tangent at the radial projection of v: the disc lies on its inner side, v does not.
  const Vec2 normal = offset / distance;
  cuts_[uav].push_back({normal, normal.dot(center) + radius, -1});
  AddCutRow(uav, static_cast<int>(cuts_[uav].size()) - 1);
  return true;
}

Vec2 DisjunctiveBranchAndBound::ProjectOntoLens(const Vec2& point, double v_max, const Vec2& landing) {
  auto onto_disc = [](const Vec2& p, const Vec2& center, double radius) {
    const Vec2 offset = p - center;
    const double distance = offset.norm();
    return distance <= radius ? p : Vec2(center + offset * (radius / distance));
  };
  const double reach = landing.norm();
  const Vec2 on_speed = onto_disc(point, Vec2::Zero(), v_max);
  if ((on_speed - landing).norm() <= reach) return on_speed;
  const Vec2 on_progress = onto_disc(point, landing, reach);
  if (on_progress.norm() <= v_max) return on_progress;
  // Neither disc's projection lies in the other: the projection is the nearer corner of the lens.
  const Vec2 axis = landing / reach;
  const double along = v_max * v_max / (2.0 * reach);
  const double across = std::sqrt(std::max(0.0, v_max * v_max - along * along));
  const Vec2 side(-axis.y(), axis.x());
  const Vec2 first = along * axis + across * side, second = along * axis - across * side;
  return (first - point).squaredNorm() <= (second - point).squaredNorm() ? first : second;
}

void DisjunctiveBranchAndBound::AddTangentAt(int uav, const Vec2& center, double radius, const Vec2& near) {
  const Vec2 offset = near - center;
  const double distance = offset.norm();
  if (!(distance > 0.0)) return;
  const Vec2 normal = offset / distance;
  const Cut& last = cuts_[uav].back();
  // Already there (the radial cut is the same tangent): a second copy would be a dependent row.
  if ((normal - last.normal).squaredNorm() < 1e-16) return;
  cuts_[uav].push_back({normal, normal.dot(center) + radius, -1});
  AddCutRow(uav, static_cast<int>(cuts_[uav].size()) - 1);
}

void DisjunctiveBranchAndBound::AddCutRow(int uav, int cut_index) {
  Cut& cut = cuts_[uav][cut_index];
  cut.node = node_stamp_;
  QpRow row;
  row.Add(column_[uav], -cut.normal.x());
  row.Add(column_[uav] + 1, -cut.normal.y());
  row.rhs = -cut.rhs;
  rows_.push_back(row);
  row_cut_.push_back({uav, cut_index});
}

double DisjunctiveBranchAndBound::FaceShortfall(const StepMiqcp& program, int pair, int face) const {
  const Vec2 relative_position = program.PairOffset(pair);
  const Vec2 relative_step = program.PairStep(pair, velocities_);
  const Vec2& normal = program.FaceNormal(face);
  double shortfall = program.FaceRhs(face) - normal.dot(relative_position + relative_step);
  if (program.PairMidpoints(pair))
    shortfall = std::max(shortfall, program.FaceRhs(face) - normal.dot(relative_position + 0.5 * relative_step));
  return shortfall;
}

double DisjunctiveBranchAndBound::FaceDistance(const StepMiqcp& program, int pair, int face) const {
  // Distance in velocity space (m/s) from velocities_ to the face's rows: each row is
  // f tau n . (v_a - v_b) >= rhs' - n . (p_a - p_b), whose gradient has norm f tau |n| sqrt(free),
  // free the number of its UAVs that may move.
  const int a = program.PairFirstUav(pair), b = program.PairSecondUav(pair);
  const double free = static_cast<double>(!program.Pinned(a)) + static_cast<double>(b >= 0 && !program.Pinned(b));
  const Vec2 relative_position = program.PairOffset(pair);
  const Vec2 relative_step = program.PairStep(pair, velocities_);
  const Vec2& normal = program.FaceNormal(face);
  double distance = 0.0;
  for (const double fraction : {1.0, 0.5}) {
    if (fraction == 0.5 && !program.PairMidpoints(pair)) continue;
    const double shortfall = program.FaceRhs(face) - normal.dot(relative_position + fraction * relative_step);
    if (shortfall <= 0.0) continue;
    if (free == 0.0) return kInfinity;
    distance = std::max(distance, shortfall / (fraction * program.tau() * normal.norm() * std::sqrt(free)));
  }
  return distance;
}

double DisjunctiveBranchAndBound::PairDistance(const StepMiqcp& program, int pair) const {
  double least = kInfinity;
  const int first = program.PairFirstFace(pair);
  for (int face = first; face < first + program.PairFaceCount(pair); ++face) {
    if (program.FaceAllowed(face)) least = std::min(least, FaceDistance(program, pair, face));
  }
  return least;
}

double DisjunctiveBranchAndBound::PairViolation(const StepMiqcp& program, int pair) const {
  double least = kInfinity;
  const int first = program.PairFirstFace(pair);
  for (int face = first; face < first + program.PairFaceCount(pair); ++face) {
    if (program.FaceAllowed(face)) least = std::min(least, FaceShortfall(program, pair, face));
  }
  return least;
}

DisjunctiveBranchAndBound::NodeState DisjunctiveBranchAndBound::SolveRelaxation(const StepMiqcp& program,
                                                                                const int* choices,
                                                                                SteadyClock::time_point deadline,
                                                                                double& bound) {
  const int uav_count = program.num_uavs();
  const int pair_count = program.num_groups();
  const double tau = program.tau();
  bound = -kInfinity;
  ++node_stamp_;
  row_cut_.clear();
  column_.assign(uav_count, -1);
  qp_uavs_.clear();
  for (int pair = 0; pair < pair_count; ++pair) {
    if (choices[pair] < 0) continue;
    for (const int k : {program.PairFirstUav(pair), program.PairSecondUav(pair)}) {
      if (k < 0 || program.Pinned(k) || column_[k] >= 0) continue;
      column_[k] = 2 * static_cast<int>(qp_uavs_.size());
      qp_uavs_.push_back(k);
    }
  }
  for (int plain = 0; plain < program.num_plain_rows(); ++plain) {
    const int k = program.PlainRowUav(plain);
    if (program.Pinned(k) || column_[k] >= 0) continue;
    column_[k] = 2 * static_cast<int>(qp_uavs_.size());
    qp_uavs_.push_back(k);
  }
  // UAVs outside the QP keep their greedy velocity, their exact optimum with no face rows.
  velocities_ = greedy_;

  rows_.clear();
  for (int pair = 0; pair < pair_count; ++pair) {
    const int face = choices[pair];
    if (face < 0) continue;
    const int a = program.PairFirstUav(pair), b = program.PairSecondUav(pair);
    const Vec2& normal = program.FaceNormal(face);
    const double reach = program.FaceRhs(face) - normal.dot(program.PairOffset(pair));
    for (const double fraction : {1.0, 0.5}) {
      if (fraction == 0.5 && !program.PairMidpoints(pair)) continue;
      // n . (v_a - v_b) f tau >= rhs' - n . (p_a - p_b)
      QpRow row;
      if (column_[a] >= 0) {
        row.Add(column_[a], fraction * tau * normal.x());
        row.Add(column_[a] + 1, fraction * tau * normal.y());
      }
      if (b >= 0 && column_[b] >= 0) {
        row.Add(column_[b], -fraction * tau * normal.x());
        row.Add(column_[b] + 1, -fraction * tau * normal.y());
      }
      row.rhs = reach;
      if (row.count == 0) {
        // Both UAVs pinned: the row is a constant.
        if (reach > kFaceTolerance) return NodeState::kInfeasible;
        continue;
      }
      rows_.push_back(row);
      row_cut_.push_back({-1, -1});
    }
  }
  // Keep-out rows without faces to choose from: in every node.
  for (int plain = 0; plain < program.num_plain_rows(); ++plain) {
    const int k = program.PlainRowUav(plain);
    const Vec2& normal = program.PlainRowNormal(plain);
    const double reach = program.PlainRowRhs(plain) - normal.dot(program.uav(k).position());
    if (column_[k] < 0) {
      if (reach > kFaceTolerance) return NodeState::kInfeasible;
      continue;
    }
    QpRow row;
    row.Add(column_[k], tau * normal.x());
    row.Add(column_[k] + 1, tau * normal.y());
    row.rhs = reach;
    rows_.push_back(row);
    row_cut_.push_back({-1, -1});
  }

  const int n = 2 * static_cast<int>(qp_uavs_.size());
  u_.resize(n);
  for (const int k : qp_uavs_) {
    u_[column_[k]] = landing_[k].x();
    u_[column_[k] + 1] = landing_[k].y();
    // The cuts that held this UAV's last relaxation optimum: most nodes end near it. Any other
    // cut a node needs is made again where its point leaves a disc.
    for (const int cut_index : working_cuts_[k]) AddCutRow(k, cut_index);
  }

  for (int round = 0; round < kMaxCutRounds; ++round) {
    double objective = 0.0;
    if (n > 0) {
      const int max_iterations = 20 + 4 * static_cast<int>(rows_.size());
      const QpStatus status = qp_.Solve(u_, rows_, max_iterations, deadline, x_);
      qp_iterations_ += qp_.iterations();
      if (status == QpStatus::kInfeasible) return NodeState::kInfeasible;
      if (status == QpStatus::kDeadline) return NodeState::kDeadline;
      if (status != QpStatus::kOptimal) return NodeState::kNumerical;
      for (const int k : qp_uavs_) velocities_[k] = Vec2(x_[column_[k]], x_[column_[k] + 1]);
    }
    for (int k = 0; k < uav_count; ++k) objective += program.uav(k).Objective(velocities_[k]);
    // The polygon contains the node's set, so its optimum is a lower bound on the node.
    bound = std::max(bound, objective);
    // Each UAV's optimum, were its face multipliers final, is the projection onto its two discs
    // of pull = x - (the cut rows' share of x - u): x = u + sum lambda_i a_i over active rows.
    if (n > 0) {
      for (const int k : qp_uavs_) pull_[k] = velocities_[k];
      const std::vector<int>& active = qp_.active();
      const std::vector<double>& multipliers = qp_.multipliers();
      for (std::size_t i = 0; i < active.size(); ++i) {
        const auto [k, cut_index] = row_cut_[active[i]];
        if (k >= 0) pull_[k] += multipliers[i] * cuts_[k][cut_index].normal;  // a = -normal
      }
    }
    bool cut_added = false;
    for (const int k : qp_uavs_) {
      const Vec2 v = velocities_[k];
      const double v_max = program.uav(k).v_max();
      const double reach = landing_[k].norm();
      const bool speed_cut = AddCutIfViolated(k, Vec2::Zero(), v_max, v);
      const bool progress_cut = AddCutIfViolated(k, landing_[k], reach, v);
      if (speed_cut || progress_cut) {
        // The radial cuts above separate v; a tangent where the next optimum is predicted to lie
        // saves rounds (9 to 10 a node on paper-8uav, against 10 to 16 without it).
        const Vec2 predicted = ProjectOntoLens(pull_[k], v_max, landing_[k]);
        if (speed_cut) AddTangentAt(k, Vec2::Zero(), v_max, predicted);
        if (progress_cut) AddTangentAt(k, landing_[k], reach, predicted);
      }
      cut_added |= speed_cut || progress_cut;
    }
    if (!cut_added) {
      for (const int k : qp_uavs_) working_cuts_[k].clear();
      if (n > 0) {
        for (const int row : qp_.active()) {
          const auto [k, cut_index] = row_cut_[row];
          if (k >= 0) working_cuts_[k].push_back(cut_index);
        }
      }
      return NodeState::kPoint;
    }
  }
  return NodeState::kNumerical;
}

void DisjunctiveBranchAndBound::Solve(const StepMiqcp& program, const std::vector<Vec2>* incumbent,
                                      double incumbent_objective, const BranchAndBoundSettings& settings,
                                      BranchAndBoundResult& result) {
  result.outcome = BranchAndBoundOutcome::kNumerical;
  result.improved = false;
  result.nodes = 0;
  result.bound = -kInfinity;
  qp_iterations_ = 0;
  PrepareStep(program);
  PushRoot(program, incumbent != nullptr ? incumbent_objective : kInfinity);
  while (!open_.empty() && !LimitReached(settings, result)) {
    const OpenNode node = PopBestNode();
    if (Prunable(node.parent_bound)) {
      free_slots_.push_back(node.choices);
      continue;
    }
    if (!ExploreNode(program, node, settings.deadline, result)) break;
  }
  FinishStatus(result);
}

void DisjunctiveBranchAndBound::PrepareStep(const StepMiqcp& program) {
  const int uav_count = program.num_uavs();
  const int pair_count = program.num_groups();
  landing_.resize(uav_count);
  greedy_.resize(uav_count);
  cuts_.resize(uav_count);
  working_cuts_.resize(uav_count);
  pull_.resize(uav_count);
  for (int k = 0; k < uav_count; ++k) {
    cuts_[k].clear();
    working_cuts_[k].clear();
    const UavRows& uav = program.uav(k);
    landing_[k] = program.Pinned(k) ? Vec2::Zero() : Vec2((uav.target() - uav.position()) / program.tau());
    const double length = landing_[k].norm();
    // The projection of g onto the speed disc lies inside the progress disc (centre g, radius |g|).
    greedy_[k] = length > uav.v_max() ? Vec2(landing_[k] * (uav.v_max() / length)) : landing_[k];
  }
  decided_.assign(pair_count, 0);
  for (int pair = 0; pair < pair_count; ++pair) {
    const int first = program.PairFirstFace(pair);
    for (int face = first; face < first + program.PairFaceCount(pair); ++face)
      if (program.FaceForced(face)) decided_[pair] = 1;
  }
}

void DisjunctiveBranchAndBound::PushRoot(const StepMiqcp& program, double best) {
  search_ = {.best = best, .numerical_bound = kInfinity};
  open_.clear();
  free_slots_.clear();
  const int pair_count = program.num_groups();
  const int root = TakeSlot(pair_count);
  std::fill_n(choice_arena_.begin() + static_cast<std::ptrdiff_t>(root) * pair_count, pair_count, -1);
  // A pair with a single allowed face has it in every feasible point: fixed at the root, it
  // bounds every node instead of costing a one-child branching.
  for (int pair = 0; pair < pair_count; ++pair) {
    if (decided_[pair]) continue;
    int allowed = 0, only = -1;
    const int first = program.PairFirstFace(pair);
    for (int face = first; face < first + program.PairFaceCount(pair); ++face)
      if (program.FaceAllowed(face)) {
        ++allowed;
        only = face;
      }
    if (allowed == 1) choice_arena_[static_cast<std::size_t>(root) * pair_count + pair] = only;
  }
  open_.push_back({-kInfinity, 0, search_.sequence++, root});
}

bool DisjunctiveBranchAndBound::LimitReached(const BranchAndBoundSettings& settings, BranchAndBoundResult& result) {
  if (result.nodes >= settings.node_limit) {
    result.outcome = BranchAndBoundOutcome::kNodeLimit;
  } else if (SteadyClock::now() >= settings.deadline) {
    result.outcome = BranchAndBoundOutcome::kDeadline;
  } else {
    return false;
  }
  search_.stopped = true;
  return true;
}

DisjunctiveBranchAndBound::OpenNode DisjunctiveBranchAndBound::PopBestNode() {
  std::pop_heap(open_.begin(), open_.end(), Later{});
  const OpenNode node = open_.back();
  open_.pop_back();
  return node;
}

bool DisjunctiveBranchAndBound::ExploreNode(const StepMiqcp& program, const OpenNode& node,
                                            SteadyClock::time_point deadline, BranchAndBoundResult& result) {
  const int* choices = choice_arena_.data() + static_cast<std::ptrdiff_t>(node.choices) * program.num_groups();
  double relaxation_value = -kInfinity;
  const NodeState state = SolveRelaxation(program, choices, deadline, relaxation_value);
  ++result.nodes;
  switch (state) {
    case NodeState::kDeadline:
      // Back on the list, so its bound still counts in the gap.
      PushOpen(node);
      result.outcome = BranchAndBoundOutcome::kDeadline;
      search_.stopped = true;
      return false;
    case NodeState::kNumerical:
      search_.numerical = true;
      search_.numerical_bound = std::min(search_.numerical_bound, std::max(node.parent_bound, relaxation_value));
      break;
    case NodeState::kInfeasible:
      break;
    case NodeState::kPoint: {
      const int branch_pair = PickBranchPair(program, choices);
      if (branch_pair < 0) {
        UpdateIncumbent(program, result);
      } else {
        Branch(program, node, choices, branch_pair, relaxation_value);
      }
      break;
    }
  }
  // Only now: Branch's children copy their choices from this slot.
  free_slots_.push_back(node.choices);
  return true;
}

int DisjunctiveBranchAndBound::PickBranchPair(const StepMiqcp& program, const int* choices) const {
  int branch_pair = -1;
  double worst = kFaceTolerance;
  for (int pair = 0; pair < program.num_groups(); ++pair) {
    if (decided_[pair] || choices[pair] >= 0) continue;
    const double violation = PairViolation(program, pair);
    if (violation > worst) {
      worst = violation;
      branch_pair = pair;
    }
  }
  return branch_pair;
}

void DisjunctiveBranchAndBound::UpdateIncumbent(const StepMiqcp& program, BranchAndBoundResult& result) {
  // Every pair holds some face: feasible for the whole program, and optimal below this node.
  double objective = 0.0;
  for (int k = 0; k < program.num_uavs(); ++k) objective += program.uav(k).Objective(velocities_[k]);
  if (objective < search_.best) {
    search_.best = objective;
    result.improved = true;
    result.velocities = velocities_;
    result.objective = objective;
  }
}

void DisjunctiveBranchAndBound::Branch(const StepMiqcp& program, const OpenNode& node, const int* choices,
                                       int branch_pair, double relaxation_value) {
  // The objective is 2 tau^2-strongly convex and the relaxation's point x* minimises it over a
  // convex set that holds the node's, so every point of the node costs at least
  // f(x*) + tau^2 |x - x*|^2. A point must reach a face of each violated pair, and pairs on
  // disjoint UAVs move disjoint coordinates, so the squared distances of a matching of them
  // add up; the branching pair comes first, so each child can use its own face's distance.
  const double tau2 = program.tau() * program.tau();
  const double others = MatchedDistances(program, choices, branch_pair);
  const double branch_distance = PairDistance(program, branch_pair);
  // A child's set lies inside its parent's; the max also guards against rounding.
  const double node_bound = std::max(
      node.parent_bound, relaxation_value + kBoundSafety * tau2 * (branch_distance * branch_distance + others));
  if (Prunable(node_bound)) return;
  child_order_.clear();
  const int first = program.PairFirstFace(branch_pair);
  for (int face = first; face < first + program.PairFaceCount(branch_pair); ++face) {
    if (!program.FaceAllowed(face)) continue;
    const double distance = FaceDistance(program, branch_pair, face);
    const double child_bound =
        std::max(node_bound, relaxation_value + kBoundSafety * tau2 * (distance * distance + others));
    // Cut off without solving its relaxation.
    if (!Prunable(child_bound)) child_order_.emplace_back(child_bound, face);
  }
  std::sort(child_order_.begin(), child_order_.end());
  const int pair_count = program.num_groups();
  for (const auto& [child_bound, face] : child_order_) {
    const int slot = TakeSlot(pair_count);
    // TakeSlot may grow the arena: index it afresh.
    std::copy_n(choice_arena_.begin() + static_cast<std::ptrdiff_t>(node.choices) * pair_count, pair_count,
                choice_arena_.begin() + static_cast<std::ptrdiff_t>(slot) * pair_count);
    choice_arena_[static_cast<std::size_t>(slot) * pair_count + branch_pair] = face;
    PushOpen({child_bound, node.depth + 1, search_.sequence++, slot});
  }
}

double DisjunctiveBranchAndBound::MatchedDistances(const StepMiqcp& program, const int* choices, int branch_pair) {
  uav_used_.assign(program.num_uavs(), 0);
  auto use = [&](int k) {
    if (k >= 0) uav_used_[k] = 1;
  };
  auto used = [&](int k) { return k >= 0 && uav_used_[k] != 0; };
  use(program.PairFirstUav(branch_pair));
  use(program.PairSecondUav(branch_pair));
  matching_order_.clear();
  for (int pair = 0; pair < program.num_groups(); ++pair) {
    if (pair == branch_pair || decided_[pair] || choices[pair] >= 0) continue;
    const double distance = PairDistance(program, pair);
    if (distance > 0.0) matching_order_.emplace_back(-distance, pair);
  }
  // Greedy, farthest first.
  std::sort(matching_order_.begin(), matching_order_.end());
  double others = 0.0;
  for (const auto& [negative_distance, pair] : matching_order_) {
    const int a = program.PairFirstUav(pair), b = program.PairSecondUav(pair);
    if (used(a) || used(b)) continue;
    use(a);
    use(b);
    others += negative_distance * negative_distance;
  }
  return others;
}

void DisjunctiveBranchAndBound::FinishStatus(BranchAndBoundResult& result) const {
  double open_bound = search_.numerical_bound;
  for (const OpenNode& node : open_) open_bound = std::min(open_bound, node.parent_bound);
  if (!search_.stopped && !search_.numerical) {
    result.outcome =
        std::isfinite(search_.best) ? BranchAndBoundOutcome::kProvenOptimal : BranchAndBoundOutcome::kInfeasible;
    result.bound = search_.best;
  } else {
    if (!search_.stopped) result.outcome = BranchAndBoundOutcome::kNumerical;
    // Every point better than the incumbent lies below an open or unsolved node.
    result.bound = std::min(open_bound, search_.best);
  }
  result.qp_iterations = qp_iterations_;
}

bool DisjunctiveBranchAndBound::Later::operator()(const OpenNode& x, const OpenNode& y) const {
  if (x.parent_bound != y.parent_bound) return x.parent_bound > y.parent_bound;
  if (x.depth != y.depth) return x.depth < y.depth;
  return x.sequence > y.sequence;
}

bool DisjunctiveBranchAndBound::Prunable(double node_bound) const {
  const double best = search_.best;
  if (!std::isfinite(best)) return node_bound == kInfinity;
  return node_bound >= best - kPruneTolerance * std::max(1.0, std::abs(best));
}

int DisjunctiveBranchAndBound::TakeSlot(int pair_count) {
  if (!free_slots_.empty()) {
    const int slot = free_slots_.back();
    free_slots_.pop_back();
    return slot;
  }
  choice_arena_.resize(static_cast<std::size_t>(search_.slots + 1) * pair_count);
  return search_.slots++;
}

void DisjunctiveBranchAndBound::PushOpen(const OpenNode& node) {
  open_.push_back(node);
  std::push_heap(open_.begin(), open_.end(), Later{});
}

}  // namespace ecaso::internal
