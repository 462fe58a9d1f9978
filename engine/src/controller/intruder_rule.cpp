#include "controller/intruder_rule.h"

#include "ecaso/direction_lean.h"

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

double IntruderRequirement(double epsilon, double d_th, double sigma_rel) {
  // The direction-free (Rayleigh) distance with eps split over the step's two ends.
  return DirectionFreeDistance(epsilon / 2.0, sigma_rel, d_th);
}

bool AddIntruderRow(int index, const IntruderUav& uav, const IntruderPrediction& intruder, double epsilon, double tau,
                    double horizon, StepProblem& problem, bool& pushed) {
  const double sigma_rel = std::sqrt(uav.sigma * uav.sigma + intruder.variance);
  const double required = IntruderRequirement(epsilon, uav.radius + intruder.radius, sigma_rel);
  const Vec2 d = uav.position - intruder.position;
  const double distance = d.norm();
  // The relative chord over the horizon cannot reach the requirement: no row to hold.
  if (distance > required + (uav.v_max + intruder.velocity.norm()) * horizon) return false;
  const Vec2 out = distance > 0.0 ? Vec2(d / distance) : Vec2::UnitX();
  // The normal nearest to where the straight-line velocity takes the pair at the horizon, within
  // the arc n . d >= required that the start holds: the UAV passes on the side it is heading for.
  Vec2 normal = out;
  const Vec2 heading = d + (uav.greedy - intruder.velocity) * horizon;
  if (distance > required) {
    const double arc = std::acos(std::min(1.0, required / distance));
    // A head-on pair whose straight lines meet at the horizon turns anticlockwise, as the
    // roundabout rule turns a head-on pair of the fleet.
    const double angle = heading.norm() > 1e-9 * std::max(1.0, distance)
                             ? std::atan2(out.x() * heading.y() - out.y() * heading.x(), out.dot(heading))
                             : arc;
    const double turn = std::clamp(angle, -arc, arc);
    normal = Vec2(std::cos(turn) * out.x() - std::sin(turn) * out.y(), std::sin(turn) * out.x() + std::cos(turn) * out.y());
  }
  // n . (d + (v - v_j) h) >= R, as n . v >= least.
  const double least = std::min((required - normal.dot(d)) / horizon + normal.dot(intruder.velocity),
                                kIntruderEscapeShare * uav.v_max);
  ObstacleRow row;
  row.uav = index;
  row.obstacle = -1;
  row.normal = normal;
  row.offset = normal.dot(uav.position) + least * tau;
  problem.obstacle_rows.push_back(row);
  if (least > 0.0) pushed = true;
  return true;
}

}  // namespace ecaso::internal
