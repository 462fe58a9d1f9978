#include "step/planners_internal.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace ecaso {

double StepObjective(const StepProblem& problem, const std::vector<Vec2>& velocities) {
  double total = 0.0;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const PlanningUav& u = problem.uavs[k];
    total += (u.position + velocities[k] * problem.tau - u.target).squaredNorm();
  }
  return total;
}

double MaxViolation(const StepProblem& problem, const std::vector<Vec2>& velocities) {
  return internal::MaxViolation(problem, internal::kNoGuidance, velocities);
}

double MaxViolation(const StepProblem& problem, const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z) {
  return internal::MaxViolation3(problem, velocities, velocities_z);
}

std::unique_ptr<StepPlanner> MakeStepPlanner(const PlannerSettings& settings) {
  return internal::MakeGuidedStepPlanner(settings);
}

namespace internal {

namespace {

// qp plans a 3D step with its own planner (the vertical columns and the ball's planes); a 2D
// step runs exactly the planner it always ran.
class ByDimensionPlanner final : public GuidedStepPlanner {
 public:
  ByDimensionPlanner(std::unique_ptr<GuidedStepPlanner> planar, std::unique_ptr<GuidedStepPlanner> spatial)
      : planar_(std::move(planar)), spatial_(std::move(spatial)) {}
  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) override {
    return problem.three_d ? spatial_->SolveGuided(problem, guidance, budget) : planar_->SolveGuided(problem, guidance, budget);
  }

 private:
  std::unique_ptr<GuidedStepPlanner> planar_;
  std::unique_ptr<GuidedStepPlanner> spatial_;
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeGuidedStepPlanner(const PlannerSettings& settings) {
  if (settings.method == PlannerMethod::kNone) return MakeStraightLinePlanner();
  if (settings.method == PlannerMethod::kQp)
    return std::make_unique<ByDimensionPlanner>(MakeDecomposingPlanner(MakeClusterPlanner(settings)),
                                                MakeQp3dPlanner(settings));
  return MakeDecomposingPlanner(MakeClusterPlanner(settings));
}

std::unique_ptr<GuidedStepPlanner> MakeClusterPlanner(const PlannerSettings& settings) {
  switch (settings.method) {
    case PlannerMethod::kMiqp: return MakeMiqpPlanner(settings);
    case PlannerMethod::kNone: return MakeStraightLinePlanner();
    case PlannerMethod::kQp: return MakeQpPlanner(settings);
    case PlannerMethod::kNlp:
    case PlannerMethod::kLinearized:
    case PlannerMethod::kFixedMargin: return MakeIpoptPlanner(settings);
  }
  return MakeStraightLinePlanner();
}

SteadyClock::time_point DeadlineFrom(const SolveBudget& budget) {
  const double seconds = std::clamp(budget.wall_clock_seconds, -1.0, 1e6);
  return SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(seconds));
}

double SecondsUntil(SteadyClock::time_point deadline) {
  return std::chrono::duration<double>(deadline - SteadyClock::now()).count();
}

StepSolution HoverSolution(const StepProblem& problem, SolveStatus status, bool wall_clock_hit) {
  StepSolution solution;
  solution.status = status;
  solution.wall_clock_hit = wall_clock_hit;
  solution.velocities.assign(problem.uavs.size(), Vec2::Zero());
  if (problem.three_d) {
    solution.velocities_z.assign(problem.uavs.size(), 0.0);
    solution.objective = StepObjective3(problem, solution.velocities, solution.velocities_z);
    return solution;
  }
  solution.objective = StepObjective(problem, solution.velocities);
  return solution;
}

VerticalLimits VerticalLimitsOf(const StepProblem& problem, std::size_t k) {
  const PlanningUav& u = problem.uavs[k];
  const double floor = std::min(problem.altitude.min, u.z);
  const double ceiling = std::max(problem.altitude.max, u.z);
  return {std::max(-u.v_max_vertical, (floor - u.z) / problem.tau), std::min(u.v_max_vertical, (ceiling - u.z) / problem.tau)};
}

Eigen::Vector3d RelativeMean3At(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities,
                                const std::vector<double>& velocities_z, double fraction) {
  const PlanningUav& a = problem.uavs[pair.a];
  const PlanningUav& b = problem.uavs[pair.b];
  const double t = fraction * problem.tau;
  const Vec2 h = (a.position - b.position) + (velocities[pair.a] - velocities[pair.b]) * t;
  return {h.x(), h.y(), (a.z - b.z) + (velocities_z[pair.a] - velocities_z[pair.b]) * t};
}

double UavMotionViolation3(const StepProblem& problem, const StepGuidance& guidance, std::size_t k, const Vec2& velocity,
                           double velocity_z) {
  const VerticalLimits limits = VerticalLimitsOf(problem, k);
  return std::max({UavMotionViolation(problem, guidance, k, velocity), limits.low - velocity_z, velocity_z - limits.high});
}

double ObstacleRowViolation3(const StepProblem& problem, std::size_t i, const Vec2& velocity, double velocity_z) {
  const ObstacleRow& row = problem.obstacle_rows[i];
  const PlanningUav& u = problem.uavs[static_cast<std::size_t>(row.uav)];
  return row.offset - row.normal.dot(u.position + velocity * problem.tau) - row.normal_z * (u.z + velocity_z * problem.tau);
}

namespace {

// The cylinder form: a pair that starts outside its cylinder keeps one coordinate over the whole
// chord (its least horizontal distance at least R_h, or its least |dz| at least R_v); one inside it
// ends and passes its midpoint beyond one bound without closing in that coordinate.
double CylinderViolation(const StepProblem& problem, const PairConstraint& pair, const Eigen::Vector3d& d,
                         const Eigen::Vector3d& drift) {
  const Vec2 dh(d.x(), d.y()), wh(drift.x(), drift.y());
  const double h = dh.norm(), z = std::abs(d.z());
  if ((h > 0.0 && h >= pair.required) || (z > 0.0 && z >= pair.required_vertical)) {
    const double speed2 = wh.squaredNorm();
    const double t = speed2 > 0.0 ? std::clamp(-dh.dot(wh) / speed2, 0.0, 1.0) : 0.0;
    const double end_z = d.z() + drift.z();
    const double least_z = d.z() * end_z <= 0.0 ? 0.0 : std::min(z, std::abs(end_z));
    return std::min(pair.required - (dh + wh * t).norm(), pair.required_vertical - least_z);
  }
  double horizontal = std::max(pair.required - (dh + wh).norm(), h > 0.0 ? -dh.dot(wh) / h : 0.0);
  double vertical = std::max(pair.required_vertical - std::abs(d.z() + drift.z()), z > 0.0 ? -std::copysign(1.0, d.z()) * drift.z() : 0.0);
  if (problem.midpoint_checks) {
    horizontal = std::max(horizontal, pair.required - (dh + wh * 0.5).norm());
    vertical = std::max(vertical, pair.required_vertical - std::abs(d.z() + drift.z() * 0.5));
  }
  return std::min(horizontal, vertical);
}

}  // namespace

double PairViolation3(const StepProblem& problem, const StepGuidance& guidance, std::size_t i,
                      const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z) {
  const PairConstraint& pair = problem.pairs[i];
  const Eigen::Vector3d d = RelativeMean3At(problem, pair, velocities, velocities_z, 0.0);
  const Eigen::Vector3d end = RelativeMean3At(problem, pair, velocities, velocities_z, 1.0);
  const Eigen::Vector3d drift = end - d;
  if (guidance.MovesAsOne(i))
    return std::max(drift.cwiseAbs().maxCoeff() - kAsOneDrift, d.norm() > 0.0 ? -d.dot(drift) / d.norm() : 0.0);
  if (pair.cylinder) return CylinderViolation(problem, pair, d, drift);
  if (d.norm() >= pair.required) {
    const double speed2 = drift.squaredNorm();
    const double t = speed2 > 0.0 ? std::clamp(-d.dot(drift) / speed2, 0.0, 1.0) : 0.0;
    return pair.required - (d + drift * t).norm();
  }
  double worst = std::max(pair.required - end.norm(), d.norm() > 0.0 ? -d.dot(drift) / d.norm() : 0.0);
  if (problem.midpoint_checks)
    worst = std::max(worst, pair.required - RelativeMean3At(problem, pair, velocities, velocities_z, 0.5).norm());
  return worst;
}

double MaxViolation3(const StepProblem& problem, const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z) {
  return MaxViolation3(problem, kNoGuidance, velocities, velocities_z);
}

double MaxViolation3(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities,
                     const std::vector<double>& velocities_z) {
  if (velocities.size() != problem.uavs.size() || velocities_z.size() != problem.uavs.size()) return INFINITY;
  double worst = -INFINITY;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    if (!velocities[k].allFinite() || !std::isfinite(velocities_z[k])) return INFINITY;
    worst = std::max(worst, UavMotionViolation3(problem, guidance, k, velocities[k], velocities_z[k]));
  }
  for (std::size_t i = 0; i < problem.pairs.size(); ++i) worst = std::max(worst, PairViolation3(problem, guidance, i, velocities, velocities_z));
  for (std::size_t i = 0; i < problem.obstacle_rows.size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(problem.obstacle_rows[i].uav);
    worst = std::max(worst, ObstacleRowViolation3(problem, i, velocities[k], velocities_z[k]));
  }
  return worst;
}

double StepObjective3(const StepProblem& problem, const std::vector<Vec2>& velocities, const std::vector<double>& velocities_z) {
  double total = 0.0;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const PlanningUav& u = problem.uavs[k];
    const double dz = u.z + velocities_z[k] * problem.tau - u.target_z;
    total += (u.position + velocities[k] * problem.tau - u.target).squaredNorm() + dz * dz;
  }
  return total;
}

SolveStatus WorseStatus(SolveStatus a, SolveStatus b) {
  return static_cast<int>(a) >= static_cast<int>(b) ? a : b;
}

Vec2 GreedyVelocity(const PlanningUav& uav, double turn, double tau) {
  const Vec2 to_target = uav.target - uav.position;
  const double distance = to_target.norm();
  if (distance <= 0.0) return Vec2::Zero();
  if (turn == 0.0) return to_target * (std::min(uav.v_max, distance / tau) / distance);
  // Turned by theta, a step of length L ends sqrt(r^2 - 2 r L cos(theta) + L^2) from the target:
  // closer only while L < 2 r cos(theta). L <= r cos(theta) keeps a free UAV spiralling in (to
  // r sin(theta)) instead of circling its target.
  const double c = std::cos(turn), s = std::sin(turn);
  const Vec2 straight = to_target * (std::min(uav.v_max, distance * c / tau) / distance);
  return {c * straight.x() - s * straight.y(), s * straight.x() + c * straight.y()};
}

Vec2 GreedyVelocity3(const PlanningUav& uav, double tau, double& velocity_z) {
  const Vec2 to_target = uav.target - uav.position;
  const double distance = to_target.norm();
  const double climb = uav.target_z - uav.z;
  if (distance <= 0.0) {
    velocity_z = std::clamp(climb / tau, -uav.v_max_vertical, uav.v_max_vertical);
    return Vec2::Zero();
  }
  // The horizontal speed that lets the climb finish with it; level, it is GreedyVelocity's.
  double speed = std::min(uav.v_max, distance / tau);
  if (climb != 0.0) speed = std::min(speed, uav.v_max_vertical * distance / std::abs(climb));
  velocity_z = std::clamp(climb * (speed / distance), -uav.v_max_vertical, uav.v_max_vertical);
  return to_target * (speed / distance);
}

Vec2 TurnedVelocity3(const PlanningUav& uav, double tau, double turn, double roll, double& velocity_z) {
  using Vec3 = Eigen::Vector3d;
  const Vec3 to_target(uav.target.x() - uav.position.x(), uav.target.y() - uav.position.y(), uav.target_z - uav.z);
  const double r = to_target.norm();
  velocity_z = 0.0;
  if (!(r > 0.0)) return Vec2::Zero();
  const Vec3 along = to_target / r;
  Vec3 right = along.cross(Vec3::UnitZ());
  right = right.norm() > 1e-9 ? Vec3(right.normalized()) : Vec3(Vec3::UnitX());  // a vertical line: any level side
  const Vec3 up = right.cross(along);
  const Vec3 direction =
      std::cos(turn) * along + std::sin(turn) * (std::cos(roll) * right + std::sin(roll) * up);
  double speed = r * std::cos(turn) / tau;
  const double level = std::hypot(direction.x(), direction.y());
  if (level > 0.0) speed = std::min(speed, uav.v_max / level);
  if (direction.z() != 0.0) speed = std::min(speed, uav.v_max_vertical / std::abs(direction.z()));
  velocity_z = direction.z() * speed;
  return Vec2(direction.x(), direction.y()) * speed;
}

Vec2 WithinSpeedLimit(const Vec2& velocity, double v_max) {
  const double speed = velocity.norm();
  if (!(speed > v_max) || !std::isfinite(speed)) return velocity;
  double scale = v_max / speed;
  Vec2 scaled = velocity * scale;
  // The scale falls by one ulp a turn and the norm with it; it ends by 0 at the latest.
  while (scaled.norm() > v_max) {
    scale = std::nextafter(scale, 0.0);
    scaled = velocity * scale;
  }
  return scaled;
}

void GreedyVelocities(const StepProblem& problem, const StepGuidance& guidance, std::vector<Vec2>& velocities) {
  velocities.resize(problem.uavs.size());
  for (std::size_t k = 0; k < problem.uavs.size(); ++k)
    velocities[k] = GreedyVelocity(problem.uavs[k], guidance.Uav(k).turn, problem.tau);
}

const std::vector<Vec2>& GreedyOf(const StepProblem& problem, const StepGuidance& guidance,
                                  std::vector<Vec2>& workspace) {
  if (guidance.greedy.size() == problem.uavs.size()) return guidance.greedy;
  GreedyVelocities(problem, guidance, workspace);
  return workspace;
}

double MaxViolation(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities) {
  double worst = MotionViolation(problem, guidance, velocities);
  for (std::size_t i = 0; i < problem.pairs.size(); ++i)
    worst = std::max(worst, PairViolation(problem, guidance, i, velocities));
  for (std::size_t i = 0; i < problem.obstacle_rows.size(); ++i)
    worst = std::max(worst, ObstacleRowViolation(problem, i, velocities[static_cast<std::size_t>(problem.obstacle_rows[i].uav)]));
  return worst;
}

double ObstacleRowViolation(const StepProblem& problem, std::size_t i, const Vec2& velocity) {
  const ObstacleRow& row = problem.obstacle_rows[i];
  const Vec2& p = problem.uavs[static_cast<std::size_t>(row.uav)].position;
  const Vec2 end = p + velocity * problem.tau;
  double violation = row.offset - row.normal.dot(end);
  // A face kept at both ends keeps the whole step out of a convex obstacle too.
  for (int f = 0; f < row.face_count; ++f) {
    const ObstacleFace& face = problem.obstacle_faces[static_cast<std::size_t>(row.first_face + f)];
    violation = std::min(violation, std::max(face.offset - face.normal.dot(p), face.offset - face.normal.dot(end)));
  }
  return violation;
}

double MotionViolation(const StepProblem& problem, const StepGuidance& guidance, const std::vector<Vec2>& velocities) {
  double worst = -INFINITY;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k)
    worst = std::max(worst, UavMotionViolation(problem, guidance, k, velocities[k]));
  return worst;
}

double UavMotionViolation(const StepProblem& problem, const StepGuidance& guidance, std::size_t k,
                          const Vec2& velocity) {
  const PlanningUav& u = problem.uavs[k];
  const Vec2 to_target = u.position - u.target;
  double worst = velocity.norm() - u.v_max;
  if (!guidance.Uav(k).may_retreat)
    worst = std::max(worst, 2.0 * problem.tau * velocity.dot(to_target) + problem.tau * problem.tau * velocity.squaredNorm());
  return worst;
}

double PairViolation(const StepProblem& problem, const StepGuidance& guidance, std::size_t i,
                     const std::vector<Vec2>& velocities) {
  const PairConstraint& pair = problem.pairs[i];
  if (guidance.MovesAsOne(i)) return AsOneViolation(problem, pair, velocities);
  double worst = pair.required - RelativeMean(problem, pair, velocities).norm();
  if (problem.midpoint_checks) worst = std::max(worst, pair.required - RelativeMeanAt(problem, pair, velocities, 0.5).norm());
  return worst;
}

double AsOneViolation(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities) {
  const Vec2 drift = (velocities[pair.a] - velocities[pair.b]) * problem.tau;
  return std::max(drift.cwiseAbs().maxCoeff() - kAsOneDrift, Closing(problem, pair, velocities));
}

double Closing(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities) {
  const Vec2 drift = (velocities[pair.a] - velocities[pair.b]) * problem.tau;
  const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
  return d.norm() > 0.0 ? -d.dot(drift) / d.norm() : 0.0;
}

std::vector<Vec2> GreedyVelocities(const StepProblem& problem) {
  std::vector<Vec2> velocities;
  GreedyVelocities(problem, kNoGuidance, velocities);
  return velocities;
}

Vec2 RelativeMean(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities) {
  return RelativeMeanAt(problem, pair, velocities, 1.0);
}

Vec2 RelativeMeanAt(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities,
                    double fraction) {
  return (problem.uavs[pair.a].position - problem.uavs[pair.b].position) +
         (velocities[pair.a] - velocities[pair.b]) * (fraction * problem.tau);
}

namespace {

class StraightLinePlanner final : public GuidedStepPlanner {
 public:
  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget&) override {
    StepSolution solution;
    if (problem.three_d) {
      solution.velocities.resize(problem.uavs.size());
      solution.velocities_z.resize(problem.uavs.size());
      for (std::size_t k = 0; k < problem.uavs.size(); ++k)
        solution.velocities[k] = GreedyVelocity3(problem.uavs[k], problem.tau, solution.velocities_z[k]);
    } else {
      solution.velocities = GreedyOf(problem, guidance, solution.velocities);
    }
    solution.objective = StepObjective(problem, solution.velocities);
    return solution;
  }
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeStraightLinePlanner() { return std::make_unique<StraightLinePlanner>(); }

}  // namespace internal
}  // namespace ecaso
