// The "qp" method in 3D (docs/method.md, "qp in 3D"): the 2D method's convex form with one
// vertical velocity column per UAV beside its two horizontal ones.
//
// Objective: sum 1/2 |(v, vz) - (v, vz)_straight|^2, the least change from each UAV's 3D
// straight-line velocity (GreedyVelocity3). Rows, all linear in the velocities:
//  - horizontal speed and progress (Eq. 5) as in 2D: regular 64-gons inscribed in the discs;
//  - the climb limit and the floor and ceiling: two rows on the z column (VerticalLimitsOf); a
//    row is linear in vz, so the whole step keeps the band, not only its end;
//  - a pair outside its ball (|d| >= R, R = PairConstraint::required, a ball that contains the
//    pair's 3D unsafe set): one unit normal n in the cap n . d >= R and
//        n . (d + (v_a - v_b) h) >= R,
//    linear in t, so the means' whole chord over [0, h] (h >= tau) stays beyond the plane tangent
//    to the ball, hence outside it: no instant of the step comes closer than R;
//  - a pair inside it: end and midpoint rows on the normals of mu(1) and mu(1/2), and the
//    no-closing row d . (v_a - v_b) >= 0;
//  - a pair whose sides are unknown (StepGuidance::moves_as_one): it moves as one, |v_a - v_b|
//    tau <= kAsOneDrift per axis and no closing, in place of its separation rows (either form).
// Under the cylinder form (PairConstraint::cylinder, bounds R_h and R_v) a pair outside its
// cylinder keeps one coordinate over the whole chord instead, chosen per pair and step: a
// horizontal line n_h . (d_h + (v_a - v_b)_h h) >= R_h with n_h . d_h >= R_h, or a level gap
// s (d_z + (vz_a - vz_b) h) >= R_v, s the sign of d_z; both linear in t. Inside it, end and
// midpoint rows and the no-closing row on one coordinate.
// The first solve prefers passing over or under: a pair whose straight chords meet inside R takes
// the cap's normal nearest to vertical (the higher one climbs); later solves re-linearise on the
// normal through the closest point of the last answer's chord, which that answer keeps, so the
// objective never rises.
// Pads closer than a pair's R cannot both be reached: the UAV due later aims over or under its
// own pad, clear of the other's, until that one has landed (HoldOverPads). Only the objective
// changes; every row is the same.
// Keep-out rows (a prism's horizontal or vertical row, docs/method.md, "Prisms in 3D") are linear
// in (v, vz) and enter as they are; a UAV they push may retreat (Eq. 5 lifted), and one whose way
// a prism blocks at its altitude aims its climb at the guidance's climb_to.
#include "solvers/dual_active_set_qp.h"
#include "step/planners_internal.h"
#include "step/step_decomposition.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace ecaso::internal {
namespace {

using Vec3 = Eigen::Vector3d;

// As the 2D qp: faces of the inscribed speed and progress polygons.
constexpr int kFaces = 64;
const std::array<Vec2, kFaces> kFaceNormals = [] {
  std::array<Vec2, kFaces> normals;
  for (int j = 0; j < kFaces; ++j) {
    const double angle = M_PI * (2 * j + 1) / kFaces;
    normals[static_cast<std::size_t>(j)] = Vec2(std::cos(angle), std::sin(angle));
  }
  return normals;
}();
Vec2 Rotated(const Vec2& vector, const Vec2& by) {
  return Vec2(by.x() * vector.x() - by.y() * vector.y(), by.y() * vector.x() + by.x() * vector.y());
}

// Separation is asked with this much to spare, m; answers are accepted by the exact 3D check
// within kAcceptTolerance (the 2D qp's tolerances).
constexpr double kSeparationBackoff = 1e-9;
constexpr double kAcceptTolerance = 1e-6;
// A UAV this close to its target horizontally has no horizontal columns (Eq. 5 admits only 0), m.
constexpr double kAtTarget = 1e-9;
// A pair whose straight chords pass at least this much beyond R keeps the plane through their
// closest point: its straight velocities meet the row, m.
constexpr double kClearOfTheBall = 1e-2;
// A pair held where it is is asked for its distance less this, m (the 2D qp's).
constexpr double kStayWhereItIs = 1e-8;
constexpr int kMaxScpIterations = 10;
// A UAV held off a pad keeps this much beyond the pair's R from it, so that one hovering short
// of its own pad leaves the other room (the 2D landing order's margin), m.
constexpr double kHoldMargin = 1.0;
constexpr double kScpRelativeStall = 1e-4;

// Of the unit vectors n with n . d >= needed (|d| >= needed), the one nearest in angle to
// `wanted`; antiparallel or zero `wanted`: towards the vertical (or x when d is vertical).
Vec3 NearestWithinCap(const Vec3& d, double needed, const Vec3& wanted) {
  const Vec3 axis = d / d.norm();
  const double cos_cap = std::min(1.0, needed / d.norm());
  const double length = wanted.norm();
  Vec3 across = Vec3::Zero();
  if (length > 0.0) {
    const Vec3 w = wanted / length;
    if (axis.dot(w) >= cos_cap) return w;
    across = w - axis.dot(w) * axis;
  }
  if (!(across.norm() > 1e-12)) across = Vec3::UnitZ() - axis.z() * axis;
  if (!(across.norm() > 1e-12)) across = Vec3::UnitX() - axis.x() * axis;
  across.normalize();
  const double sin_cap = std::sqrt(std::max(0.0, 1.0 - cos_cap * cos_cap));
  return cos_cap * axis + sin_cap * across;
}

// NearestWithinCap in the plane: of the unit vectors n with n . d >= needed, the one nearest in
// angle to `wanted`; zero `wanted`: d's direction.
Vec2 NearestWithinCap2(const Vec2& d, double needed, const Vec2& wanted) {
  const Vec2 axis = d / d.norm();
  const double cos_cap = std::min(1.0, needed / d.norm());
  const double length = wanted.norm();
  if (!(length > 0.0)) return axis;
  const Vec2 w = wanted / length;
  if (axis.dot(w) >= cos_cap) return w;
  const double side = axis.x() * w.y() - axis.y() * w.x() < 0.0 ? -1.0 : 1.0;
  const double sin_cap = side * std::sqrt(std::max(0.0, 1.0 - cos_cap * cos_cap));
  return {cos_cap * axis.x() - sin_cap * axis.y(), sin_cap * axis.x() + cos_cap * axis.y()};
}

Vec3 Level(const Vec2& n) { return {n.x(), n.y(), 0.0}; }
Vec2 Horizontal(const Vec3& v) { return {v.x(), v.y()}; }

// The point of the chord d + w t, t in [0, h], nearest the origin.
Vec3 ClosestOnChord(const Vec3& d, const Vec3& w, double h) {
  const double speed2 = w.squaredNorm();
  const double t = speed2 > 0.0 ? std::clamp(-d.dot(w) / speed2, 0.0, h) : 0.0;
  return d + w * t;
}

class Qp3dPlanner final : public GuidedStepPlanner {
 public:
  explicit Qp3dPlanner(const PlannerSettings& settings) : settings_(settings) {}

  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) override {
    const SteadyClock::time_point deadline = DeadlineFrom(budget);
    look_ahead_ = guidance.look_ahead > 0.0 ? guidance.look_ahead : settings_.look_ahead;
    const std::size_t n = problem.uavs.size();
    StepSolution solution;
    solution.velocities.resize(n);
    solution.velocities_z.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      solution.velocities[k] = GreedyVelocity3(problem.uavs[k], problem.tau, solution.velocities_z[k]);
    decomposition_.Build(problem);
    solution.clusters = decomposition_.cluster_count();
    solution.largest_cluster = decomposition_.LargestClusterSize();
    bool first = true;
    for (int c = 0; c < decomposition_.cluster_count(); ++c) {
      decomposition_.Extract(problem, guidance, c, cluster_, cluster_guidance_);
      cluster_.three_d = true;
      cluster_.altitude = problem.altitude;
      StepSolution part = SecondsUntil(deadline) > 0.0 ? SolveCluster(cluster_, deadline) : Hover(cluster_, true, 0);
      int j = 0;
      for (const int* it = decomposition_.ClusterUavsBegin(c); it != decomposition_.ClusterUavsEnd(c); ++it, ++j) {
        solution.velocities[static_cast<std::size_t>(*it)] = part.velocities[static_cast<std::size_t>(j)];
        solution.velocities_z[static_cast<std::size_t>(*it)] = part.velocities_z[static_cast<std::size_t>(j)];
      }
      if (first || static_cast<int>(part.status) > static_cast<int>(solution.status)) solution.detail = part.detail;
      first = false;
      solution.status = WorseStatus(solution.status, part.status);
      solution.iterations += part.iterations;
      solution.wall_clock_hit = solution.wall_clock_hit || part.wall_clock_hit;
      if (part.wall_clock_hit && part.status == SolveStatus::kFallback)
        solution.clock_hovering += static_cast<int>(part.velocities.size());
    }
    solution.objective = StepObjective3(problem, solution.velocities, solution.velocities_z);
    return solution;
  }

 private:
  enum class Lean { kVertical, kLevel };
  struct Stage {
    Lean lean;
    bool step_horizon;
    bool held;
    const char* name;
  };

  StepSolution Hover(const StepProblem& problem, bool clock, int iterations) const {
    StepSolution hover = HoverSolution(problem, SolveStatus::kFallback, clock);
    hover.detail = {0, clock ? "qp: deadline" : "qp: no stage answered", "hover"};
    hover.iterations = iterations;
    return hover;
  }

  // The stages in turn, as the 2D chain: the first whose answer passes the exact check is
  // refined and taken; the last, pairs inside their ball held where they are, is met by hover.
  StepSolution SolveCluster(const StepProblem& problem, SteadyClock::time_point deadline) {
    Prepare(problem);
    static constexpr std::array<Stage, 4> kStages{{{Lean::kVertical, false, false, "look-ahead rows"},
                                                   {Lean::kLevel, false, false, "look-ahead rows, level"},
                                                   {Lean::kVertical, true, false, "step horizon"},
                                                   {Lean::kVertical, true, true, "inside pairs held"}}};
    int iterations = 0;
    for (const Stage& stage : kStages) {
      const StepProblem* rows = &problem;
      if (stage.held) {
        if (!HoldInsidePairs(problem, held_)) continue;
        rows = &held_;
      }
      SetNormals(*rows, stage);
      const QpStatus status = Solve(*rows, deadline, iterations);
      if (status == QpStatus::kDeadline) return Hover(problem, true, iterations);
      if (status != QpStatus::kOptimal || MaxViolation3(*rows, cluster_guidance_, velocities_, velocities_z_) > kAcceptTolerance)
        continue;
      StepSolution solution;
      solution.status = SolveStatus::kOptimal;
      solution.detail = {static_cast<int>(status), std::string("qp: ") + AsString(status), stage.name};
      solution.velocities = velocities_;
      solution.velocities_z = velocities_z_;
      solution.iterations = iterations;
      Relinearise(*rows, deadline, solution);
      return solution;
    }
    return Hover(problem, false, iterations);
  }

  // Columns and straight velocities of the cluster's UAVs.
  void Prepare(const StepProblem& problem) {
    const std::size_t n = problem.uavs.size();
    straight_.resize(n);
    straight_z_.resize(n);
    column_.assign(n, -1);
    column_z_.assign(n, -1);
    columns_ = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const PlanningUav& u = problem.uavs[k];
      const UavGuidance& guided = cluster_guidance_.Uav(k);
      straight_[k] = guided.turn != 0.0 ? TurnedVelocity3(u, problem.tau, guided.turn, guided.roll, straight_z_[k])
                                        : GreedyVelocity3(u, problem.tau, straight_z_[k]);
      // A stalled UAV (may_retreat) may move sideways even over its horizontal target.
      if ((u.target - u.position).norm() > kAtTarget || guided.may_retreat) column_[k] = columns_, columns_ += 2;
      column_z_[k] = columns_++;
    }
    HoldOverPads(problem);
    for (std::size_t k = 0; k < n; ++k) {
      const double climb_to = cluster_guidance_.Uav(k).climb_to;
      if (!std::isfinite(climb_to)) continue;
      const VerticalLimits limits = VerticalLimitsOf(problem, k);
      straight_z_[k] = std::clamp((climb_to - problem.uavs[k].z) / problem.tau, limits.low, limits.high);
    }
    // A vertical keep-out row that stops the straight climb or descent: the 3D straight line would
    // slow the horizontal part to arrive with it, so the UAV aims at full horizontal speed while
    // it holds its altitude at the row.
    for (const ObstacleRow& row : problem.obstacle_rows) {
      if (row.normal_z == 0.0) continue;
      const std::size_t k = static_cast<std::size_t>(row.uav);
      const PlanningUav& u = problem.uavs[k];
      const double held = row.offset * row.normal_z;  // the altitude the row holds the end at
      if (!(row.normal_z * (u.z + straight_z_[k] * problem.tau) < row.offset)) continue;
      straight_z_[k] = (held - u.z) / problem.tau;
      if (column_[k] >= 0) straight_[k] = GreedyVelocity(u, 0.0, problem.tau);
    }
    goal_.resize(columns_);
    for (std::size_t k = 0; k < n; ++k) {
      if (column_[k] >= 0) goal_.segment<2>(column_[k]) = straight_[k];
      goal_[column_z_[k]] = straight_z_[k];
    }
  }

  // The landing order in 3D. Of a pair whose pads are closer than its R plus kHoldMargin, the
  // UAV due later (straight-flight time, ties by index) is aimed at the altitude over or under its
  // own pad nearest the pad's that clears every sooner UAV's pad by that distance, inside the
  // band, while it could come that near before the sooner one lands (a step of margin, as in
  // 2D). Once that one has landed it leaves the problem, and the held UAV's pad is back.
  void HoldOverPads(const StepProblem& problem) {
    const auto due = [&](int k) {
      const PlanningUav& u = problem.uavs[static_cast<std::size_t>(k)];
      return std::max((u.target - u.position).norm() / u.v_max, std::abs(u.target_z - u.z) / u.v_max_vertical);
    };
    const auto pad = [&](int k) {
      const PlanningUav& u = problem.uavs[static_cast<std::size_t>(k)];
      return Vec3(u.target.x(), u.target.y(), u.target_z);
    };
    held_by_.clear();
    for (const PairConstraint& pair : problem.pairs) {
      if (pair.cylinder) {
        HoldOverPadCylinder(problem, pair, due, pad);
        continue;
      }
      const double hold = pair.required + kHoldMargin;
      if (!((pad(pair.a) - pad(pair.b)).norm() < hold)) continue;
      const bool a_first = std::make_pair(due(pair.a), pair.a) < std::make_pair(due(pair.b), pair.b);
      const int first = a_first ? pair.a : pair.b, second = a_first ? pair.b : pair.a;
      const PlanningUav& u = problem.uavs[static_cast<std::size_t>(second)];
      const double near = (Vec3(u.position.x(), u.position.y(), u.z) - pad(first)).norm() - hold;
      if (std::max(0.0, near) / u.v_max > due(first) + problem.tau) continue;
      held_by_.push_back({second, first, hold});
    }
    std::stable_sort(held_by_.begin(), held_by_.end(), [](const Holder& x, const Holder& y) { return x.held < y.held; });
    for (std::size_t i = 0; i < held_by_.size();) {
      const int k = held_by_[i].held;
      std::size_t end = i;
      while (end < held_by_.size() && held_by_[end].held == k) ++end;
      const PlanningUav& u = problem.uavs[static_cast<std::size_t>(k)];
      const auto clear = [&](double z) {
        if (z < problem.altitude.min || z > problem.altitude.max) return false;
        for (std::size_t j = i; j < end; ++j) {
          const Holder& other = held_by_[j];
          const Vec3 offset = Vec3(u.target.x(), u.target.y(), z) - pad(other.first);
          const bool near = other.hold_vertical > 0.0
                                ? Horizontal(offset).norm() < other.hold && std::abs(offset.z()) < other.hold_vertical
                                : offset.norm() < other.hold;
          if (near) return false;
        }
        return true;
      };
      // The altitudes nearest the pad's that clear one sooner pad exactly, the first clear of all.
      double best = u.target_z, nearest = std::numeric_limits<double>::infinity();
      for (std::size_t j = i; j < end && !clear(u.target_z); ++j) {
        const Vec3 other = pad(held_by_[j].first);
        const double across = (u.target - Vec2(other.x(), other.y())).norm();
        const double rise = held_by_[j].hold_vertical > 0.0
                                ? held_by_[j].hold_vertical * (1.0 + 1e-9)
                                : std::sqrt(std::max(0.0, held_by_[j].hold * held_by_[j].hold - across * across)) * (1.0 + 1e-9);
        for (const double z : {other.z() + rise, other.z() - rise})
          if (std::abs(z - u.target_z) < nearest && clear(z)) nearest = std::abs(z - u.target_z), best = z;
      }
      // Held where no altitude clears (a crowd of pads, or the band too thin): the pad stays.
      if (best != u.target_z) {
        PlanningUav over = u;
        over.target_z = best;
        straight_[static_cast<std::size_t>(k)] = GreedyVelocity3(over, problem.tau, straight_z_[static_cast<std::size_t>(k)]);
      }
      i = end;
    }
  }

  // HoldOverPads for a pair under the cylinder form: pads within both bounds plus the margin.
  template <class Due, class Pad>
  void HoldOverPadCylinder(const StepProblem& problem, const PairConstraint& pair, const Due& due, const Pad& pad) {
    const double hold = pair.required + kHoldMargin, hold_vertical = pair.required_vertical + kHoldMargin;
    const Vec3 pads = pad(pair.a) - pad(pair.b);
    if (!(Horizontal(pads).norm() < hold && std::abs(pads.z()) < hold_vertical)) return;
    const bool a_first = std::make_pair(due(pair.a), pair.a) < std::make_pair(due(pair.b), pair.b);
    const int first = a_first ? pair.a : pair.b, second = a_first ? pair.b : pair.a;
    const PlanningUav& u = problem.uavs[static_cast<std::size_t>(second)];
    const Vec3 to = Vec3(u.position.x(), u.position.y(), u.z) - pad(first);
    const double reach = std::max(std::max(0.0, Horizontal(to).norm() - hold) / u.v_max,
                                  std::max(0.0, std::abs(to.z()) - hold_vertical) / u.v_max_vertical);
    if (reach > due(first) + problem.tau) return;
    held_by_.push_back({second, first, hold, hold_vertical});
  }

  // Pairs inside their ball asked only to stay where they are; false when there is none.
  bool HoldInsidePairs(const StepProblem& problem, StepProblem& held) const {
    held = problem;
    bool any = false;
    for (std::size_t i = 0; i < held.pairs.size(); ++i) {
      PairConstraint& pair = held.pairs[i];
      if (cluster_guidance_.MovesAsOne(i)) continue;
      if (pair.cylinder) {
        const Vec3 d = Offset(problem, pair);
        const double h = Horizontal(d).norm(), z = std::abs(d.z());
        if (h >= pair.required || z >= pair.required_vertical) continue;
        pair.required = std::max(0.0, h - kStayWhereItIs);
        pair.required_vertical = std::max(0.0, z - kStayWhereItIs);
        any = true;
        continue;
      }
      const double distance = Offset(problem, pair).norm();
      if (distance >= pair.required) continue;
      pair.required = std::max(0.0, distance - kStayWhereItIs);
      any = true;
    }
    return any;
  }

  static Vec3 Offset(const StepProblem& problem, const PairConstraint& pair) {
    const PlanningUav& a = problem.uavs[pair.a];
    const PlanningUav& b = problem.uavs[pair.b];
    return {a.position.x() - b.position.x(), a.position.y() - b.position.y(), a.z - b.z};
  }
  Vec3 Velocity(const std::vector<Vec2>& v, const std::vector<double>& vz, int k) const {
    return {v[static_cast<std::size_t>(k)].x(), v[static_cast<std::size_t>(k)].y(), vz[static_cast<std::size_t>(k)]};
  }

  // How far ahead an outside pair's row looks, s: as the 2D qp, never past the sooner of the two
  // arrivals, never less than the step.
  double HorizonOf(const StepProblem& problem, const PairConstraint& pair, double separation) const {
    return HorizonNear(problem, pair, separation < pair.required + kClearOfTheBall);
  }
  double HorizonNear(const StepProblem& problem, const PairConstraint& pair, bool near) const {
    if (look_ahead_ <= problem.tau || near) return problem.tau;
    auto arrival = [](const PlanningUav& u) {
      return std::max((u.target - u.position).norm() / u.v_max, std::abs(u.target_z - u.z) / u.v_max_vertical);
    };
    return std::clamp(std::min(arrival(problem.uavs[pair.a]), arrival(problem.uavs[pair.b])), problem.tau, look_ahead_);
  }

  // The offset at which the relative line d + w t passes the origin (d itself for a pair that
  // is not closing): a plane through it on its own normal is kept at every t, without slowing.
  static Vec3 PassingOffset(const Vec3& d, const Vec3& w) {
    const double closing = d.dot(w);
    if (!(closing < 0.0)) return d;
    return d - w * (closing / w.squaredNorm());
  }

  // The first normals of a stage (see the top of the file).
  void SetNormals(const StepProblem& problem, const Stage& stage) {
    const std::size_t m = problem.pairs.size();
    end_.resize(m);
    mid_.resize(m);
    horizon_.resize(m);
    outside_.resize(m);
    kind_.assign(m, Kind::kBall);
    for (std::size_t i = 0; i < m; ++i) {
      const PairConstraint& pair = problem.pairs[i];
      const Vec3 d = Offset(problem, pair);
      if (pair.cylinder && !cluster_guidance_.MovesAsOne(i)) {
        SetCylinderNormals(problem, stage, i, d);
        continue;
      }
      const double separation = d.norm();
      const double required = pair.required;
      outside_[i] = separation >= required && separation > 0.0 && !cluster_guidance_.MovesAsOne(i);
      horizon_[i] = stage.step_horizon ? problem.tau : HorizonOf(problem, pair, separation);
      if (!outside_[i]) {
        end_[i] = mid_[i] = separation > 0.0 ? Vec3(d / separation) : Vec3::UnitZ();
        continue;
      }
      const Vec3 w = Velocity(straight_, straight_z_, pair.a) - Velocity(straight_, straight_z_, pair.b);
      const Vec3 passing = PassingOffset(d, w);
      Vec3 wanted = passing;
      if (passing.norm() < required + kClearOfTheBall && w.norm() > 0.0) {
        // The straight lines meet: lean the pass across the relative motion, over and under
        // (the higher one climbs) or level (on the side it passes already, else the right).
        const Vec3 along = w / w.norm();
        Vec3 across = stage.lean == Lean::kVertical ? Vec3(Vec3::UnitZ() - along.z() * along) : Vec3::UnitZ().cross(along);
        if (!(across.norm() > 1e-6)) across = Vec3::UnitZ().cross(along);
        if (!(across.norm() > 1e-6)) across = Vec3::UnitX() - along.x() * along;
        across.normalize();
        const double side = passing.dot(across) != 0.0 ? std::copysign(1.0, passing.dot(across))
                                                        : (d.dot(across) < 0.0 ? -1.0 : 1.0);
        wanted = passing + side * required * across;
      }
      end_[i] = mid_[i] = NearestWithinCap(d, required + kSeparationBackoff, wanted);
    }
  }

  // A cylinder pair's row and normals (see the top of the file). Outside: of the coordinates it
  // keeps now, the one whose straight velocities fall shorter of its row per second of horizon
  // (the vertical on a tie; the level stage the horizontal). Inside: the coordinate that clears
  // its bound sooner at both UAVs' limits (the level stage the horizontal).
  void SetCylinderNormals(const StepProblem& problem, const Stage& stage, std::size_t i, const Vec3& d) {
    const PairConstraint& pair = problem.pairs[i];
    const PlanningUav& a = problem.uavs[static_cast<std::size_t>(pair.a)];
    const PlanningUav& b = problem.uavs[static_cast<std::size_t>(pair.b)];
    const Vec2 dh = Horizontal(d);
    const double h = dh.norm(), z = std::abs(d.z());
    const double side_z = d.z() < 0.0 ? -1.0 : 1.0;
    const bool out_h = h > 0.0 && h >= pair.required, out_v = z > 0.0 && z >= pair.required_vertical;
    outside_[i] = out_h || out_v;
    if (!outside_[i]) {
      horizon_[i] = problem.tau;
      const double to_h = (pair.required - h) / (a.v_max + b.v_max);
      const double to_v = (pair.required_vertical - z) / (a.v_max_vertical + b.v_max_vertical);
      const bool level = h > 0.0 && (stage.lean == Lean::kLevel || to_h < to_v);
      kind_[i] = level ? Kind::kHorizontal : Kind::kVertical;
      end_[i] = mid_[i] = level ? Level(dh / h) : Vec3(0.0, 0.0, side_z);
      return;
    }
    const Vec3 w = Velocity(straight_, straight_z_, pair.a) - Velocity(straight_, straight_z_, pair.b);
    const Vec2 wh = Horizontal(w);
    double short_h = INFINITY, short_v = INFINITY, horizon_h = problem.tau, horizon_v = problem.tau;
    Vec2 n_h = Vec2::UnitX();
    if (out_h) {
      if (!stage.step_horizon) horizon_h = HorizonNear(problem, pair, h < pair.required + kClearOfTheBall);
      const double needed = pair.required + kSeparationBackoff;
      const double closing = dh.dot(wh);
      const Vec2 passing = closing < 0.0 ? Vec2(dh - wh * (closing / wh.squaredNorm())) : dh;
      Vec2 wanted = passing;
      if (passing.norm() < pair.required + kClearOfTheBall && wh.norm() > 0.0) {
        // The straight lines meet in the plane: lean the pass across the relative motion.
        const Vec2 across = Vec2(-wh.y(), wh.x()) / wh.norm();
        const double side = passing.dot(across) != 0.0 ? std::copysign(1.0, passing.dot(across)) : (dh.dot(across) < 0.0 ? -1.0 : 1.0);
        wanted = passing + side * pair.required * across;
      }
      n_h = NearestWithinCap2(dh, needed, wanted);
      short_h = std::max(0.0, needed - n_h.dot(dh + wh * horizon_h)) / horizon_h;
    }
    if (out_v) {
      if (!stage.step_horizon) horizon_v = HorizonNear(problem, pair, z < pair.required_vertical + kClearOfTheBall);
      short_v = std::max(0.0, pair.required_vertical + kSeparationBackoff - side_z * (d.z() + w.z() * horizon_v)) / horizon_v;
    }
    const bool vertical = !out_h || (out_v && stage.lean == Lean::kVertical && short_v <= short_h);
    kind_[i] = vertical ? Kind::kVertical : Kind::kHorizontal;
    horizon_[i] = vertical ? horizon_v : horizon_h;
    end_[i] = mid_[i] = vertical ? Vec3(0.0, 0.0, side_z) : Level(n_h);
  }

  // UpdateNormals for a cylinder pair: its coordinate stays; a horizontal row's normal moves as
  // the ball's does, in the plane; a level gap has no normal to move.
  void UpdateCylinderNormals(const StepProblem& problem, std::size_t i, const Vec3& d, const Vec3& w) {
    if (kind_[i] != Kind::kHorizontal) return;
    const PairConstraint& pair = problem.pairs[i];
    const Vec2 dh = Horizontal(d), wh = Horizontal(w);
    if (!outside_[i]) {
      const Vec2 end = dh + wh * problem.tau, mid = dh + wh * (problem.tau / 2.0);
      if (end.norm() > 0.0) end_[i] = Level(end / end.norm());
      if (mid.norm() > 0.0) mid_[i] = Level(mid / mid.norm());
      return;
    }
    const double needed = pair.required + kSeparationBackoff;
    const Vec2 ahead = dh + wh * horizon_[i];
    const double closing = dh.dot(wh);
    const Vec2 passing = closing < 0.0 ? Vec2(dh - wh * (closing / wh.squaredNorm())) : dh;
    const double speed2 = wh.squaredNorm();
    const Vec2 nearest = dh + wh * (speed2 > 0.0 ? std::clamp(-closing / speed2, 0.0, horizon_[i]) : 0.0);
    const auto keeps = [&](const Vec2& n) { return n.dot(ahead) >= needed && n.dot(dh) >= needed * (1.0 - 1e-12); };
    for (const Vec2& candidate : {Vec2(passing / std::max(passing.norm(), 1e-300)), NearestWithinCap2(dh, needed, passing),
                                  NearestWithinCap2(dh, needed, nearest)}) {
      if (!keeps(candidate)) continue;
      end_[i] = mid_[i] = Level(candidate);
      break;
    }
  }

  // New normals at an accepted answer, each kept by it (so the objective cannot rise): an
  // outside pair's first of the plane through the answer's passing offset, the cap's normal
  // nearest it, and the cap's normal nearest the closest point of its chord over [0, h], that
  // keeps the whole chord; an inside pair's along mu(1) and mu(1/2).
  void UpdateNormals(const StepProblem& problem, const std::vector<Vec2>& v, const std::vector<double>& vz) {
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      const PairConstraint& pair = problem.pairs[i];
      if (cluster_guidance_.MovesAsOne(i)) continue;
      const Vec3 d = Offset(problem, pair);
      const Vec3 w = Velocity(v, vz, pair.a) - Velocity(v, vz, pair.b);
      if (pair.cylinder) {
        UpdateCylinderNormals(problem, i, d, w);
        continue;
      }
      if (!outside_[i]) {
        const Vec3 end = d + w * problem.tau, mid = d + w * (problem.tau / 2.0);
        if (end.norm() > 0.0) end_[i] = end / end.norm();
        if (mid.norm() > 0.0) mid_[i] = mid / mid.norm();
        continue;
      }
      const double needed = pair.required + kSeparationBackoff;
      const Vec3 ahead = d + w * horizon_[i];
      const Vec3 passing = PassingOffset(d, w);
      const auto keeps = [&](const Vec3& n) { return n.dot(ahead) >= needed && n.dot(d) >= needed * (1.0 - 1e-12); };
      for (const Vec3& candidate : {Vec3(passing / std::max(passing.norm(), 1e-300)), NearestWithinCap(d, needed, passing),
                                    NearestWithinCap(d, needed, ClosestOnChord(d, w, horizon_[i]))}) {
        if (!keeps(candidate)) continue;
        end_[i] = mid_[i] = candidate;
        break;
      }
    }
  }

  // a . (v_a - v_b, vz_a - vz_b) >= rhs on the pair's columns.
  void PushPairRow(const PairConstraint& pair, const Vec3& a, double rhs) {
    QpRow row;
    if (column_[pair.a] >= 0) row.Add(column_[pair.a], a.x()), row.Add(column_[pair.a] + 1, a.y());
    row.Add(column_z_[pair.a], a.z());
    if (column_[pair.b] >= 0) row.Add(column_[pair.b], -a.x()), row.Add(column_[pair.b] + 1, -a.y());
    row.Add(column_z_[pair.b], -a.z());
    row.rhs = rhs;
    rows_.push_back(row);
  }

  void BuildRows(const StepProblem& problem) {
    rows_.clear();
    groups_.clear();
    const double tau = problem.tau;
    const double apothem = std::cos(M_PI / kFaces);
    for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
      const PlanningUav& u = problem.uavs[k];
      if (column_[k] >= 0) {
        const Vec2 to_target = u.target - u.position;
        const Vec2 heading = to_target.norm() > kAtTarget ? Vec2(to_target.normalized()) : Vec2(Vec2::UnitX());
        // Speed: the 64-gon inscribed in |v| <= v_max with a vertex on the heading.
        QpRowGroup speed;
        speed.first = static_cast<int>(rows_.size());
        speed.count = kFaces;
        speed.column = column_[k];
        speed.inner_radius = u.v_max * apothem;
        speed.faces = kFaces;
        speed.frame = heading;
        for (const Vec2& face : kFaceNormals) {
          const Vec2 normal = Rotated(face, heading);
          QpRow row;
          row.Add(column_[k], -normal.x());
          row.Add(column_[k] + 1, -normal.y());
          row.rhs = -speed.inner_radius;
          rows_.push_back(row);
        }
        groups_.push_back(speed);
        // Progress (Eq. 5): inscribed in |v - g| <= |g|, g = (T - p) / tau, with a vertex at 0;
        // lifted for a stalled UAV (the stall rule) and for one its keep-out rows push away.
        if (!cluster_guidance_.Uav(k).may_retreat) {
          const Vec2 centre = (u.target - u.position) / tau;
          QpRowGroup progress;
          progress.first = static_cast<int>(rows_.size());
          progress.count = kFaces;
          progress.column = column_[k];
          progress.centre = centre;
          progress.inner_radius = centre.norm() * apothem;
          progress.faces = kFaces;
          progress.frame = -heading;
          for (const Vec2& face : kFaceNormals) {
            const Vec2 normal = Rotated(face, -heading);
            QpRow row;
            row.Add(column_[k], -normal.x());
            row.Add(column_[k] + 1, -normal.y());
            row.rhs = -progress.inner_radius - normal.dot(centre);
            rows_.push_back(row);
          }
          groups_.push_back(progress);
        }
      }
      const VerticalLimits limits = VerticalLimitsOf(problem, k);
      QpRow low, high;
      low.Add(column_z_[k], 1.0);
      low.rhs = limits.low;
      high.Add(column_z_[k], -1.0);
      high.rhs = -limits.high;
      rows_.push_back(low);
      rows_.push_back(high);
    }
    // Keep-out rows: normal . (p + v tau) + normal_z (z + vz tau) >= offset.
    for (const ObstacleRow& keep_out : problem.obstacle_rows) {
      const std::size_t k = static_cast<std::size_t>(keep_out.uav);
      const PlanningUav& u = problem.uavs[k];
      QpRow row;
      if (column_[k] >= 0 && keep_out.normal != Vec2::Zero())
        row.Add(column_[k], keep_out.normal.x() * tau), row.Add(column_[k] + 1, keep_out.normal.y() * tau);
      if (keep_out.normal_z != 0.0) row.Add(column_z_[k], keep_out.normal_z * tau);
      row.rhs = keep_out.offset - keep_out.normal.dot(u.position) - keep_out.normal_z * u.z;
      // A horizontal row of a UAV without horizontal columns binds nothing it can choose; the
      // exact check still sees it.
      if (row.count > 0) rows_.push_back(row);
    }
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      const PairConstraint& pair = problem.pairs[i];
      const Vec3 d = Offset(problem, pair);
      if (cluster_guidance_.MovesAsOne(i)) {
        // Sides unknown: +-(v_a - v_b) . e <= kAsOneDrift / tau on each axis and no closing of
        // the estimates, in place of the separation rows; hover meets them.
        const bool level = column_[pair.a] >= 0 || column_[pair.b] >= 0;
        for (const Vec3& axis : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ())})
          for (const double sign : {1.0, -1.0})
            if (level || axis.z() != 0.0) PushPairRow(pair, sign * axis, -kAsOneDrift / tau);
        if (d.norm() > 0.0) PushPairRow(pair, d / d.norm(), 0.0);
        continue;
      }
      if (pair.cylinder) {
        PushCylinderRows(problem, i, d);
        continue;
      }
      const double needed = pair.required + kSeparationBackoff;
      if (outside_[i]) {
        PushPairRow(pair, end_[i], (needed - end_[i].dot(d)) / horizon_[i]);
        continue;
      }
      PushPairRow(pair, end_[i], (needed - end_[i].dot(d)) / tau);
      if (problem.midpoint_checks) PushPairRow(pair, mid_[i], (needed - mid_[i].dot(d)) / (tau / 2.0));
      if (d.norm() > 0.0) PushPairRow(pair, d / d.norm(), 0.0);
    }
  }

  // A cylinder pair's rows on its coordinate: n is (n_h, 0) or (0, 0, s), so n . d is that
  // coordinate's offset along it.
  void PushCylinderRows(const StepProblem& problem, std::size_t i, const Vec3& d) {
    const PairConstraint& pair = problem.pairs[i];
    const bool vertical = kind_[i] == Kind::kVertical;
    const double needed = (vertical ? pair.required_vertical : pair.required) + kSeparationBackoff;
    if (outside_[i]) {
      PushPairRow(pair, end_[i], (needed - end_[i].dot(d)) / horizon_[i]);
      return;
    }
    const double tau = problem.tau;
    PushPairRow(pair, end_[i], (needed - end_[i].dot(d)) / tau);
    if (problem.midpoint_checks) PushPairRow(pair, mid_[i], (needed - mid_[i].dot(d)) / (tau / 2.0));
    const Vec3 along = vertical ? Vec3(0.0, 0.0, d.z()) : Level(Horizontal(d));
    if (along.norm() > 0.0) PushPairRow(pair, along / along.norm(), 0.0);
  }

  QpStatus Solve(const StepProblem& problem, SteadyClock::time_point deadline, int& iterations) {
    BuildRows(problem);
    const int budget = 50 * (static_cast<int>(rows_.size()) + columns_) + 100;
    const QpStatus status = qp_.Solve(goal_, rows_, groups_, budget, deadline, x_);
    iterations += qp_.iterations();
    velocities_.assign(problem.uavs.size(), Vec2::Zero());
    velocities_z_.assign(problem.uavs.size(), 0.0);
    if (status != QpStatus::kOptimal) return status;
    for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
      if (column_[k] >= 0) velocities_[k] = x_.segment<2>(column_[k]);
      velocities_z_[k] = x_[column_z_[k]];
    }
    return status;
  }

  double VelocityChange(const std::vector<Vec2>& v, const std::vector<double>& vz) const {
    double sum = 0.0;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const double dz = vz[k] - straight_z_[k];
      sum += 0.5 * ((v[k] - straight_[k]).squaredNorm() + dz * dz);
    }
    return sum;
  }

  void Relinearise(const StepProblem& problem, SteadyClock::time_point deadline, StepSolution& solution) {
    double accepted = VelocityChange(solution.velocities, solution.velocities_z);
    for (int iteration = 0; iteration < kMaxScpIterations; ++iteration) {
      UpdateNormals(problem, solution.velocities, solution.velocities_z);
      const QpStatus status = Solve(problem, deadline, solution.iterations);
      if (status == QpStatus::kDeadline) {
        solution.status = SolveStatus::kBudgetReached;
        solution.wall_clock_hit = true;
        break;
      }
      if (status != QpStatus::kOptimal || MaxViolation3(problem, cluster_guidance_, velocities_, velocities_z_) > kAcceptTolerance)
        break;
      const double objective = VelocityChange(velocities_, velocities_z_);
      if (!(objective < accepted)) break;
      const double improvement = accepted - objective;
      accepted = objective;
      solution.velocities = velocities_;
      solution.velocities_z = velocities_z_;
      if (improvement <= kScpRelativeStall * objective) break;
    }
  }

  PlannerSettings settings_;
  double look_ahead_ = 0.0;
  StepDecomposition decomposition_;
  StepProblem cluster_;
  StepGuidance cluster_guidance_;
  StepProblem held_;
  DualActiveSetQp qp_;
  std::vector<QpRow> rows_;
  std::vector<QpRowGroup> groups_;
  std::vector<Vec2> straight_;
  std::vector<double> straight_z_;
  std::vector<int> column_;    // per UAV: its first horizontal column, -1 at its target
  std::vector<int> column_z_;  // per UAV: its vertical column
  int columns_ = 0;
  Eigen::VectorXd goal_;
  Eigen::VectorXd x_;
  std::vector<Vec3> end_;  // per pair: the normal of its end (or only) row
  std::vector<Vec3> mid_;
  std::vector<double> horizon_;
  std::vector<char> outside_;
  enum class Kind { kBall, kHorizontal, kVertical };
  std::vector<Kind> kind_;  // per pair: the ball's rows, or the cylinder coordinate it keeps
  struct Holder {
    int held = 0;   // the UAV due later
    int first = 0;  // the UAV due sooner, whose pad it keeps clear of
    double hold = 0.0;           // the ball's radius, or the cylinder's horizontal bound, plus the margin
    double hold_vertical = 0.0;  // the cylinder's vertical bound plus the margin; 0: a ball
  };
  std::vector<Holder> held_by_;
  std::vector<Vec2> velocities_;  // the last solve's answer
  std::vector<double> velocities_z_;
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeQp3dPlanner(const PlannerSettings& settings) {
  return std::make_unique<Qp3dPlanner>(settings);
}

}  // namespace ecaso::internal
